//! `usde.estimate`: the estimate of a recorded log (`usde_sim::offline`), as `usde estimate`
//! computes it: the log's samples through the real-time step, each row's torque applied until
//! the next.

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::compose::{defaults, Kind};
use usde_sim::log::Layout;
use usde_sim::study::{self, Source, StudyError, Table};

use crate::arm::Arm;
use crate::{read_file, value_error, LogError};

/// A TOML value from a Python one (str, bool, int, float, or a list of them).
fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(b) = v.downcast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        return Ok(toml::Value::Table(toml_table(d)?));
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        return items
            .iter()
            .map(toml_value)
            .collect::<PyResult<_>>()
            .map(toml::Value::Array);
    }
    Err(value_error(format!(
        "`columns`: {v} is not a name, number or list"
    )))
}

fn toml_table(d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        table.insert(k.extract::<String>()?, toml_value(&v)?);
    }
    Ok(table)
}

/// The layout `columns` (a one-line spec or a dict with its keys) or `layout` (a TOML file) say.
pub(crate) fn layout(
    columns: Option<&Bound<'_, PyAny>>,
    layout: Option<std::path::PathBuf>,
) -> PyResult<Layout> {
    let bad = |e: String| LogError::new_err(crate::for_people(&e));
    match (columns, layout) {
        (Some(_), Some(_)) => Err(value_error("give `columns` or `layout`, not both")),
        (Some(c), None) => match c.extract::<String>() {
            Ok(spec) => Layout::from_spec(&spec).map_err(|e| bad(format!("`columns`: {e}"))),
            Err(_) => {
                let d = c
                    .downcast::<PyDict>()
                    .map_err(|_| value_error("`columns`: expected a str or a dict"))?;
                Layout::from_table(&toml_table(d)?).map_err(|e| bad(format!("`columns`: {e}")))
            }
        },
        (None, Some(path)) => {
            let text = read_file(&path)?;
            Layout::from_toml(&text).map_err(|e| bad(format!("{}: {e}", path.display())))
        }
        (None, None) => Ok(Layout::default()),
    }
}

/// A log's source from Python: a path (str or os.PathLike) in the layout `columns` or `layout`
/// say, or a dict of arrays {"t" (rows), "q", "tau" and optionally "dq" (rows x joints), any
/// numeric dtype and memory layout, converted to float64}.
fn source(
    py: Python<'_>,
    what: &str,
    v: &Bound<'_, PyAny>,
    columns: Option<&Bound<'_, PyAny>>,
    layout: Option<std::path::PathBuf>,
) -> PyResult<Source> {
    let Ok(d) = v.downcast::<PyDict>() else {
        let path = v.extract::<std::path::PathBuf>().map_err(|_| {
            value_error(format!(
                "`{what}`: expected a path or a dict of arrays {{\"t\", \"q\", \"dq\" (optional), \"tau\"}}"
            ))
        })?;
        if let Some(e) = crate::file_error(&path) {
            return Err(e);
        }
        let layout = self::layout(columns, layout)?;
        return Source::files(&[path], layout).map_err(raised);
    };
    if columns.is_some() || layout.is_some() {
        return Err(value_error(
            "`columns` and `layout` describe a file; a log of arrays has none",
        ));
    }
    let np = py.import("numpy")?;
    let name = "the log of arrays";
    let bad = |e: String| LogError::new_err(crate::for_people(&format!("{name}: {e}")));
    for key in d.keys() {
        let key: String = key.extract()?;
        if !["t", "q", "dq", "tau"].contains(&key.as_str()) {
            return Err(bad(format!(
                "unknown key {key:?} (expected \"t\", \"q\", \"dq\", \"tau\")"
            )));
        }
    }
    let get = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        match d.get_item(key)? {
            None => Ok(None),
            Some(v) => {
                // Complex values are refused, not cut to their real part.
                let raw = np
                    .call_method1("asarray", (v,))
                    .map_err(|e| bad(format!("`{key}`: not numbers: {e}")))?;
                if crate::is_complex(&raw)? {
                    return Err(bad(format!(
                        "`{key}`: complex values are not accepted (expected real numbers)"
                    )));
                }
                np.call_method1("asarray", (raw, "float64"))
                    .map(Some)
                    .map_err(|e| bad(format!("`{key}`: not numbers: {e}")))
            }
        }
    };
    let t = get("t")?.ok_or_else(|| bad("no `t`".into()))?;
    let t: Vec<f64> = t
        .extract::<numpy::PyReadonlyArray1<'_, f64>>()
        .map_err(|_| bad("`t` must be one-dimensional".into()))?
        .as_array()
        .to_vec();
    let table = |key: &str| -> PyResult<Option<Table>> {
        let Some(a) = get(key)? else { return Ok(None) };
        let a = a
            .extract::<numpy::PyReadonlyArray2<'_, f64>>()
            .map_err(|_| bad(format!("`{key}` must be two-dimensional (rows x joints)")))?;
        let a = a.as_array();
        Ok(Some(Table {
            rows: a.shape()[0],
            columns: a.shape()[1],
            values: a.iter().copied().collect(),
        }))
    };
    Ok(Source::Arrays {
        name: name.into(),
        t,
        q: table("q")?.ok_or_else(|| bad("no `q`".into()))?,
        dq: table("dq")?,
        tau: table("tau")?.ok_or_else(|| bad("no `tau`".into()))?,
    })
}

