//! `usde.Controller`: one estimator + controller loop, the hardware step of the core.

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{OnReject, RunawayTorque, Status, Velocity};
use usde_core::dof::MAX_DOF;
use usde_core::dynamic::{Config, DynController, FrictionCheck};
use usde_core::estimator::NdoScheme;

use crate::arm::Arm;
use crate::{float_vec, floats, value_error, Floats};

/// Controller(arm, kind, k=0.02, K=None, eta=None, period=1e-3, sigma=50.0,
///            torque_limits=None, q_bounds=None, qd_bounds=None, on_reject="hold",
///            velocity_filter=None, ndo_scheme="exponential", error_limits=None,
///            velocity_limits=None, on_runaway="damp", friction_check="clamp")
///
/// One estimator + controller loop with the hardware semantics of the core's SampledLoop:
/// bad samples (NaN, infinite, beyond the bounds, a bad dt) leave the estimator untouched and
/// return the `on_reject` torque; the estimator is fed the applied torque; `dt` is measured.
///
/// kind: "usde" (USDE (9) with controller (15), knows only M), "mude" (MUDE (20)), "ndo" (the
///     NDO of Chen et al.), "gmo" (momentum observer, K_O = I/k), all with controller (23), or
///     "pd" (controller (23) without an estimate).
/// k: filter constant [s] of 1/(k s + 1); typical 0.01 to 0.3 (Remark 2).
/// K, eta: diagonal gains K1 = K2 and eta of S = e' + eta e. Default K: a 40 rad/s bandwidth
///     scaled by the arm's inertia (K_i = 40 M_ii at the zero pose), so it means the same on
///     every arm; a K the period cannot hold (K_j / M_jj x period above 1) is refused, naming
///     the joint and the largest safe value. Default eta: 1 per joint.
/// period: nominal period [s] (the first tick's interval).
/// sigma: the NDO's constant [1/s]; the paper's 50.
/// torque_limits, q_bounds, qd_bounds: per joint; None for none.
/// on_reject: "hold" (the last command) or "zero".
/// velocity_filter: time constant [s] to differentiate positions; None: measured velocity.
/// ndo_scheme: "exponential" (stable for every period) or "forward-euler".
/// error_limits, velocity_limits: runaway limits on |q - q_d| and |qd| per joint (inf: none);
///     default pi/2 rad (0.5 m) and twice the URDF's <limit velocity> (else 10 rad/s, 2 m/s).
///     Past one, the tick's status is "runaway: ..." and the loop stops pushing: that tick
///     and every later one until reset() return the on_runaway torque.
/// on_runaway: "damp" (tau = -D qd, D = min(K, 10 M_ii(0)): no positive work, zero on a
///     blocked arm; the default) or "zero" (the arm coasts, and falls under gravity).
/// friction_check: what a model friction too steep for the loop gets (its viscous slope, the
///     URDF's damping, beyond the joint's K): "clamp" (scaled down to K, with a
///     UserWarning naming the joint; the default) or "refuse" (usde.Error).
///
/// usde.Error (a ValueError) names a refused parameter.
#[pyclass(module = "usde")]
pub(crate) struct Controller {
    inner: DynController,
    period: f64,
    status: Status,
    /// The arm's joints' names (for the status).
    names: Vec<String>,
    /// The arm, whose links a wrench is asked at.
    arm: Py<Arm>,
}

