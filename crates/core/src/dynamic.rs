//! One loop object with its sizes known at run time: what the C ABI and the Python package wrap
//! (feature `alloc`). It is the only place where an arm's joint count (a URDF's) and an estimator
//! named at run time become the compile-time `N` and types of [`SampledLoop`]: [`DynController`]
//! boxes one `SampledLoop` with its model and state when it is built, and then every
//! [`DynController::step`] is that loop's `step` (no allocation, no panic, bounded time), with
//! slices in and out checked against the joint count.
//!
//! ```
//! use usde_core::dynamic::{Config, DynArm, DynController, EstimatorKind};
//! let arm = DynArm::scara();
//! let mut ctl = DynController::new(&arm, &Config::new(EstimatorKind::Usde, 2, 1e-3))?;
//! let mut tau = [0.0; 2];
//! let status = ctl.step(&[0.1, 0.0], &[0.0, 0.0], 1e-3, None, &[0.0; 2], &[0.0; 2], &[0.0; 2], &mut tau)?;
//! assert!(status.is_ok() && tau.iter().all(|t| t.is_finite()));
//! # Ok::<(), usde_core::error::Error>(())
//! ```

extern crate alloc;

use alloc::boxed::Box;
use alloc::vec::Vec;

use crate::control_loop::{Input, LoopState, OnReject, SampledLoop, Status, Velocity};
use crate::controller::{Controller, MudeControl, UsdeControl};
use crate::error::Error;
use crate::estimator::{Estimator, Gmo, Mude, Ndo, NdoScheme, NoEstimator, Quantity, Usde};
use crate::model::{Chain, ChainError, Link, RobotModel, Scara};
use crate::signal::Reference;
use crate::{Matrix, Vector};

/// The largest joint count a [`DynArm`] holds.
pub const MAX_DOF: usize = 10;

/// An arm whose joint count is known at run time: the paper's SCARA or a serial chain of 1 to
/// [`MAX_DOF`] joints. (Built once and copied into each controller, so the size of the largest
/// chain is not worth a box.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum DynArm {
    /// The paper's SCARA (26).
    Scara(Scara),
    #[doc(hidden)]
    C1(Chain<1>),
    #[doc(hidden)]
    C2(Chain<2>),
    #[doc(hidden)]
    C3(Chain<3>),
    #[doc(hidden)]
    C4(Chain<4>),
    #[doc(hidden)]
    C5(Chain<5>),
    #[doc(hidden)]
    C6(Chain<6>),
    #[doc(hidden)]
    C7(Chain<7>),
    #[doc(hidden)]
    C8(Chain<8>),
    #[doc(hidden)]
    C9(Chain<9>),
    #[doc(hidden)]
    C10(Chain<10>),
}

/// Why an arm could not be built from links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmError {
    /// No links, or more than [`MAX_DOF`].
    JointCount(usize),
    /// A link was refused.
    Chain(ChainError),
}

