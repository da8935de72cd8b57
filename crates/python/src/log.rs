//! `usde.estimate`: the estimate of a recorded log (`usde_sim::offline`), as `usde estimate`
//! computes it: the log's samples through the real-time step, each row's torque applied until
//! the next.

use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::Velocity;
use usde_core::dynamic::Config;
use usde_core::estimator::Quantity;

use usde_sim::log::Layout;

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
    let bad = |e: String| LogError::new_err(e);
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

/// Where a log comes from: a file, or arrays in memory.
pub(crate) enum Source<'py> {
    File(std::path::PathBuf),
    Arrays(Bound<'py, PyDict>),
}

impl<'py> Source<'py> {
    /// A path (str or os.PathLike) or a dict of arrays.
    pub(crate) fn from_py(what: &str, v: &Bound<'py, PyAny>) -> PyResult<Self> {
        if let Ok(d) = v.downcast::<PyDict>() {
            return Ok(Source::Arrays(d.clone()));
        }
        v.extract::<std::path::PathBuf>().map(Source::File).map_err(|_| {
            value_error(format!(
                "`{what}`: expected a path or a dict of arrays {{\"t\", \"q\", \"dq\" (optional), \"tau\"}}"
            ))
        })
    }

    /// How messages name it.
    pub(crate) fn name(&self) -> String {
        match self {
            Source::File(p) => p.display().to_string(),
            Source::Arrays(_) => "the log of arrays".to_string(),
        }
    }
}

/// A log from arrays: `t` (rows), `q`, `tau` and optionally `dq` (rows x joints), any numeric
/// dtype and layout (converted to float64).
fn from_arrays(py: Python<'_>, d: &Bound<'_, PyDict>, n: usize) -> PyResult<usde_sim::log::Log> {
    use numpy::PyReadonlyArray2;
    let np = py.import("numpy")?;
    let bad = |e: String| LogError::new_err(format!("the log of arrays: {e}"));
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
            Some(v) => np
                .call_method1("asarray", (v, "float64"))
                .map(Some)
                .map_err(|e| bad(format!("`{key}`: not numbers: {e}"))),
        }
    };
    let t = get("t")?.ok_or_else(|| bad("no `t`".into()))?;
    let t: Vec<f64> = t
        .extract::<numpy::PyReadonlyArray1<'_, f64>>()
        .map_err(|_| bad("`t` must be one-dimensional".into()))?
        .as_array()
        .to_vec();
    let rows = t.len();
    if rows < 2 {
        return Err(bad(format!("{rows} rows: at least 2 are needed")));
    }
    let matrix = |key: &str| -> PyResult<Option<Vec<Vec<f64>>>> {
        let Some(a) = get(key)? else { return Ok(None) };
        let a = a
            .extract::<PyReadonlyArray2<'_, f64>>()
            .map_err(|_| bad(format!("`{key}` must be two-dimensional (rows x joints)")))?;
        let a = a.as_array();
        if a.shape() != [rows, n] {
            return Err(bad(format!(
                "`{key}` is {} x {}, expected {rows} x {n} (rows of `t` x the arm's joints)",
                a.shape()[0],
                a.shape()[1]
            )));
        }
        Ok(Some((0..n).map(|j| a.column(j).to_vec()).collect()))
    };
    let q = matrix("q")?.ok_or_else(|| bad("no `q`".into()))?;
    let tau = matrix("tau")?.ok_or_else(|| bad("no `tau`".into()))?;
    let qd = matrix("dq")?;
    Ok(usde_sim::log::Log {
        t,
        q,
        qd,
        tau,
        lines: (1..=rows).collect(),
        row: "row",
    })
}