/// A study's error as Python raises it: a refused value as ValueError naming the argument, a
/// bad log as usde.LogError, an unreadable file as OSError.
pub(crate) fn raised(e: StudyError) -> PyErr {
    match &e {
        StudyError::Invalid { .. } => value_error(e.spelled(|option| match option {
            "estimator" => "`kind`".into(),
            o => format!("`{o}`"),
        })),
        StudyError::Log(m) => LogError::new_err(crate::for_people(m)),
        StudyError::Io(m) => pyo3::exceptions::PyOSError::new_err(crate::for_people(m)),
    }
}

/// The estimator a call names: its kind, `k`, `sigma` and velocity filter.
fn estimator(
    kind: &str,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
) -> PyResult<study::Estimator> {
    Ok(study::Estimator {
        kind: kind
            .parse::<Kind>()
            .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?,
        k,
        sigma,
        velocity_filter,
    })
}

/// Raises each warning as a UserWarning.
fn warn_all(py: Python<'_>, warnings: &[String]) -> PyResult<()> {
    warnings.iter().try_for_each(|w| crate::warn(py, w))
}

/// `x[j][i]` (joint-major) as a rows x joints array.
fn rows_by_joints<'py>(py: Python<'py>, v: &[Vec<f64>]) -> PyResult<Bound<'py, PyAny>> {
    let rows = v.first().map_or(0, Vec::len);
    let mut flat = Vec::with_capacity(rows * v.len());
    for i in 0..rows {
        for c in v {
            flat.push(c[i]);
        }
    }
    Ok(flat
        .into_pyarray(py)
        .reshape([rows, v.len()])
        .map_err(value_error)?
        .into_any())
}