impl core::fmt::Display for ArmError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArmError::JointCount(n) => {
                write!(f, "{n} moving joints; 1 to {MAX_DOF} are supported")
            }
            ArmError::Chain(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for ArmError {}

/// Runs `$body` with `$m` bound to the arm's model and `N` to its joint count.
macro_rules! with_arm {
    ($arm:expr, $m:ident, $n:ident => $body:expr) => {
        match $arm {
            DynArm::Scara($m) => {
                const $n: usize = 2;
                $body
            }
            DynArm::C1($m) => {
                const $n: usize = 1;
                $body
            }
            DynArm::C2($m) => {
                const $n: usize = 2;
                $body
            }
            DynArm::C3($m) => {
                const $n: usize = 3;
                $body
            }
            DynArm::C4($m) => {
                const $n: usize = 4;
                $body
            }
            DynArm::C5($m) => {
                const $n: usize = 5;
                $body
            }
            DynArm::C6($m) => {
                const $n: usize = 6;
                $body
            }
            DynArm::C7($m) => {
                const $n: usize = 7;
                $body
            }
            DynArm::C8($m) => {
                const $n: usize = 8;
                $body
            }
            DynArm::C9($m) => {
                const $n: usize = 9;
                $body
            }
            DynArm::C10($m) => {
                const $n: usize = 10;
                $body
            }
        }
    };
}

impl DynArm {
    /// The paper's SCARA, Table I.
    pub fn scara() -> Self {
        DynArm::Scara(Scara::paper())
    }

    /// A serial chain from its links (root to tip) and gravity in the root frame [m/s^2].
    pub fn chain(links: &[Link], gravity: [f64; 3]) -> Result<Self, ArmError> {
        fn make<const N: usize>(links: &[Link], g: [f64; 3]) -> Result<Chain<N>, ArmError> {
            let array: [Link; N] = core::array::from_fn(|i| links[i]);
            Chain::new(array, g.into()).map_err(ArmError::Chain)
        }
        Ok(match links.len() {
            1 => DynArm::C1(make(links, gravity)?),
            2 => DynArm::C2(make(links, gravity)?),
            3 => DynArm::C3(make(links, gravity)?),
            4 => DynArm::C4(make(links, gravity)?),
            5 => DynArm::C5(make(links, gravity)?),
            6 => DynArm::C6(make(links, gravity)?),
            7 => DynArm::C7(make(links, gravity)?),
            8 => DynArm::C8(make(links, gravity)?),
            9 => DynArm::C9(make(links, gravity)?),
            10 => DynArm::C10(make(links, gravity)?),
            n => return Err(ArmError::JointCount(n)),
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        with_arm!(self, _m, N => N)
    }

    /// `M(q)`, `C(q, q')` (Christoffel), `G(q)` and inverse dynamics `M q'' + C q' + G`, into
    /// row-major slices (`m` and `c` hold `dof^2` entries, the others `dof`).
    #[allow(clippy::too_many_arguments)]
    pub fn dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        m: &mut [f64],
        c: &mut [f64],
        g: &mut [f64],
        tau: &mut [f64],
    ) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd, qdd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?, vector::<N>("qdd", qdd)?);
            check_len("M", m, N * N)?;
            check_len("C", c, N * N)?;
            check_len("g", g, N)?;
            check_len("tau", tau, N)?;
            let mass = model.mass_matrix(&q);
            let cor = model.coriolis_matrix(&q, &qd);
            let grav = model.gravity(&q);
            let inv = mass * qdd + cor * qd + grav;
            for i in 0..N {
                for j in 0..N {
                    m[i * N + j] = mass[(i, j)];
                    c[i * N + j] = cor[(i, j)];
                }
                g[i] = grav[i];
                tau[i] = inv[i];
            }
            Ok(())
        })
    }
}

impl DynArm {
    /// `M'(q, q')` into a row-major slice of `dof^2` entries.
    pub fn mass_matrix_dot(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            check_len("Mdot", out, N * N)?;
            let m_dot = model.mass_matrix_dot(&q, &qd);
            for i in 0..N {
                for j in 0..N {
                    out[i * N + j] = m_dot[(i, j)];
                }
            }
            Ok(())
        })
    }
}

fn check_len(name: &'static str, s: &[f64], n: usize) -> Result<(), Error> {
    if s.len() == n {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            name,
            expected: n,
            got: s.len(),
        })
    }
}

fn vector<const N: usize>(name: &'static str, s: &[f64]) -> Result<Vector<N>, Error> {
    check_len(name, s, N)?;
    Ok(Vector::<N>::from_column_slice(s))
}

/// Which estimator (and its controller) a [`DynController`] runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorKind {
    /// USDE (9) with controller (15).
    Usde,
    /// MUDE (20) with controller (23).
    Mude,
    /// The NDO of Chen et al. with controller (23).
    Ndo,
    /// The GMO with `K_O = I/k` and controller (23).
    Gmo,
    /// Controller (23) with no estimate.
    Pd,
}

impl EstimatorKind {
    /// Every kind.
    pub const ALL: [EstimatorKind; 5] = [
        EstimatorKind::Pd,
        EstimatorKind::Ndo,
        EstimatorKind::Usde,
        EstimatorKind::Mude,
        EstimatorKind::Gmo,
    ];

    /// `usde`, `mude`, `ndo`, `gmo` or `pd`.
    pub fn name(&self) -> &'static str {
        match self {
            EstimatorKind::Usde => "usde",
            EstimatorKind::Mude => "mude",
            EstimatorKind::Ndo => "ndo",
            EstimatorKind::Gmo => "gmo",
            EstimatorKind::Pd => "pd",
        }
    }

    /// The kind of a name, as [`EstimatorKind::name`] spells it.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// What the estimate stands for.
    pub fn quantity(&self) -> Quantity {
        match self {
            EstimatorKind::Usde => Quantity::LumpedDynamics,
            EstimatorKind::Pd => Quantity::Nothing,
            _ => Quantity::Disturbance,
        }
    }
}