#[pymethods]
impl Controller {
    /// A controller for `arm`: `kind` is "usde" (with controller 15), "mude", "ndo", "gmo"
    /// (with controller 23) or "pd". `k` [s] is the filter constant, `K` and `eta` the diagonal
    /// gains (default: a 40 rad/s bandwidth times each M_ii, and 1), `period` [s] the nominal
    /// period, `sigma` [1/s] the
    /// NDO's constant; `torque_limits`, `q_bounds`, `qd_bounds` per joint (None: none);
    /// `on_reject` "hold" or "zero"; `velocity_filter` [s] to differentiate positions (None:
    /// measured velocity); `ndo_scheme` "exponential" or "forward-euler".
    #[new]
    #[pyo3(signature = (arm, kind, k=defaults::K, K=None, eta=None, period=defaults::PERIOD, sigma=defaults::SIGMA,
        torque_limits=None, q_bounds=None, qd_bounds=None, on_reject="hold",
        velocity_filter=None, ndo_scheme="exponential", error_limits=None, velocity_limits=None,
        on_runaway="damp", friction_check="clamp"))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        arm: Bound<'_, Arm>,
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
        error_limits: Option<Bound<'_, PyAny>>,
        velocity_limits: Option<Bound<'_, PyAny>>,
        on_runaway: &str,
        friction_check: &str,
    ) -> PyResult<Self> {
        let handle = arm.clone().unbind();
        let arm = arm.borrow();
        let n = arm.arm.dof();
        let kind = kind
            .parse::<Kind>()
            .map_err(|e| value_error(format!("`kind` = {kind:?}: {e}")))?;
        let mut cfg = Config::new(kind, n, period);
        cfg.k = k;
        cfg.sigma = sigma;
        if let Some(K) = K {
            cfg.gains = Some(float_vec("K", &K, n)?);
        }
        if let Some(eta) = eta {
            cfg.eta = float_vec("eta", &eta, n)?;
        }
        let opt = |name: &str, a: Option<Bound<'_, PyAny>>| -> PyResult<Option<Vec<f64>>> {
            a.map(|a| float_vec(name, &a, n)).transpose()
        };
        cfg.torque_limits = opt("torque_limits", torque_limits)?;
        cfg.q_bounds = opt("q_bounds", q_bounds)?;
        cfg.qd_bounds = opt("qd_bounds", qd_bounds)?;
        cfg.error_limits = opt("error_limits", error_limits)?;
        cfg.velocity_limits =
            opt("velocity_limits", velocity_limits)?.or_else(|| arm.velocity_limits.clone());
        cfg.on_reject = on_reject
            .parse::<OnReject>()
            .map_err(|e| value_error(format!("{e}, got {on_reject:?}")))?;
        cfg.ndo_scheme = ndo_scheme
            .parse::<NdoScheme>()
            .map_err(|e| value_error(format!("{e}, got {ndo_scheme:?}")))?;
        cfg.on_runaway = on_runaway
            .parse::<RunawayTorque>()
            .map_err(|e| value_error(format!("{e}, got {on_runaway:?}")))?;
        cfg.friction_check = friction_check
            .parse::<FrictionCheck>()
            .map_err(|e| value_error(format!("{e}, got {friction_check:?}")))?;
        if let Some(filter) = velocity_filter {
            cfg.velocity = Velocity::FromPosition { filter };
        }
        let inner =
            DynController::new(&arm.arm, &cfg).map_err(|e| value_error(e.describe(&arm.names)))?;
        for c in inner.friction_clamps() {
            crate::warn(py, &c.describe(&arm.names))?;
        }
        Ok(Controller {
            inner,
            period,
            status: Status::Ok,
            names: arm.names.clone(),
            arm: handle,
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
        let zeros = [0.0; MAX_DOF];
        let or_zeros = |name: &str, a: Option<Bound<'_, PyAny>>| -> PyResult<Option<Floats>> {
            a.map(|a| floats(name, &a, n)).transpose()
        };
        let q = floats("q", &q, n)?;
        let qd = match qd {
            Some(a) => Some(floats("qd", &a, n)?),
            None if self.inner.differentiates() => None,
            None => {
                return Err(value_error(
                    "`qd` is required (the controller measures velocity)",
                ))
            }
        };
        let q_d = floats("q_d", &q_d, n)?;
        let qd_d = or_zeros("qd_d", qd_d)?;
        let qdd_d = or_zeros("qdd_d", qdd_d)?;
        let applied = or_zeros("tau_applied", tau_applied)?;
        let dt = dt.unwrap_or(self.period);
        let mut tau = [0.0; MAX_DOF];
        self.status = self
            .inner
            .step(
                q.as_slice(),
                qd.as_ref().map_or(&zeros[..n], Floats::as_slice),
                dt,
                applied.as_ref().map(Floats::as_slice),
                q_d.as_slice(),
                qd_d.as_ref().map_or(&zeros[..n], Floats::as_slice),
                qdd_d.as_ref().map_or(&zeros[..n], Floats::as_slice),
                &mut tau[..n],
            )
            .map_err(value_error)?;
        Ok(tau[..n].to_vec().into_pyarray(py))
    }

    /// The last good external-torque residual: `d_hat` (MUDE, GMO, NDO), `eps_hat + H_f`
    /// (USDE: its estimate plus the model's `H` through its own filter); zero for PD. What
    /// `Detector.step` takes.
    #[getter]
    fn residual<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut out = vec![0.0; self.inner.dof()];
        self.inner.residual(&mut out).map_err(value_error)?;
        Ok(out.into_pyarray(py))
    }

    /// From the next tick on, estimates the wrench at the point `offset` [m] (default: the
    /// origin) of `link` (default: the tip), in `frame` "world" or "link", with `damping` =
    /// (lambda, epsilon) (default (0.01, 0.01)): after each tick whose sample was used, from
    /// its `q` and `residual` (`Arm.wrench`, each tick's eigenproblem started from the last
    /// one's; about 1.5 us a tick on the Panda-like arm). Replaces an earlier one (and its tare).
    #[pyo3(signature = (link=None, offset=None, frame="world", damping=None))]
    fn wrench_at(
        &mut self,
        py: Python<'_>,
        link: Option<String>,
        offset: Option<Bound<'_, PyAny>>,
        frame: &str,
        damping: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let arm = self.arm.borrow(py);
        let at = arm.point(link.as_deref(), offset.as_ref())?;
        let (frame, damping) = (
            crate::arm::frame_of(frame)?,
            crate::arm::damping_of(damping.as_ref())?,
        );
        let sensor = usde_core::dynamic::DynWrench::new(&arm.arm, at, damping, frame)
            .map_err(value_error)?;
        self.inner.set_wrench(Some(sensor)).map_err(value_error)
    }

    /// The last wrench (`wrench_at`), less its tare: a dict of `force` [N], `torque` [N m],
    /// `singular_values`, `directions` and `damped`, as `Arm.wrench` gives it; None before
    /// `wrench_at` or its first good tick.
    #[getter]
    fn wrench<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        match self.inner.wrench().and_then(|s| s.last()) {
            None => Ok(None),
            Some(w) => crate::arm::wrench_dict(py, w).map(Some),
        }
    }

    /// Zeroes the wrench at the last tick (as a force/torque sensor is zeroed at a pose):
    /// that wrench is subtracted from every later one. Returns the tare (force then torque).
    fn tare_wrench<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let sensor = self
            .inner
            .wrench_mut()
            .ok_or_else(|| value_error("no wrench to tare: call wrench_at(link) first"))?;
        if !sensor.tare() {
            return Err(value_error(
                "no wrench to tare yet: step the controller on a good sample first",
            ));
        }
        Ok(sensor.tare_value().to_vec().into_pyarray(py))
    }

    /// The last good estimate: `eps_hat` (USDE) or `d_hat` (the others); zero for PD.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut out = vec![0.0; self.inner.dof()];
        self.inner.estimate(&mut out).map_err(value_error)?;
        Ok(out.into_pyarray(py))
    }

    /// "ok", or why the last sample was rejected, the joint named (e.g. "q of joint `elbow`
    /// is not finite"): the words of the CLI's `status_message` and C's
    /// `usde_controller_status_message`.
    #[getter]
    fn status(&self) -> String {
        self.status.describe(&self.names).to_string()
    }

    /// The last status for machines: "ok", "not-finite", "out-of-bounds", "runaway",
    /// "bad-period" or "non-finite-output" (the CLI's `status` column).
    #[getter]
    fn status_code(&self) -> &'static str {
        self.status.code()
    }

    /// The signal the last status is about ("q", "qd" or "tau_applied"), or None.
    #[getter]
    fn status_signal(&self) -> Option<String> {
        self.status.signal().map(|s| s.to_string())
    }

    /// The joint the last status is about, as a 0-based index, or None.
    #[getter]
    fn status_joint(&self) -> Option<usize> {
        self.status.joint()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    /// The feedback gains K per joint (K1 of (15) or K2 of (23)), as given or derived from the
    /// arm's inertia.
    #[getter]
    #[allow(non_snake_case)]
    fn K<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.gains().to_vec().into_pyarray(py)
    }

    /// The filter constant k [s].
    #[getter]
    fn k(&self) -> f64 {
        self.inner.k()
    }

    /// eta per joint [1/s].
    #[getter]
    fn eta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.eta().to_vec().into_pyarray(py)
    }

    /// What the controller changed when it was built (a model friction scaled down to what the
    /// loop holds, naming the joint), one string each: the words of its UserWarnings and of C's
    /// `usde_controller_warnings`.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner
            .friction_clamps()
            .iter()
            .map(|c| c.describe(&self.names))
            .collect()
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