/// Estimates `eps` (kind "usde") or `d` ("mude", "gmo", "ndo") from the log at `path` for
/// `arm` (a file, or a dict of arrays: "t" (rows), "q", "tau" and optionally "dq" (rows x
/// joints), each row's torque applied until the next), as `usde estimate` reads it: by default delimited text with a header and columns `t`,
/// `q1..qn`, `tau1..taun`, optionally `dq1..` or `qd1..`; a robot's own layout with `columns`
/// (a one-line spec such as "t=stamp, t_unit=ns, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.12",
/// or a dict with those keys) or `layout` (a TOML file with them). `velocity_filter` [s]
/// differentiates the positions instead of reading velocities. Rows whose time repeats or goes
/// back, gaps, and rows too far apart for the estimator are warned about. Returns {"t": array,
/// "estimate": array (rows x joints), "residual": the external torque (rows x joints),
/// "quantity": "eps_hat" or "d_hat", "status": [code per row], "status_message": [message per
/// row]}. A bad log or layout raises usde.LogError naming the line, column or key; a file that
/// cannot be opened, the builtin error.
#[pyfunction]
#[pyo3(signature = (arm, path, kind, k=defaults::K, sigma=defaults::SIGMA, velocity_filter=None, columns=None, layout=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn estimate<'py>(
    py: Python<'py>,
    arm: &Arm,
    path: Bound<'py, PyAny>,
    kind: &str,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
    columns: Option<Bound<'py, PyAny>>,
    layout: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let request = study::Estimation {
        estimator: estimator(kind, k, sigma, velocity_filter)?,
        threshold: None,
    };
    let source = source(py, "path", &path, columns.as_ref(), layout)?;
    let done = study::estimate(&arm.arm, &arm.names, &source, &request).map_err(raised)?;
    warn_all(py, &done.warnings)?;
    let est = &done.estimate;
    let out = PyDict::new(py);
    out.set_item("t", done.log.t.clone().into_pyarray(py))?;
    out.set_item("estimate", rows_by_joints(py, &est.estimate)?)?;
    out.set_item("residual", rows_by_joints(py, &est.residual)?)?;
    out.set_item("quantity", done.quantity)?;
    out.set_item(
        "status",
        est.status.iter().map(|s| s.code()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "status_message",
        est.status
            .iter()
            .map(|s| s.describe(&arm.names).to_string())
            .collect::<Vec<_>>(),
    )?;
    Ok(out)
}

/// A band as `detect` returns it ({"base", "velocity", "torque"}, one value per joint each).
fn band_values(b: &Bound<'_, PyAny>, n: usize) -> PyResult<usde_sim::detect::BandValues> {
    let dict = b.downcast::<PyDict>().map_err(|_| {
        value_error("`band` must be a dict with \"base\", \"velocity\" and \"torque\"")
    })?;
    let part = |key: &str| -> PyResult<Vec<f64>> {
        let v = dict
            .get_item(key)?
            .ok_or_else(|| value_error(format!("`band` has no {key:?}")))?;
        crate::float_vec(&format!("band[{key:?}]"), &v, n)
    };
    Ok(usde_sim::detect::BandValues {
        base: part("base")?,
        velocity: part("velocity")?,
        torque: part("torque")?,
    })
}