/// Everything a [`DynController`] is built from; per-joint entries have the arm's joint count.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The estimator and controller.
    pub kind: EstimatorKind,
    /// Filter constant `k` \[s\] (USDE, MUDE; GMO `K_O = I/k`).
    pub k: f64,
    /// `K1` or `K2`, diagonal.
    pub gains: Vec<f64>,
    /// `eta`, diagonal.
    pub eta: Vec<f64>,
    /// NDO `sigma` [1/s].
    pub sigma: f64,
    /// NDO sampled scheme.
    pub ndo_scheme: NdoScheme,
    /// Nominal period \[s\].
    pub period: f64,
    /// Per-joint torque limits, if any.
    pub torque_limits: Option<Vec<f64>>,
    /// Per-joint bounds on `|q|`, if any.
    pub q_bounds: Option<Vec<f64>>,
    /// Per-joint bounds on `|q'|`, if any.
    pub qd_bounds: Option<Vec<f64>>,
    /// The torque a rejected tick returns.
    pub on_reject: OnReject,
    /// Where velocity comes from.
    pub velocity: Velocity,
}

impl Config {
    /// The paper's gains for `dof` joints (`k = 0.02`, `K = 5`, `eta = 1`, `sigma = 50`) at the
    /// nominal period `period`, with no limits or bounds, measured velocity, holding on reject.
    pub fn new(kind: EstimatorKind, dof: usize, period: f64) -> Self {
        Self {
            kind,
            k: 0.02,
            gains: alloc::vec![5.0; dof],
            eta: alloc::vec![1.0; dof],
            sigma: 50.0,
            ndo_scheme: NdoScheme::Exponential,
            period,
            torque_limits: None,
            q_bounds: None,
            qd_bounds: None,
            on_reject: OnReject::Hold,
            velocity: Velocity::Measured,
        }
    }
}

/// One sampled loop, its model and its state, behind sizes known at run time.
trait Stepper: Send + Sync {
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        tau_applied: Option<&[f64]>,
        q_d: &[f64],
        qd_d: &[f64],
        qdd_d: &[f64],
        tau: &mut [f64],
    ) -> Status;
    fn estimate(&self, out: &mut [f64]);
    fn reset(&mut self);
}

struct Bound<R: RobotModel<N>, E: Estimator<N>, C: Controller<N>, const N: usize> {
    model: R,
    control: SampledLoop<E, C, N>,
    state: LoopState<E::Memory, N, f64, R::Kinematics>,
}

fn fixed<const N: usize>(s: &[f64]) -> Vector<N> {
    Vector::<N>::from_column_slice(s)
}

impl<R, E, C, const N: usize> Stepper for Bound<R, E, C, N>
where
    R: RobotModel<N> + 'static,
    E: Estimator<N> + 'static,
    C: Controller<N> + 'static,
    E::Memory: Send,
{
    fn step(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        tau_applied: Option<&[f64]>,
        q_d: &[f64],
        qd_d: &[f64],
        qdd_d: &[f64],
        tau: &mut [f64],
    ) -> Status {
        let mut input = Input::new(fixed::<N>(q), fixed::<N>(qd), dt);
        if let Some(t) = tau_applied {
            input = input.with_applied(fixed::<N>(t));
        }
        let r = Reference {
            q: fixed::<N>(q_d),
            qd: fixed::<N>(qd_d),
            qdd: fixed::<N>(qdd_d),
        };
        let out = self.control.step(&self.model, &mut self.state, &input, &r);
        tau.copy_from_slice(out.tau.as_slice());
        out.status
    }

    fn estimate(&self, out: &mut [f64]) {
        out.copy_from_slice(self.state.memory.estimate.as_slice());
    }

    fn reset(&mut self) {
        self.control.reset(&self.model, &mut self.state);
    }
}

/// A controller of any kind on any [`DynArm`], sized at run time. Built once (this allocates);
/// [`DynController::step`] then allocates nothing.
pub struct DynController {
    dof: usize,
    kind: EstimatorKind,
    differentiates: bool,
    inner: Box<dyn Stepper>,
}

impl core::fmt::Debug for DynController {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DynController")
            .field("dof", &self.dof)
            .field("kind", &self.kind)
            .finish_non_exhaustive()
    }
}