/// The log at `path` read for `arm` (its timing oddities warned about), and the estimator's
/// configuration on it: measured velocities, or `velocity_filter`'s.
#[allow(clippy::too_many_arguments)]
fn read(
    py: Python<'_>,
    arm: &Arm,
    source: &Source<'_>,
    kind: Kind,
    k: f64,
    sigma: f64,
    velocity_filter: Option<f64>,
    columns: Option<&Bound<'_, PyAny>>,
    layout: Option<std::path::PathBuf>,
) -> PyResult<(usde_sim::log::Log, Config)> {
    let name = source.name();
    let log = match source {
        Source::File(path) => {
            if let Some(e) = crate::file_error(path) {
                return Err(e);
            }
            let bytes = usde_sim::log::read_file(path).map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!(
                    "{}: cannot read: {e}",
                    path.display()
                ))
            })?;
            let layout = self::layout(columns, layout)?;
            usde_sim::log::Log::open(&name, &bytes, &arm.names, &layout)
                .map_err(|e| LogError::new_err(e.to_string()))?
        }
        Source::Arrays(d) => {
            if columns.is_some() || layout.is_some() {
                return Err(value_error(
                    "`columns` and `layout` describe a file; a log of arrays has none",
                ));
            }
            from_arrays(py, d, arm.arm.dof())?
        }
    };
    for odd in log.timing(5) {
        crate::warn(py, &format!("{name}: {odd}"))?;
    }
    let velocity = match (velocity_filter, &log.qd) {
        (Some(filter), _) => Velocity::FromPosition { filter },
        (None, Some(_)) => Velocity::Measured,
        (None, None) => {
            return Err(LogError::new_err(format!(
                "{name}: the log has no velocity columns (dq1.. or qd1..): pass velocity_filter"
            )))
        }
    };
    let config = Config {
        k,
        sigma,
        velocity,
        ..Config::new(kind, arm.arm.dof(), defaults::PERIOD)
    };
    Ok((log, config))
}

