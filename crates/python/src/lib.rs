//! The `usde._usde` extension module: a thin layer over `usde_core::dynamic` (arms and the
//! real-time controller) and `usde_sim` (scenarios). It converts numpy arrays and Python values,
//! maps typed errors to Python exceptions with the CLI's one-line messages, and adds no logic.

use std::collections::BTreeMap;
use std::path::Path;

use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{OnReject, Status, Velocity};
use usde_core::dynamic::{Config, DynArm, DynController};
use usde_core::estimator::NdoScheme;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A 1-D float array (numpy, or any sequence of numbers) of `n` entries.
fn floats(name: &str, a: Option<Bound<'_, PyAny>>, n: usize) -> PyResult<Vec<f64>> {
    let a = a.ok_or_else(|| value_error(format!("`{name}` is required")))?;
    let v: Vec<f64> = match a.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(arr) => arr.as_slice().map_err(value_error)?.to_vec(),
        Err(_) => a
            .extract()
            .map_err(|_| value_error(format!("`{name}`: expected {n} numbers")))?,
    };
    if v.len() != n {
        return Err(value_error(format!(
            "`{name}` needs {n} entries, got {}",
            v.len()
        )));
    }
    Ok(v)
}

/// A robot arm: the paper's SCARA or a serial arm from a URDF.
#[pyclass(module = "usde", frozen)]
struct Arm {
    arm: DynArm,
    names: Vec<String>,
    /// Root, tip and held joints of a URDF arm.
    chain: Option<ChainUsed>,
}

/// The root link, the tip link and the held joints (name, value) of a URDF arm.
type ChainUsed = (String, String, Vec<(String, f64)>);

#[pymethods]
impl Arm {
    /// The paper's SCARA (eq. 26, Table I; Christoffel Coriolis matrix; no gravity).
    #[staticmethod]
    fn scara() -> Self {
        Arm {
            arm: DynArm::scara(),
            names: usde_core::model::Scara::<f64>::JOINT_NAMES
                .map(String::from)
                .to_vec(),
            chain: None,
        }
    }

    /// An arm from the URDF file `path`, with `gravity` [m/s^2] in the frame of the file's root
    /// link: the path from link `root` (default: the file's root) to link `tip` (needed when the
    /// file is a tree with several ends); every other joint is held at 0 or at `lock[joint]`
    /// (mimic joints follow their master) and its links are carried. Implausible inertias are
    /// `UserWarning`s, errors when `strict`.
    #[staticmethod]
    #[pyo3(signature = (path, tip=None, root=None, lock=None, gravity=(0.0, 0.0, -9.81), strict=false))]
    fn from_urdf(
        py: Python<'_>,
        path: std::path::PathBuf,
        tip: Option<String>,
        root: Option<String>,
        lock: Option<BTreeMap<String, f64>>,
        gravity: (f64, f64, f64),
        strict: bool,
    ) -> PyResult<Self> {
        let selection = usde_urdf::Selection {
            root,
            tip,
            lock: lock.unwrap_or_default().into_iter().collect(),
        };
        let mut urdf = usde_urdf::UrdfArm::from_file_with(&path, &selection).map_err(|e| {
            if path.exists() {
                value_error(e)
            } else {
                PyOSError::new_err(e.to_string())
            }
        })?;
        if strict {
            urdf = urdf.strict().map_err(value_error)?;
        }
        for w in &urdf.warnings {
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            PyErr::warn(
                py,
                &category,
                &std::ffi::CString::new(format!("{}: {w}", path.display())).unwrap_or_default(),
                1,
            )?;
        }
        let arm = urdf
            .dyn_arm(nalgebra::Vector3::new(gravity.0, gravity.1, gravity.2))
            .map_err(value_error)?;
        Ok(Arm {
            arm,
            names: urdf.joint_names.clone(),
            chain: Some((urdf.root.clone(), urdf.tip.clone(), urdf.held.clone())),
        })
    }