fn bind<R, E, C, const N: usize>(
    model: R,
    e: E,
    c: C,
    cfg: &Config,
) -> Result<Box<dyn Stepper>, Error>
where
    R: RobotModel<N> + 'static,
    E: Estimator<N> + 'static,
    C: Controller<N> + 'static,
    E::Memory: Send,
    R::Kinematics: Send,
{
    let mut control = SampledLoop::new(e, c, cfg.period)?
        .with_on_reject(cfg.on_reject)
        .with_velocity(cfg.velocity)?;
    if let Some(l) = &cfg.torque_limits {
        control = control.with_torque_limits(vector::<N>("torque_limits", l)?)?;
    }
    if cfg.q_bounds.is_some() || cfg.qd_bounds.is_some() {
        let inf = alloc::vec![f64::INFINITY; N];
        let q = vector::<N>("q_bounds", cfg.q_bounds.as_deref().unwrap_or(&inf))?;
        let qd = vector::<N>("qd_bounds", cfg.qd_bounds.as_deref().unwrap_or(&inf))?;
        control = control.with_bounds(q, qd)?;
    }
    let state = control.init_state(&model);
    Ok(Box::new(Bound {
        model,
        control,
        state,
    }))
}

fn build<R, const N: usize>(model: R, cfg: &Config) -> Result<Box<dyn Stepper>, Error>
where
    R: RobotModel<N> + 'static,
    R::Kinematics: Send,
{
    let gains: Matrix<N> = crate::error::diagonal("K", &cfg.gains)?;
    let eta: Matrix<N> = crate::error::diagonal("eta", &cfg.eta)?;
    let mc = MudeControl::new(gains, eta)?;
    match cfg.kind {
        EstimatorKind::Usde => {
            let uc = UsdeControl::new(gains, eta)?;
            bind(model, Usde::new(cfg.k)?, uc, cfg)
        }
        EstimatorKind::Mude => bind(model, Mude::new(cfg.k)?, mc, cfg),
        EstimatorKind::Gmo => bind(model, Gmo::<N>::with_filter_constant(cfg.k)?, mc, cfg),
        EstimatorKind::Ndo => {
            let ndo = Ndo::new(cfg.sigma)?.with_scheme(cfg.ndo_scheme);
            bind(model, ndo, mc, cfg)
        }
        EstimatorKind::Pd => bind(model, NoEstimator, mc, cfg),
    }
}

impl DynController {
    /// A controller for `arm` (copied into it); every parameter is validated here.
    pub fn new(arm: &DynArm, cfg: &Config) -> Result<Self, Error> {
        let inner = with_arm!(arm, m, N => build::<_, N>(*m, cfg)?);
        Ok(Self {
            dof: arm.dof(),
            kind: cfg.kind,
            differentiates: matches!(cfg.velocity, Velocity::FromPosition { .. }),
            inner,
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The estimator kind.
    pub fn kind(&self) -> EstimatorKind {
        self.kind
    }

    /// Whether it differentiates positions (then the measured `qd` is ignored).
    pub fn differentiates(&self) -> bool {
        self.differentiates
    }

    /// One tick of [`SampledLoop::step`]: every slice has [`DynController::dof`] entries (else
    /// `Err(DimensionMismatch)`, and nothing changes); the torque goes into `tau`. Allocates
    /// nothing.
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        q: &[f64],
        qd: &[f64],
        dt: f64,
        tau_applied: Option<&[f64]>,
        q_d: &[f64],
        qd_d: &[f64],
        qdd_d: &[f64],
        tau: &mut [f64],
    ) -> Result<Status, Error> {
        let n = self.dof;
        check_len("q", q, n)?;
        check_len("qd", qd, n)?;
        if let Some(t) = tau_applied {
            check_len("tau_applied", t, n)?;
        }
        check_len("q_d", q_d, n)?;
        check_len("qd_d", qd_d, n)?;
        check_len("qdd_d", qdd_d, n)?;
        check_len("tau", tau, n)?;
        Ok(self
            .inner
            .step(q, qd, dt, tau_applied, q_d, qd_d, qdd_d, tau))
    }

    /// The last good estimate (`eps_hat` or `d_hat`) into `out` (`dof` entries).
    pub fn estimate(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("estimate", out, self.dof)?;
        self.inner.estimate(out);
        Ok(())
    }

    /// Back to the state before the first tick.
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}
