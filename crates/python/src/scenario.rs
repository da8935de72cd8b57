//! `usde.simulate`, `usde.RunResult` and the sweep behind `usde.sweep`: scenarios run by the
//! simulator.

use std::collections::BTreeMap;
use std::path::Path;

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::{read_file, value_error, ScenarioError};

/// A `usde.ScenarioError` with the message of `e`.
fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(crate::for_people(&e.to_string()))
}

/// The budget `usde_sim::Budget` from the arguments: positive numbers (infinity turns a limit
/// off; NaN is refused, it would switch the check off silently).
fn budget(max_steps: f64, max_samples: f64) -> PyResult<usde_sim::Budget> {
    for (name, v) in [("max_steps", max_steps), ("max_samples", max_samples)] {
        if v.is_nan() || v <= 0.0 {
            return Err(value_error(format!(
                "`{name}` must be a positive number (infinity for no limit), got {v}"
            )));
        }
    }
    Ok(usde_sim::Budget {
        steps: max_steps,
        samples: max_samples,
    })
}

/// A Python value (from a scenario dict) as TOML.
fn to_toml(v: &Bound<'_, PyAny>, field: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, x) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| value_error(format!("`{field}`: keys must be strings")))?;
            let sub = if field.is_empty() {
                key.clone()
            } else {
                format!("{field}.{key}")
            };
            table.insert(key, to_toml(&x, &sub)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist")? {
        let list = if v.hasattr("tolist")? {
            v.call_method0("tolist")?
        } else {
            v.clone()
        };
        let mut out = Vec::new();
        for (i, x) in list.try_iter()?.enumerate() {
            out.push(to_toml(&x?, &format!("{field}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    Err(value_error(format!(
        "`{field}`: cannot put a {} in a scenario",
        v.get_type().name()?
    )))
}

/// One controller's run of a scenario: its trace (the CLI's CSV columns), metrics and status.
#[pyclass(module = "usde", frozen)]
pub(crate) struct RunResult {
    columns: Vec<(String, Vec<f64>)>,
    metrics: BTreeMap<String, Option<Vec<f64>>>,
    controller: &'static str,
    status: &'static str,
    status_message: String,
    status_t: Option<f64>,
    status_joint: Option<usize>,
}

#[pymethods]
impl RunResult {
    /// The metrics, as in metrics.json: rmse_e, max_abs_e_late, rms_est_err and rms_truth
    /// (None for PD).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.metrics {
            d.set_item(k, v.clone())?;
        }
        Ok(d)
    }

    /// The trace's columns as numpy arrays, named as in the CLI's CSV.
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, col) in &self.columns {
            d.set_item(name, col.clone().into_pyarray(py))?;
        }
        Ok(d)
    }

    /// The controller's name.
    #[getter]
    fn controller(&self) -> &'static str {
        self.controller
    }

    /// How the run ended, as in metrics.json: "ok", "runaway" (it went to the end but lost the
    /// reference) or "diverged" (it stopped: the columns end there, and the metrics are None).
    #[getter]
    fn status(&self) -> &'static str {
        self.status
    }

    /// What happened, in words ("ok" if nothing did).
    #[getter]
    fn status_message(&self) -> &str {
        &self.status_message
    }

    /// When it went wrong [s], None if it did not.
    #[getter]
    fn status_t(&self) -> Option<f64> {
        self.status_t
    }

    /// The joint (0-based) that went wrong, None if none did.
    #[getter]
    fn status_joint(&self) -> Option<usize> {
        self.status_joint
    }

    /// The trace as a pandas DataFrame, with the CLI's CSV columns (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py
            .import("usde._extras")?
            .call_method1("require", ("pandas", "RunResult.to_pandas()"))?;
        let cols = self.columns(py)?;
        let order: Vec<&str> = self.columns.iter().map(|(n, _)| n.as_str()).collect();
        pandas.call_method1("DataFrame", (cols,))?.get_item(order)
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult(controller={:?}, status={:?}, samples={})",
            self.controller,
            self.status,
            self.columns.first().map_or(0, |c| c.1.len())
        )
    }
}

/// A scenario argument as (source name, TOML text): a path, TOML text or a dict.
fn scenario_source(scenario: &Bound<'_, PyAny>) -> PyResult<(String, String)> {
    let (source, text) = if let Ok(d) = scenario.downcast::<PyDict>() {
        let value = to_toml(d.as_any(), "")?;
        (
            "<dict>".to_string(),
            toml::to_string(&value).map_err(value_error)?,
        )
    } else if let Ok(s) = scenario.extract::<String>() {
        if s.contains('\n') || s.contains('=') {
            ("<text>".to_string(), s)
        } else {
            let text = read_file(Path::new(&s))?;
            (s, text)
        }
    } else if let Ok(p) = scenario.extract::<std::path::PathBuf>() {
        let text = read_file(&p)?;
        (p.display().to_string(), text)
    } else {
        return Err(value_error(
            "`scenario`: expected a path, TOML text or a dict",
        ));
    };
    Ok((source, text))
}