    /// The chain used, for a URDF arm: `{"root": link, "tip": link, "held": {joint: value}}`;
    /// None for the SCARA.
    #[getter]
    fn chain<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some((root, tip, held)) = &self.chain else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("root", root)?;
        d.set_item("tip", tip)?;
        let h = PyDict::new(py);
        for (name, v) in held {
            h.set_item(name, v)?;
        }
        d.set_item("held", h)?;
        Ok(Some(d))
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// The joints' names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The inertia matrix `M(q)`.
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let z = vec![0.0; n];
        Ok(self.terms(py, &floats("q", Some(q), n)?, &z, &z)?.0)
    }

    /// The Christoffel Coriolis matrix `C(q, qd)` (`M' - 2C` skew-symmetric).
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let (q, qd) = (floats("q", Some(q), n)?, floats("qd", Some(qd), n)?);
        Ok(self.terms(py, &q, &qd, &vec![0.0; n])?.1)
    }

    /// The time derivative `M'(q, qd)` of the inertia matrix.
    fn mass_matrix_dot<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.arm.dof();
        let (q, qd) = (floats("q", Some(q), n)?, floats("qd", Some(qd), n)?);
        let mut out = vec![0.0; n * n];
        self.arm
            .mass_matrix_dot(&q, &qd, &mut out)
            .map_err(value_error)?;
        out.into_pyarray(py).reshape([n, n]).map_err(value_error)
    }

    /// The gravity torque `G(q)`.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.arm.dof();
        let z = vec![0.0; n];
        Ok(self.terms(py, &floats("q", Some(q), n)?, &z, &z)?.2)
    }

    /// Inverse dynamics `M(q) qdd + C(q, qd) qd + G(q)`.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Bound<'_, PyAny>,
        qdd: Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.arm.dof();
        let (q, qd, qdd) = (
            floats("q", Some(q), n)?,
            floats("qd", Some(qd), n)?,
            floats("qdd", Some(qdd), n)?,
        );
        Ok(self.terms(py, &q, &qd, &qdd)?.3)
    }

    fn __repr__(&self) -> String {
        format!("Arm(dof={}, joints={:?})", self.arm.dof(), self.names)
    }
}

type Terms<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

impl Arm {
    fn terms<'py>(
        &self,
        py: Python<'py>,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> PyResult<Terms<'py>> {
        let n = self.arm.dof();
        let (mut m, mut c, mut g, mut tau) = (
            vec![0.0; n * n],
            vec![0.0; n * n],
            vec![0.0; n],
            vec![0.0; n],
        );
        self.arm
            .dynamics(q, qd, qdd, &mut m, &mut c, &mut g, &mut tau)
            .map_err(value_error)?;
        let square = |v: Vec<f64>| -> PyResult<Bound<'py, PyArray2<f64>>> {
            v.into_pyarray(py).reshape([n, n]).map_err(value_error)
        };
        Ok((
            square(m)?,
            square(c)?,
            g.into_pyarray(py),
            tau.into_pyarray(py),
        ))
    }
}

/// Controller(arm, kind, k=0.02, K=None, eta=None, period=1e-3, sigma=50.0,
///            torque_limits=None, q_bounds=None, qd_bounds=None, on_reject="hold",
///            velocity_filter=None, ndo_scheme="exponential")
///
/// One estimator + controller loop with the hardware semantics of the core's SampledLoop:
/// bad samples (NaN, infinite, beyond the bounds, a bad dt) leave the estimator untouched and
/// return the `on_reject` torque; the estimator is fed the applied torque; `dt` is measured.
///
/// kind: "usde" (USDE (9) with controller (15), knows only M), "mude" (MUDE (20)), "ndo" (the
///     NDO of Chen et al.), "gmo" (momentum observer, K_O = I/k), all with controller (23), or
///     "pd" (controller (23) without an estimate).
/// k: filter constant [s] of 1/(k s + 1); typical 0.01 to 0.3 (Remark 2).
/// K, eta: diagonal gains K1 = K2 and eta of S = e' + eta e; default 5 and 1 per joint.
/// period: nominal period [s] (the first tick's interval).
/// sigma: the NDO's constant [1/s]; the paper's 50.
/// torque_limits, q_bounds, qd_bounds: per joint; None for none.
/// on_reject: "hold" (the last command) or "zero".
/// velocity_filter: time constant [s] to differentiate positions; None: measured velocity.
/// ndo_scheme: "exponential" (stable for every period) or "forward-euler".
///
/// ValueError names a refused parameter.
#[pyclass(module = "usde")]
struct Controller {
    inner: DynController,
    period: f64,
    status: Status,
    tau: Vec<f64>,
}