/// Estimates `eps` (kind "usde") or `d` ("mude", "gmo", "ndo") from the log at `path` for
/// `arm` (a file, or a dict of arrays: "t" (rows), "q", "tau" and optionally "dq" (rows x
/// joints), each row's torque applied until the next), as `usde estimate` reads it: by default delimited text with a header and columns `t`,
/// `q1..qn`, `tau1..taun`, optionally `dq1..` or `qd1..`; a robot's own layout with `columns`
/// (a one-line spec such as "t=stamp, t_unit=ns, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.12",
/// or a dict with those keys) or `layout` (a TOML file with them). `velocity_filter` [s]
/// differentiates the positions instead of reading velocities. Rows whose time repeats or goes
/// back, and gaps, are warned about with their lines. Returns {"t": array, "estimate": array
/// (rows x joints), "quantity": "eps_hat" or "d_hat", "status": [code per row],
/// "status_message": [message per row]}. A bad log or layout raises usde.LogError naming the
/// line, column or key; a file that cannot be opened, the builtin error.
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
    let kind = kind
        .parse::<Kind>()
        .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?;
    if kind.quantity() == Quantity::Nothing {
        return Err(value_error(format!(
            "`kind` = {kind:?}: it estimates nothing"
        )));
    }
    let source = Source::from_py("path", &path)?;
    let (log, config) = read(
        py,
        arm,
        &source,
        kind,
        k,
        sigma,
        velocity_filter,
        columns.as_ref(),
        layout,
    )?;
    let n = arm.arm.dof();
    let est = usde_sim::offline::estimate(&arm.arm, &config, &log)
        .map_err(|e| LogError::new_err(e.to_string()))?;
    let rows = log.len();
    let mut flat = Vec::with_capacity(rows * n);
    for i in 0..rows {
        for j in 0..n {
            flat.push(est.estimate[j][i]);
        }
    }
    let out = PyDict::new(py);
    out.set_item("t", log.t.clone().into_pyarray(py))?;
    out.set_item(
        "estimate",
        flat.into_pyarray(py)
            .reshape([rows, n])
            .map_err(value_error)?,
    )?;
    let quantity = if kind.quantity() == Quantity::LumpedDynamics {
        "eps_hat"
    } else {
        "d_hat"
    };
    out.set_item("quantity", quantity)?;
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
/// is on its link or beyond), "joints" (bools), "peak", "external"}], "band": {"base",
/// "velocity", "torque"}, "t", "residual" (rows x joints), "bands" (rows x joints), "in_contact"}.
#[pyfunction]
#[pyo3(signature = (arm, path, kind="gmo", threshold=None, calibrate=None, band=None, scheduled=false, margin=1.5, min_duration=0.003, release=usde_sim::detect::RELEASE, settle=1.0, k=defaults::K, sigma=defaults::SIGMA, velocity_filter=None, columns=None, layout=None))]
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
    use usde_sim::detect::{BandValues, Calibration, Residual};
    let kind = kind
        .parse::<Kind>()
        .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?;
    if kind.quantity() == Quantity::Nothing {
        return Err(value_error(format!(
            "`kind` = {:?}: it estimates nothing a collision could show in: choose \"gmo\", \"mude\", \"ndo\" or \"usde\"",
            kind.name()
        )));
    }
    if !(settle.is_finite() && settle >= 0.0) {
        return Err(value_error(format!(
            "`settle` must be finite and not negative [s], got {settle}"
        )));
    }
    let n = arm.arm.dof();
    let residual = |source: &Source<'py>| -> PyResult<Residual> {
        let (log, config) = read(
            py,
            arm,
            source,
            kind,
            k,
            sigma,
            velocity_filter,
            columns.as_ref(),
            layout.clone(),
        )?;
        Residual::of(&arm.arm, &config, &log)
            .map_err(|e| LogError::new_err(format!("{}: {e}", source.name())))
    };
    let given = [threshold.is_some(), calibrate.is_some(), band.is_some()];
    if given.iter().filter(|&&g| g).count() != 1 {
        return Err(value_error(
            "give one of `threshold` (static, N m), `calibrate` (a contact-free log) or `band` (a \
             calibrated band: the \"band\" of an earlier call)",
        ));
    }
    let band = match (&threshold, &calibrate, &band) {
        (_, _, Some(b)) => band_values(b, n)?,
        (Some(th), _, _) => {
            let values: Vec<f64> = match th.extract::<f64>() {
                Ok(x) => vec![x; n],
                Err(_) => crate::float_vec("threshold", th, n)?,
            };
            BandValues::fixed(values)
        }
        (_, Some(free), _) => {
            let how = if scheduled {
                Calibration::Scheduled
            } else {
                Calibration::Extreme
            };
            if let Some(w) = usde_sim::detect::release_warning(margin, release) {
                crate::warn(py, &format!("`release`: {w}"))?;
            }
            // One contact-free log, or a list of them: experiments calibrated as one band.
            let logs: Vec<Bound<'py, PyAny>> = if free.is_instance_of::<pyo3::types::PyList>() {
                free.try_iter()?.collect::<PyResult<_>>()?
            } else {
                vec![free.clone()]
            };
            if logs.is_empty() {
                return Err(value_error(
                    "`calibrate`: an empty list (give at least one log)",
                ));
            }
            let mut residuals = Vec::with_capacity(logs.len());
            let mut names = Vec::with_capacity(logs.len());
            for (i, log) in logs.iter().enumerate() {
                let source = Source::from_py("calibrate", log)?;
                residuals.push(residual(&source)?);
                names.push(match logs.len() {
                    1 => source.name(),
                    _ => format!("calibrate[{i}] ({})", source.name()),
                });
            }
            let experiments: Vec<(&str, &Residual)> =
                names.iter().map(String::as_str).zip(&residuals).collect();
            Residual::experiments(&experiments, settle)
                .and_then(|x| x.calibrate(how, margin, 0.0))
                .map_err(|e| value_error(format!("`calibrate`: {e}")))?
        }
        (None, None, None) => return Err(value_error("give `threshold`, `calibrate` or `band`")),
    };
    let x = residual(&Source::from_py("path", &path)?)?.settled(settle);
    let found = x
        .detect(&band, min_duration, release)
        .map_err(value_error)?;
    let rows = x.t.len();
    let matrix = |v: &[Vec<f64>]| {
        let mut flat = Vec::with_capacity(rows * n);
        for i in 0..rows {
            for c in v {
                flat.push(c[i]);
            }
        }
        flat.into_pyarray(py)
            .reshape([rows, n])
            .map_err(value_error)
    };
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
        contacts.append(d)?;
    }
    out.set_item("contacts", contacts)?;
    let b = PyDict::new(py);
    b.set_item("base", band.base.clone())?;
    b.set_item("velocity", band.velocity.clone())?;
    b.set_item("torque", band.torque.clone())?;
    out.set_item("band", b)?;
    out.set_item("t", x.t.clone().into_pyarray(py))?;
    out.set_item("residual", matrix(&x.r)?)?;
    out.set_item("bands", matrix(&found.band)?)?;
    out.set_item("in_contact", found.in_contact.clone())?;
    Ok(out)
}