/// Runs a scenario (a path to a TOML file, TOML text, or a dict of the same fields) with each of
/// its controllers (a string with a newline or `=` is read as TOML text; pass a path holding `=`
/// as a `pathlib.Path`); returns {controller name: RunResult}, a run that diverged or ran away
/// kept and marked by its `status`. A run that would cost more than
/// `max_steps` plant steps or `max_samples` recorded samples per controller is refused before
/// it starts. Errors are the CLI's one-line messages.
#[pyfunction]
#[pyo3(signature = (scenario, max_steps=2e8, max_samples=2e7))]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    scenario: Bound<'py, PyAny>,
    max_steps: f64,
    max_samples: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (source, text) = scenario_source(&scenario)?;
    let budget = budget(max_steps, max_samples)?;
    let sc = usde_sim::Scenario::from_toml(&source, &text).map_err(scenario_error)?;
    sc.check_budget(&budget).map_err(scenario_error)?;
    let out = PyDict::new(py);
    for &kind in sc.controllers() {
        let run = py.allow_threads(|| sc.run_kept(kind, &|_| {}));
        let m = run.metrics.as_ref();
        let mut metrics = BTreeMap::new();
        metrics.insert("rmse_e".to_string(), m.map(|m| m.rmse_e.clone()));
        metrics.insert(
            "max_abs_e_late".to_string(),
            m.map(|m| m.max_abs_e_late.clone()),
        );
        metrics.insert(
            "rms_est_err".to_string(),
            m.and_then(|m| m.rms_est_err.clone()),
        );
        metrics.insert("rms_truth".to_string(), m.and_then(|m| m.rms_truth.clone()));
        let columns = run
            .trace
            .columns()
            .into_iter()
            .map(|(n, c)| (n, c.to_vec()))
            .collect();
        out.set_item(
            kind.name(),
            RunResult {
                columns,
                metrics,
                controller: kind.name(),
                status: run.status.name(),
                status_message: run.status.to_string(),
                status_t: run.status.time(),
                status_joint: run.status.joint(),
            },
        )?;
    }
    Ok(out)
}

/// The sweep of `scenario` (as `simulate` takes it) over `grid` (a list of (TOML path, values)),
/// times `seeds` noise seeds: the rows of the grid points `points` (all if None), run on all
/// cores, as columns {name: list} in the order of `usde sweep`'s sweep.csv. `usde.sweep` builds
/// the DataFrame and the Ray backend from it.
#[pyfunction]
#[pyo3(signature = (scenario, grid, seeds=None, points=None, max_steps=2e8, max_samples=2e7))]
pub(crate) fn _sweep<'py>(
    py: Python<'py>,
    scenario: Bound<'py, PyAny>,
    grid: Vec<(String, Vec<f64>)>,
    seeds: Option<u64>,
    points: Option<Vec<usize>>,
    max_steps: f64,
    max_samples: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use usde_sim::sweep;
    let (source, text) = scenario_source(&scenario)?;
    let axes: Vec<sweep::Axis> = grid
        .into_iter()
        .map(|(path, values)| sweep::Axis { path, values })
        .collect();
    let read = usde_sim::files_beside(&source);
    let budget = budget(max_steps, max_samples)?;
    let mut all =
        sweep::prepare(&source, &text, &read, &axes, seeds, &budget).map_err(scenario_error)?;
    if let Some(keep) = points {
        let n = all.len();
        if let Some(bad) = keep.iter().find(|&&i| i >= n) {
            return Err(value_error(format!(
                "`points`: {bad} is beyond the grid's {n} points"
            )));
        }
        let keep: std::collections::BTreeSet<usize> = keep.into_iter().collect();
        all.retain(|(p, _)| keep.contains(&p.index));
    }
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (rows, _) = py
        .allow_threads(|| sweep::run_points(&all, &stop, &|_| {}))
        .map_err(scenario_error)?;
    let out = PyDict::new(py);
    out.set_item("point", rows.iter().map(|r| r.point).collect::<Vec<_>>())?;
    out.set_item("seed", rows.iter().map(|r| r.seed).collect::<Vec<_>>())?;
    for (k, a) in axes.iter().enumerate() {
        out.set_item(
            &a.path,
            rows.iter().map(|r| r.values[k]).collect::<Vec<_>>(),
        )?;
    }
    out.set_item(
        "controller",
        rows.iter().map(|r| r.controller.name()).collect::<Vec<_>>(),
    )?;
    out.set_item("joint", rows.iter().map(|r| r.joint).collect::<Vec<_>>())?;
    out.set_item(
        "status",
        rows.iter().map(|r| r.status.name()).collect::<Vec<_>>(),
    )?;
    for m in sweep::METRICS {
        out.set_item(m, rows.iter().map(|r| r.metric(m)).collect::<Vec<_>>())?;
    }
    Ok(out)
}