#[pymethods]
impl Controller {
    /// A controller for `arm`: `kind` is "usde" (with controller 15), "mude", "ndo", "gmo"
    /// (with controller 23) or "pd". `k` [s] is the filter constant, `K` and `eta` the diagonal
    /// gains (default 5 and 1 per joint), `period` [s] the nominal period, `sigma` [1/s] the
    /// NDO's constant; `torque_limits`, `q_bounds`, `qd_bounds` per joint (None: none);
    /// `on_reject` "hold" or "zero"; `velocity_filter` [s] to differentiate positions (None:
    /// measured velocity); `ndo_scheme` "exponential" or "forward-euler".
    #[new]
    #[pyo3(signature = (arm, kind, k=defaults::K, K=None, eta=None, period=defaults::PERIOD, sigma=defaults::SIGMA,
        torque_limits=None, q_bounds=None, qd_bounds=None, on_reject="hold",
        velocity_filter=None, ndo_scheme="exponential"))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        arm: &Arm,
        kind: &str,
        k: f64,
        K: Option<Bound<'_, PyAny>>,
        eta: Option<Bound<'_, PyAny>>,
        period: f64,
        sigma: f64,
        torque_limits: Option<Bound<'_, PyAny>>,
        q_bounds: Option<Bound<'_, PyAny>>,
        qd_bounds: Option<Bound<'_, PyAny>>,
        on_reject: &str,
        velocity_filter: Option<f64>,
        ndo_scheme: &str,
    ) -> PyResult<Self> {
        let n = arm.arm.dof();
        let kind = kind
            .parse::<Kind>()
            .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?;
        let mut cfg = Config::new(kind, n, period);
        cfg.k = k;
        cfg.sigma = sigma;
        if K.is_some() {
            cfg.gains = floats("K", K, n)?;
        }
        if eta.is_some() {
            cfg.eta = floats("eta", eta, n)?;
        }
        let opt = |name: &str, a: Option<Bound<'_, PyAny>>| -> PyResult<Option<Vec<f64>>> {
            a.map(|a| floats(name, Some(a), n)).transpose()
        };
        cfg.torque_limits = opt("torque_limits", torque_limits)?;
        cfg.q_bounds = opt("q_bounds", q_bounds)?;
        cfg.qd_bounds = opt("qd_bounds", qd_bounds)?;
        cfg.on_reject = match on_reject {
            "hold" => OnReject::Hold,
            "zero" => OnReject::Zero,
            other => {
                return Err(value_error(format!(
                    "`on_reject`: expected \"hold\" or \"zero\", got {other:?}"
                )))
            }
        };
        cfg.ndo_scheme = match ndo_scheme {
            "exponential" => NdoScheme::Exponential,
            "forward-euler" => NdoScheme::ForwardEuler,
            other => {
                return Err(value_error(format!(
                    "`ndo_scheme`: expected \"exponential\" or \"forward-euler\", got {other:?}"
                )))
            }
        };
        if let Some(filter) = velocity_filter {
            cfg.velocity = Velocity::FromPosition { filter };
        }
        let inner = DynController::new(&arm.arm, &cfg).map_err(value_error)?;
        Ok(Controller {
            inner,
            period,
            status: Status::Ok,
            tau: vec![0.0; n],
        })
    }

    /// One tick: the measured `q`, `qd` (ignored, and may be None, with `velocity_filter`), the
    /// reference `q_d`, `qd_d`, `qdd_d` (None: zeros), the time `dt` [s] since the last tick
    /// (None: the nominal period) and the torque the drive applied over the last period (None:
    /// the controller's own clamped command). Returns the torque to apply; `status` says whether
    /// the sample was used.
    #[pyo3(signature = (q, qd, q_d, qd_d=None, qdd_d=None, dt=None, tau_applied=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        q: Bound<'_, PyAny>,
        qd: Option<Bound<'_, PyAny>>,
        q_d: Bound<'_, PyAny>,
        qd_d: Option<Bound<'_, PyAny>>,
        qdd_d: Option<Bound<'_, PyAny>>,
        dt: Option<f64>,
        tau_applied: Option<Bound<'_, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.inner.dof();
        let zeros = vec![0.0; n];
        let q = floats("q", Some(q), n)?;
        let qd = match qd {
            Some(a) => floats("qd", Some(a), n)?,
            None if self.inner.differentiates() => zeros.clone(),
            None => {
                return Err(value_error(
                    "`qd` is required (the controller measures velocity)",
                ))
            }
        };
        let q_d = floats("q_d", Some(q_d), n)?;
        let qd_d = qd_d
            .map(|a| floats("qd_d", Some(a), n))
            .transpose()?
            .unwrap_or_else(|| zeros.clone());
        let qdd_d = qdd_d
            .map(|a| floats("qdd_d", Some(a), n))
            .transpose()?
            .unwrap_or_else(|| zeros.clone());
        let applied = tau_applied
            .map(|a| floats("tau_applied", Some(a), n))
            .transpose()?;
        self.status = self
            .inner
            .step(
                &q,
                &qd,
                dt.unwrap_or(self.period),
                applied.as_deref(),
                &q_d,
                &qd_d,
                &qdd_d,
                &mut self.tau,
            )
            .map_err(value_error)?;
        Ok(self.tau.clone().into_pyarray(py))
    }

    /// The last good estimate: `eps_hat` (USDE) or `d_hat` (the others); zero for PD.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut out = vec![0.0; self.inner.dof()];
        self.inner.estimate(&mut out).map_err(value_error)?;
        Ok(out.into_pyarray(py))
    }

    /// "ok", or why the last sample was rejected (e.g. "q[1] is not finite").
    #[getter]
    fn status(&self) -> String {
        self.status.to_string()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The estimator's name.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }

    /// Back to the state before the first tick (the parameters stay).
    fn reset(&mut self) {
        self.inner.reset();
        self.status = Status::Ok;
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(kind={:?}, dof={})",
            self.inner.kind().name(),
            self.inner.dof()
        )
    }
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