/// Collisions along the log at `path` (a file or a dict of arrays, as `estimate` takes), as
/// `usde detect` finds them: the residual of `kind` ("gmo", "mude" or "ndo": `d_hat`; "usde": its
/// external torque `eps_hat + H_f`, eq. 4) against a band per joint, static (`threshold`: one value or one per
/// joint [N m]) or calibrated on the contact-free log `calibrate` (or a list of such logs,
/// experiments calibrated as one band that covers them all; `margin` times its largest
/// residual, or with `scheduled` a band on |qd| and |tau|), or a band already calibrated
/// (`band`: the dict {"base", "velocity", "torque"} a call's "band" returns, so that several logs
/// are scored against one calibration without computing it again); a contact after `min_duration` [s]
/// above the band, ended after as long below `release` of it; the first `settle` seconds of each
/// log left out. Returns {"contacts": [{"onset", "detected", "end", "link" (0-based: the contact
/// is on its link or beyond), "joints" (bools), "peak", "external", "external_at"}], "band": {"base",
/// "velocity", "torque"}, "t", "residual" (rows x joints), "bands" (rows x joints), "in_contact"}.
#[pyfunction]
#[pyo3(signature = (arm, path, kind=study::Detection::default().estimator.kind.name(), threshold=None, calibrate=None, band=None, scheduled=false, margin=study::Detection::default().margin, min_duration=study::Detection::default().min_duration, release=study::Detection::default().release, settle=study::Detection::default().settle, k=defaults::K, sigma=defaults::SIGMA, velocity_filter=None, columns=None, layout=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn detect<'py>(
    py: Python<'py>,
    arm: &Arm,
    path: Bound<'py, PyAny>,
    kind: &str,
    threshold: Option<Bound<'py, PyAny>>,
    calibrate: Option<Bound<'py, PyAny>>,
    band: Option<Bound<'py, PyAny>>,
    scheduled: bool,
    margin: f64,
    min_duration: f64,
    release: f64,
    settle: f64,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
    columns: Option<Bound<'py, PyAny>>,
    layout: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = [threshold.is_some(), calibrate.is_some(), band.is_some()];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(value_error(
            "give one of `threshold` (static, N m), `calibrate` (a contact-free log) or `band` (a \
             calibrated band: the \"band\" of an earlier call)",
        ));
    }
    // `scheduled` shapes a calibration: beside a static or a given band it would be ignored.
    if scheduled && calibrate.is_none() {
        return Err(value_error(
            "`scheduled` calibrates a band on |qd| and |tau| from `calibrate`; it does nothing \
             with `threshold` or `band`",
        ));
    }
    let n = arm.arm.dof();
    let thresholds = match (&threshold, &calibrate, &band) {
        (_, _, Some(b)) => study::Thresholds::Band(band_values(b, n)?),
        (Some(th), _, _) => study::Thresholds::Static(match th.extract::<f64>() {
            Ok(x) => vec![x],
            Err(_) => crate::float_vec("threshold", th, n)?,
        }),
        (_, Some(free), _) => {
            // One contact-free log, or a list of them: experiments calibrated as one band.
            let logs: Vec<Bound<'py, PyAny>> = if free.is_instance_of::<pyo3::types::PyList>() {
                free.try_iter()?.collect::<PyResult<_>>()?
            } else {
                vec![free.clone()]
            };
            let mut sources = Vec::with_capacity(logs.len());
            for (i, log) in logs.iter().enumerate() {
                let mut s = source(py, "calibrate", log, columns.as_ref(), layout.clone())?;
                if let (true, Source::Arrays { name, .. }) = (logs.len() > 1, &mut s) {
                    *name = format!("calibrate[{i}] ({name})");
                }
                sources.push(s);
            }
            study::Thresholds::Calibrated {
                logs: sources,
                scheduled,
            }
        }
        (None, None, None) => unreachable!("one of the three was given"),
    };
    let request = study::Detection {
        estimator: estimator(kind, k, sigma, velocity_filter)?,
        thresholds: Some(thresholds),
        margin,
        min_duration,
        release,
        settle,
    };
    let source = source(py, "path", &path, columns.as_ref(), layout)?;
    let done = study::detect(&arm.arm, &arm.names, &source, &request).map_err(raised)?;
    warn_all(py, &done.warnings)?;
    let (x, found, band) = (&done.residual, &done.found, &done.band);
    let out = PyDict::new(py);
    let contacts = pyo3::types::PyList::empty(py);
    for c in &found.contacts {
        let d = PyDict::new(py);
        d.set_item("onset", c.onset)?;
        d.set_item("detected", c.detected)?;
        d.set_item("end", c.end)?;
        d.set_item("link", c.link)?;
        d.set_item("joints", c.joints.clone())?;
        d.set_item("peak", c.peak.clone().into_pyarray(py))?;
        d.set_item("external", c.external.clone().into_pyarray(py))?;
        d.set_item("external_at", c.external_at)?;
        contacts.append(d)?;
    }
    out.set_item("contacts", contacts)?;
    let b = PyDict::new(py);
    b.set_item("base", band.base.clone())?;
    b.set_item("velocity", band.velocity.clone())?;
    b.set_item("torque", band.torque.clone())?;
    out.set_item("band", b)?;
    out.set_item("t", x.t.clone().into_pyarray(py))?;
    out.set_item("residual", rows_by_joints(py, &x.r)?)?;
    out.set_item("bands", rows_by_joints(py, &found.band)?)?;
    out.set_item("in_contact", found.in_contact.clone())?;
    Ok(out)
}