/// One controller's run of a scenario: its trace (the CLI's CSV columns) and metrics.
#[pyclass(module = "usde", frozen)]
struct RunResult {
    columns: Vec<(String, Vec<f64>)>,
    metrics: BTreeMap<String, Option<Vec<f64>>>,
    controller: &'static str,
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

    /// The trace as a pandas DataFrame, with the CLI's CSV columns (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas")?;
        let cols = self.columns(py)?;
        let order: Vec<&str> = self.columns.iter().map(|(n, _)| n.as_str()).collect();
        pandas.call_method1("DataFrame", (cols,))?.get_item(order)
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult(controller={:?}, samples={})",
            self.controller,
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
            let text = usde_urdf::read_text(Path::new(&s))
                .map_err(|e| PyOSError::new_err(format!("{s}: cannot read: {e}")))?;
            (s, text)
        }
    } else if let Ok(p) = scenario.extract::<std::path::PathBuf>() {
        let text = usde_urdf::read_text(&p)
            .map_err(|e| PyOSError::new_err(format!("{}: cannot read: {e}", p.display())))?;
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
/// as a `pathlib.Path`); returns {controller name: RunResult}. A run that would cost more than
/// `max_steps` plant steps or `max_samples` recorded samples per controller is refused before
/// it starts. Errors are the CLI's one-line messages.
#[pyfunction]
#[pyo3(signature = (scenario, max_steps=2e8, max_samples=2e7))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: Bound<'py, PyAny>,
    max_steps: f64,
    max_samples: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (source, text) = scenario_source(&scenario)?;
    let sc = usde_sim::Scenario::from_toml(&source, &text).map_err(value_error)?;
    sc.check_budget(&usde_sim::Budget {
        steps: max_steps,
        samples: max_samples,
    })
    .map_err(value_error)?;
    let out = PyDict::new(py);
    for &kind in sc.controllers() {
        let run = py
            .allow_threads(|| sc.run(kind, &|_| {}))
            .map_err(value_error)?;
        let m = &run.metrics;
        let mut metrics = BTreeMap::new();
        metrics.insert("rmse_e".to_string(), Some(m.rmse_e.clone()));
        metrics.insert("max_abs_e_late".to_string(), Some(m.max_abs_e_late.clone()));
        metrics.insert("rms_est_err".to_string(), m.rms_est_err.clone());
        metrics.insert("rms_truth".to_string(), m.rms_truth.clone());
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
fn _sweep<'py>(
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
    let dir = Path::new(&source)
        .parent()
        .map(|p| p.to_path_buf())
        .unwrap_or_default();
    let read = |path: &str| usde_urdf::read_text(&dir.join(path)).map_err(|e| e.to_string());
    let budget = usde_sim::Budget {
        steps: max_steps,
        samples: max_samples,
    };
    let mut all =
        sweep::prepare(&source, &text, &read, &axes, seeds, &budget).map_err(value_error)?;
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
        .allow_threads(|| sweep::run_points(&all, &axes, &stop, &|_| {}))
        .map_err(value_error)?;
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
    for m in sweep::METRICS {
        out.set_item(m, rows.iter().map(|r| r.metric(m)).collect::<Vec<_>>())?;
    }
    Ok(out)
}

#[pymodule]
fn _usde(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Arm>()?;
    m.add_class::<Controller>()?;
    m.add_class::<RunResult>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
