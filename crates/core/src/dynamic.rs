//! One loop object with its sizes known at run time: what the C ABI and the Python package wrap
//! (feature `alloc`). Here an arm's joint count (a URDF's) becomes the compile-time `N`
//! ([`crate::with_dof!`], over the one list of sizes in [`crate::dof`]) and a [`Kind`] named at
//! run time becomes the types of [`SampledLoop`] ([`Kind::compose`]): [`DynController`]
//! boxes one `SampledLoop` with its model and state when it is built, and then every
//! [`DynController::step`] is that loop's `step` (no allocation, no panic, bounded time), with
//! slices in and out checked against the joint count.
//!
//! ```
//! use usde_core::compose::Kind;
//! use usde_core::dynamic::{Config, DynArm, DynController};
//! let arm = DynArm::scara();
//! let mut ctl = DynController::new(&arm, &Config::new(Kind::Usde, 2, 1e-3))?;
//! let mut tau = [0.0; 2];
//! let status = ctl.step(&[0.1, 0.0], &[0.0, 0.0], 1e-3, None, &[0.0; 2], &[0.0; 2], &[0.0; 2], &mut tau)?;
//! assert!(status.is_ok() && tau.iter().all(|t| t.is_finite()));
//! # Ok::<(), usde_core::error::Error>(())
//! ```

extern crate alloc;

use alloc::boxed::Box;
use alloc::vec::Vec;

use crate::compose::{defaults, Compose, Gains, Kind};
use crate::control_loop::{
    Input, LoopOptions, LoopState, OnReject, OnRunaway, RunawayTorque, SampledLoop, Status,
    Velocity,
};
use crate::controller::Controller;
use crate::error::Error;
use crate::estimator::{Estimator, NdoScheme};
use crate::model::{Chain, ChainError, JointFriction, Link, RobotModel, Scara};
use crate::signal::Reference;
use crate::Vector;

pub use crate::dof::MAX_DOF;

#[doc(hidden)]
#[macro_export]
macro_rules! __dyn_arm_enum {
    ([] $(($d:literal $v:ident))*) => {
        /// An arm whose joint count is known at run time: the paper's SCARA or a serial chain of
        /// 1 to [`MAX_DOF`] joints. (Built once and copied into each controller, so the size of
        /// the largest chain is not worth a box.)
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone)]
        pub enum DynArm {
            /// The paper's SCARA (26).
            Scara(Scara),
            $(
                #[doc(hidden)]
                $v(Chain<$d>),
            )*
        }
    };
}

crate::__dofs!(__dyn_arm_enum![]);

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

/// Each joint's terms beyond the rigid bodies, for [`DynArm::chain_with`]: one value per joint,
/// or an empty slice for none.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointTerms<'a> {
    /// Rotor inertia reflected to the joint [kg m^2 or kg].
    pub armature: &'a [f64],
    /// Viscous friction [N m s/rad or N s/m].
    pub viscous: &'a [f64],
    /// Coulomb friction [N m or N].
    pub coulomb: &'a [f64],
}

#[doc(hidden)]
#[macro_export]
macro_rules! __with_arm_arms {
    ([$arm:expr, $m:ident, $n:ident, $body:expr] $(($d:literal $v:ident))*) => {
        match $arm {
            $crate::dynamic::DynArm::Scara($m) => {
                const $n: usize = 2;
                $body
            }
            $(
                $crate::dynamic::DynArm::$v($m) => {
                    const $n: usize = $d;
                    $body
                }
            )*
        }
    };
}

/// Runs `$body` with `$m` bound to the arm's model and `N` to its joint count.
macro_rules! with_arm {
    ($arm:expr, $m:ident, $n:ident => $body:expr) => {
        crate::__dofs!(__with_arm_arms![$arm, $m, $n, $body])
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __chain_arms {
    ([$links:expr, $g:expr, $make:ident] $(($d:literal $v:ident))*) => {
        match $links.len() {
            $( $d => $crate::dynamic::DynArm::$v($make::<$d>($links, $g)?), )*
            n => return Err(ArmError::JointCount(n)),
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
        Self::chain_with(links, JointTerms::default(), gravity)
    }

    /// [`DynArm::chain`] with each joint's rotor inertia ([`Chain::with_armature`]) and known
    /// friction ([`Chain::with_friction`], Coulomb velocity
    /// [`COULOMB_VELOCITY`](crate::model::COULOMB_VELOCITY)).
    pub fn chain_with(
        links: &[Link],
        terms: JointTerms<'_>,
        gravity: [f64; 3],
    ) -> Result<Self, ArmError> {
        fn make<const N: usize>(
            links: &[Link],
            (g, t): ([f64; 3], JointTerms<'_>),
        ) -> Result<Chain<N>, ArmError> {
            let array: [Link; N] = core::array::from_fn(|i| links[i]);
            let each = |v: &[f64]| -> [f64; N] {
                core::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
            };
            Chain::new(array, g.into())
                .and_then(|c| c.with_armature(each(t.armature)))
                .and_then(|c| {
                    c.with_friction(JointFriction {
                        viscous: each(t.viscous),
                        coulomb: each(t.coulomb),
                        coulomb_velocity: crate::model::COULOMB_VELOCITY,
                    })
                })
                .map_err(ArmError::Chain)
        }
        for v in [terms.armature, terms.viscous, terms.coulomb] {
            if !v.is_empty() && v.len() != links.len() {
                return Err(ArmError::JointCount(v.len()));
            }
        }
        let g = (gravity, terms);
        Ok(crate::__dofs!(__chain_arms![links, g, make]))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        with_arm!(self, _m, N => N)
    }

    /// Whether each joint is prismatic (the SCARA's are revolute).
    pub fn prismatic(&self) -> Vec<bool> {
        with_arm!(self, m, N => {
            let _ = N;
            Kinds::prismatic(m)
        })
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

impl DynArm {
    /// `H = -M'(q, q') q' + C(q, q') q' + G(q) + f(q')` of eq. (2), with the model's known
    /// friction: the part of the dynamics the USDE lumps into `eps = d - H` (eq. 4).
    pub fn h(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            check_len("H", out, N)?;
            out.copy_from_slice(RobotModel::h(model, &q, &qd).as_slice());
            Ok(())
        })
    }
}

impl DynArm {
    /// The model's known joint friction `f(q')` into `out` ([`Chain::with_friction`]; zero for
    /// the SCARA and for a chain without it).
    pub fn friction(&self, qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let qd = vector::<N>("qd", qd)?;
            check_len("friction", out, N)?;
            out.copy_from_slice(RobotModel::friction_torque(model, &qd).as_slice());
            Ok(())
        })
    }
}

/// A model's known friction per joint, as [`DynArm::friction_terms`] gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionTerms {
    /// Viscous friction per joint [N m s/rad or N s/m].
    pub viscous: Vec<f64>,
    /// Coulomb friction per joint [N m or N].
    pub coulomb: Vec<f64>,
    /// The velocity of the Coulomb term's `tanh` [rad/s or m/s].
    pub coulomb_velocity: f64,
}

impl DynArm {
    /// The model's known friction per joint (zeros for the SCARA and for a chain without it).
    pub fn friction_terms(&self) -> FrictionTerms {
        with_arm!(self, m, N => {
            let _ = N;
            m.friction_terms()
        })
    }

    /// The same arm with each joint's known viscous friction at most `largest[j]`
    /// ([`Chain::with_viscous_at_most`]; one non-negative bound per joint).
    pub fn with_viscous_at_most(&self, largest: &[f64]) -> Result<Self, Error> {
        check_len("friction bound", largest, self.dof())?;
        let mut out = self.clone();
        with_arm!(&mut out, m, N => {
            let _ = N;
            m.cap_viscous(largest);
        });
        Ok(out)
    }
}

/// A model's known friction (a chain's; the SCARA has none).
trait Friction {
    fn friction_terms(&self) -> FrictionTerms;
    fn cap_viscous(&mut self, largest: &[f64]);
}

impl Friction for Scara {
    fn friction_terms(&self) -> FrictionTerms {
        FrictionTerms {
            viscous: alloc::vec![0.0; 2],
            coulomb: alloc::vec![0.0; 2],
            coulomb_velocity: crate::model::COULOMB_VELOCITY,
        }
    }
    fn cap_viscous(&mut self, _largest: &[f64]) {}
}

impl<const N: usize> Friction for Chain<N> {
    fn friction_terms(&self) -> FrictionTerms {
        let f = self.friction();
        FrictionTerms {
            viscous: f.viscous.to_vec(),
            coulomb: f.coulomb.to_vec(),
            coulomb_velocity: f.coulomb_velocity,
        }
    }
    fn cap_viscous(&mut self, largest: &[f64]) {
        *self = self.with_viscous_at_most(&core::array::from_fn(|i| largest[i]));
    }
}

/// Which joints of a model move along their axis.
trait Kinds {
    fn prismatic(&self) -> Vec<bool>;
}

impl Kinds for Scara {
    fn prismatic(&self) -> Vec<bool> {
        alloc::vec![false; 2]
    }
}

impl<const N: usize> Kinds for Chain<N> {
    fn prismatic(&self) -> Vec<bool> {
        self.links()
            .iter()
            .map(|l| l.kind == crate::model::JointKind::Prismatic)
            .collect()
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

/// Everything a [`DynController`] is built from; per-joint entries have the arm's joint count.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// The estimator and controller.
    pub kind: Kind,
    /// Filter constant `k` \[s\] (USDE, MUDE; GMO `K_O = I/k`).
    pub k: f64,
    /// `K1` or `K2`, diagonal; `None`: [`defaults::BANDWIDTH`] times each `M_ii` at the zero
    /// pose (the same bandwidth on every arm).
    pub gains: Option<Vec<f64>>,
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
    /// Runaway limits on `|q - q_d|` per joint (infinity: none); `None`: the defaults
    /// ([`defaults::RUNAWAY_ERROR_RAD`], [`defaults::RUNAWAY_ERROR_M`] by the joint's kind).
    pub error_limits: Option<Vec<f64>>,
    /// Runaway limits on `|q'|` per joint (infinity: none); `None`: the defaults by the joint's
    /// kind ([`defaults::RUNAWAY_VELOCITY_RAD_S`], [`defaults::RUNAWAY_VELOCITY_M_S`]). A URDF's
    /// binding passes [`defaults::RUNAWAY_VELOCITY_FACTOR`] times its `<limit velocity>`.
    pub velocity_limits: Option<Vec<f64>>,
    /// The torque a rejected tick returns.
    pub on_reject: OnReject,
    /// The torque once the loop has run away (default: braking with `D_i = min(K_i,
    /// BRAKE_BANDWIDTH M_ii(0))`, [`defaults::BRAKE_BANDWIDTH`] = 10 /s: the feedback's gains,
    /// capped so that the sampled brake stays far from its own stability limit on a coupled
    /// arm).
    pub on_runaway: RunawayTorque,
    /// What a known friction too steep for the loop gets ([`FrictionCheck`]).
    pub friction_check: FrictionCheck,
    /// Where velocity comes from.
    pub velocity: Velocity,
}

/// What [`DynController::new`] does with a model friction too steep for the loop.
///
/// The MUDE, GMO, NDO and PD controllers compensate the model's known friction `f(q')`. Were the
/// arm to have less of it than the model says (a published URDF's `<dynamics damping>` is a
/// simulator hint, not a measurement), the excess would act as negative damping: on a joint
/// with viscous slope `b` and feedback gain `K` under controller (23) the sliding variable obeys
/// `M S' + (K - b) S + b eta e = ...`, so `b` beyond `K` (plus `eta M`) makes the loop unstable
/// whatever the estimator does at its own bandwidth (a 1e-3 kg m^2 wrist with a damping of 0.5
/// runs away at 500 /s). So each joint's viscous slope may be at most that joint's `K` (checked,
/// like `K` itself, when the controller is built). A friction the arm really has is safe to
/// leave partly uncompensated: the rest is part of the disturbance the estimator estimates. The
/// USDE, which knows only `M`, never compensates it.
///
/// The Coulomb term `F_c tanh(q'/v_c)` is not checked: its compensation is at most `F_c`, a
/// bounded push that cannot grow without bound (a joint pushed past its runaway limits by it
/// stops on [`Status::Runaway`]); and a friction the arm has is compensated stably at any
/// period, viscous or Coulomb, since the arm's own friction over the held sample,
/// `f(q'(t)) - f(q'[n])`, is monotone in the deviation and so only dissipates. Measured
/// (crates/urdf/tests/third_party.rs): a `friction` of 0.8 taken with `use` on an arm that has
/// none pushes the 1e-3 kg m^2 wrist of the iiwa-like file to its runaway limit under PD, the
/// MUDE and the GMO, where the latch stops it. Checking its slope at rest, `F_c / v_c`, as the
/// viscous one would cut every light joint's identified dry friction twenty to eighty fold (the
/// Panda's 0.2 to 0.8 N m against `K` of 0.1 to 1), so it is left to `auto` (a published
/// file's friction is left out) and to the runaway latch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionCheck {
    /// Cap the joint's viscous friction at the largest stable slope, and say so
    /// ([`DynController::friction_clamps`]). The default.
    #[default]
    Clamp,
    /// Refuse the controller ([`Error::FrictionSlope`], naming the joint, the slope and the
    /// largest stable one).
    Refuse,
    /// No check: for an estimator run along a log, whose torque drives nothing (never for a
    /// loop that commands a drive).
    Trust,
}

impl FrictionCheck {
    /// Its name: `clamp` or `refuse` in flags, Python and C (which parse them), `trust` (Rust
    /// only, for runs along logs).
    pub const fn name(self) -> &'static str {
        match self {
            FrictionCheck::Clamp => "clamp",
            FrictionCheck::Refuse => "refuse",
            FrictionCheck::Trust => "trust",
        }
    }
}

impl core::str::FromStr for FrictionCheck {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "clamp" => Ok(FrictionCheck::Clamp),
            "refuse" => Ok(FrictionCheck::Refuse),
            _ => Err(Error::UnknownName {
                name: "friction_check",
                expected: "\"clamp\" or \"refuse\"",
            }),
        }
    }
}

/// A joint whose model friction [`DynController::new`] capped ([`FrictionCheck::Clamp`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionClamp {
    /// The joint (0-based).
    pub joint: usize,
    /// The model's viscous slope [N m s/rad or N s/m].
    pub slope: f64,
    /// The bound it was capped at (the joint's `K`).
    pub largest: f64,
}

impl FrictionClamp {
    /// The words a front end warns with, the joint named as `joints` name it.
    pub fn describe<S: AsRef<str>>(&self, joints: &[S]) -> alloc::string::String {
        use alloc::string::ToString;
        let e = Error::FrictionSlope {
            joint: self.joint,
            slope: self.slope,
            largest: self.largest,
        };
        let mut text = e.describe(joints).to_string();
        text.push_str("; capped at it");
        text
    }
}

impl Config {
    /// The [`defaults`] for `dof` joints (`k`, `K` scaled by the arm's inertia, `eta` on every
    /// joint, `sigma`, the runaway limits) at the nominal period `period`, with no torque limits
    /// or bounds, measured velocity, holding on reject, braking on a runaway and a too steep
    /// friction clamped.
    pub fn new(kind: Kind, dof: usize, period: f64) -> Self {
        Self {
            kind,
            k: defaults::K,
            gains: None,
            eta: alloc::vec![defaults::ETA; dof],
            sigma: defaults::SIGMA,
            ndo_scheme: NdoScheme::Exponential,
            period,
            torque_limits: None,
            q_bounds: None,
            qd_bounds: None,
            error_limits: None,
            velocity_limits: None,
            on_reject: OnReject::Hold,
            on_runaway: RunawayTorque::Damp,
            friction_check: FrictionCheck::Clamp,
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
    kind: Kind,
    differentiates: bool,
    gains: Vec<f64>,
    k: f64,
    eta: Vec<f64>,
    clamps: Vec<FrictionClamp>,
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

/// The loop options of `cfg` for `N` joints, validated.
fn options<const N: usize>(cfg: &Config) -> Result<LoopOptions<N>, Error> {
    let mut options = LoopOptions::new(cfg.period)?
        .with_on_reject(cfg.on_reject)
        .with_velocity(cfg.velocity)?;
    if let Some(l) = &cfg.torque_limits {
        options = options.with_torque_limits(vector::<N>("torque_limits", l)?)?;
    }
    if cfg.q_bounds.is_some() || cfg.qd_bounds.is_some() {
        let inf = alloc::vec![f64::INFINITY; N];
        let q = vector::<N>("q_bounds", cfg.q_bounds.as_deref().unwrap_or(&inf))?;
        let qd = vector::<N>("qd_bounds", cfg.qd_bounds.as_deref().unwrap_or(&inf))?;
        options = options.with_bounds(q, qd)?;
    }
    Ok(options)
}

/// Binds a composed pair to a model and validated options, boxed behind [`Stepper`].
struct Binder<R: RobotModel<N>, const N: usize> {
    model: R,
    options: LoopOptions<N>,
}

impl<R, const N: usize> Compose<N, f64> for Binder<R, N>
where
    R: RobotModel<N> + 'static,
    R::Kinematics: Send,
{
    type Output = Box<dyn Stepper>;

    fn pair<E, C>(self, estimator: E, controller: C) -> Box<dyn Stepper>
    where
        E: Estimator<N> + 'static,
        C: Controller<N> + 'static,
    {
        let control = SampledLoop::with_options(estimator, controller, self.options);
        let state = control.init_state(&self.model);
        Box::new(Bound {
            model: self.model,
            control,
            state,
        })
    }
}

/// The feedback gains of `cfg` for `model`: given, or the default bandwidth times each `M_ii`
/// at the zero pose; each checked against what the period holds (`K_j / M_jj x period` at most
/// [`defaults::MAX_LOOP_GAIN`]).
fn feedback<R: RobotModel<N>, const N: usize>(
    model: &R,
    cfg: &Config,
) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let m = model.mass_matrix(&Vector::<N>::zeros());
    let brake = (0..N)
        .map(|i| defaults::BRAKE_BANDWIDTH * m[(i, i)])
        .collect();
    let gains = match &cfg.gains {
        Some(g) => {
            check_len("K", g, N)?;
            g.clone()
        }
        None => (0..N).map(|i| defaults::BANDWIDTH * m[(i, i)]).collect(),
    };
    for (joint, &k) in gains.iter().enumerate() {
        let loop_gain = k / m[(joint, joint)] * cfg.period;
        if loop_gain > defaults::MAX_LOOP_GAIN {
            return Err(Error::LoopGain {
                name: "K",
                joint,
                loop_gain,
                largest: defaults::MAX_LOOP_GAIN * m[(joint, joint)] / cfg.period,
            });
        }
    }
    Ok((gains, brake))
}

/// The default runaway limits of joint kinds `prismatic` (true: prismatic).
fn runaway_defaults(prismatic: &[bool]) -> (Vec<f64>, Vec<f64>) {
    let pick = |revolute: f64, linear: f64| -> Vec<f64> {
        prismatic
            .iter()
            .map(|&p| if p { linear } else { revolute })
            .collect()
    };
    (
        pick(defaults::RUNAWAY_ERROR_RAD, defaults::RUNAWAY_ERROR_M),
        pick(
            defaults::RUNAWAY_VELOCITY_RAD_S,
            defaults::RUNAWAY_VELOCITY_M_S,
        ),
    )
}

fn build<R, const N: usize>(
    model: R,
    cfg: &Config,
    (k, brake): (&[f64], &[f64]),
    prismatic: &[bool],
) -> Result<Box<dyn Stepper>, Error>
where
    R: RobotModel<N> + 'static,
    R::Kinematics: Send,
{
    let gains = Gains::<N>::diagonal(cfg.k, k, &cfg.eta, cfg.sigma, cfg.ndo_scheme)?;
    let (error, velocity) = runaway_defaults(prismatic);
    let error = vector::<N>(
        "error_limits",
        cfg.error_limits.as_deref().unwrap_or(&error),
    )?;
    let velocity = vector::<N>(
        "velocity_limits",
        cfg.velocity_limits.as_deref().unwrap_or(&velocity),
    )?;
    let on_runaway = match cfg.on_runaway {
        RunawayTorque::Damp => {
            let d = Vector::<N>::from_fn(|i, _| k[i].min(brake[i]));
            OnRunaway::Damp(d)
        }
        RunawayTorque::Zero => OnRunaway::Zero,
    };
    let options = options::<N>(cfg)?
        .with_runaway_limits(error, velocity)?
        .with_on_runaway(on_runaway)?;
    Ok(cfg.kind.compose(&gains, Binder { model, options }))
}

/// The joints whose known viscous friction `viscous` is beyond their feedback gain `k`, what
/// [`FrictionCheck`] refuses or clamps (a gain that is not positive is left to the pair's own
/// check). The one rule, for a [`DynController`] and a scenario's runs alike.
pub fn steep_friction(viscous: &[f64], k: &[f64]) -> Vec<FrictionClamp> {
    viscous
        .iter()
        .zip(k)
        .enumerate()
        .filter(|(_, (&b, &k))| k > 0.0 && b > k)
        .map(|(joint, (&slope, &largest))| FrictionClamp {
            joint,
            slope,
            largest,
        })
        .collect()
}

impl DynController {
    /// A controller for `arm` (copied into it); every parameter is validated here, the
    /// model's friction against the feedback gains ([`FrictionCheck`]).
    pub fn new(arm: &DynArm, cfg: &Config) -> Result<Self, Error> {
        let prismatic = arm.prismatic();
        let (gains, brake) = with_arm!(arm, m, N => feedback::<_, N>(m, cfg)?);
        // Controller (15) compensates no friction: nothing to check for the USDE.
        let clamps = match (cfg.friction_check, cfg.kind) {
            (FrictionCheck::Trust, _) | (_, Kind::Usde) => Vec::new(),
            _ => steep_friction(&arm.friction_terms().viscous, &gains),
        };
        let clamped;
        let arm = match (clamps.first(), cfg.friction_check) {
            (None, _) => arm,
            (Some(c), FrictionCheck::Refuse) => {
                return Err(Error::FrictionSlope {
                    joint: c.joint,
                    slope: c.slope,
                    largest: c.largest,
                })
            }
            (Some(_), _) => {
                clamped = arm.with_viscous_at_most(&gains)?;
                &clamped
            }
        };
        let inner = with_arm!(arm, m, N => build::<_, N>(*m, cfg, (&gains, &brake), &prismatic)?);
        Ok(Self {
            dof: arm.dof(),
            kind: cfg.kind,
            differentiates: matches!(cfg.velocity, Velocity::FromPosition { .. }),
            k: cfg.k,
            eta: cfg.eta.clone(),
            gains,
            clamps,
            inner,
        })
    }

    /// The feedback gains `K` per joint (`K1` of (15) or `K2` of (23)), as given or derived
    /// ([`Config::gains`]).
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }

    /// The filter constant `k` [s].
    pub fn k(&self) -> f64 {
        self.k
    }

    /// `eta` per joint [1/s].
    pub fn eta(&self) -> &[f64] {
        &self.eta
    }

    /// The joints whose model friction was scaled down to what the loop holds (empty unless
    /// [`FrictionCheck::Clamp`] had to): a front end warns with [`FrictionClamp::describe`].
    pub fn friction_clamps(&self) -> &[FrictionClamp] {
        &self.clamps
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The estimator kind.
    pub fn kind(&self) -> Kind {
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

/// One contact of a [`DynDetector`], with the joint count known at run time: the first
/// [`DynDetector::dof`] entries of `peak` and `external` are the joints'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynContact {
    /// First sample of the confirmed exceedance [s].
    pub onset: f64,
    /// When confirmed [s].
    pub detected: f64,
    /// First sample of the quiet spell that ended it (or the last sample, from `finish`) [s].
    pub end: f64,
    /// The last joint that exceeded (0-based): the contact is on its link or beyond.
    pub link: usize,
    /// Bit `j` set: joint `j` exceeded.
    pub joints: u32,
    /// Largest `|r_j|`.
    pub peak: [f64; MAX_DOF],
    /// The residual at the largest `|r_j| / b_j`: the estimated external torque.
    pub external: [f64; MAX_DOF],
}

/// One sample's result of a [`DynDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynDetection {
    /// A contact is under way after this sample.
    pub in_contact: bool,
    /// It was confirmed at this sample.
    pub started: bool,
    /// The contact that ended at this sample, if one did.
    pub ended: Option<DynContact>,
}

trait DetectorStep: Send + Sync {
    fn step(&mut self, t: f64, r: &[f64], qd: &[f64], tau: &[f64]) -> DynDetection;
    fn finish(&mut self) -> Option<DynContact>;
    fn reset(&mut self);
}

struct Detecting<const N: usize> {
    detector: crate::detect::Detector<N>,
    state: crate::detect::DetectorState<N>,
}

fn dyn_contact<const N: usize>(e: crate::detect::Event<N>) -> DynContact {
    let mut c = DynContact {
        onset: e.onset,
        detected: e.detected,
        end: e.end,
        link: e.link,
        joints: 0,
        peak: [0.0; MAX_DOF],
        external: [0.0; MAX_DOF],
    };
    for j in 0..N {
        c.joints |= u32::from(e.joints[j]) << j;
        c.peak[j] = e.peak[j];
        c.external[j] = e.external[j];
    }
    c
}

impl<const N: usize> DetectorStep for Detecting<N> {
    fn step(&mut self, t: f64, r: &[f64], qd: &[f64], tau: &[f64]) -> DynDetection {
        let v = |x: &[f64]| Vector::<N>::from_fn(|i, _| x[i]);
        let d = self
            .detector
            .step(&mut self.state, t, &v(r), &v(qd), &v(tau));
        DynDetection {
            in_contact: d.in_contact,
            started: d.started,
            ended: d.ended.map(dyn_contact),
        }
    }
    fn finish(&mut self) -> Option<DynContact> {
        self.detector.finish(&mut self.state).map(dyn_contact)
    }
    fn reset(&mut self) {
        self.state = self.detector.init_state();
    }
}

/// The collision detector ([`crate::detect::Detector`]) for a joint count known at run time
/// (bindings). Built once (this allocates); [`DynDetector::step`] allocates nothing.
pub struct DynDetector {
    dof: usize,
    inner: Box<dyn DetectorStep>,
}

impl core::fmt::Debug for DynDetector {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DynDetector")
            .field("dof", &self.dof)
            .finish_non_exhaustive()
    }
}

impl DynDetector {
    /// A detector for `base.len()` joints: the band `base + velocity |q'| + torque |tau|`
    /// (`velocity`, `torque`: `None` for zero slopes), `min_duration` [s] and `release`.
    pub fn new(
        base: &[f64],
        velocity: Option<&[f64]>,
        torque: Option<&[f64]>,
        min_duration: f64,
        release: f64,
    ) -> Result<Self, Error> {
        fn make<const N: usize>(
            base: &[f64],
            velocity: Option<&[f64]>,
            torque: Option<&[f64]>,
            min_duration: f64,
            release: f64,
        ) -> Result<Box<dyn DetectorStep>, Error> {
            let slope = |name, s: Option<&[f64]>| match s {
                Some(s) => vector::<N>(name, s),
                None => Ok(Vector::zeros()),
            };
            let band = crate::detect::Band {
                base: vector::<N>("base", base)?,
                velocity: slope("velocity", velocity)?,
                torque: slope("torque", torque)?,
            };
            let detector = crate::detect::Detector::new(band, min_duration, release)?;
            Ok(Box::new(Detecting {
                state: detector.init_state(),
                detector,
            }))
        }
        let dof = base.len();
        let inner = crate::with_dof!(dof, N => make::<N>(base, velocity, torque, min_duration, release)?,
            return Err(Error::DimensionMismatch { name: "base", expected: MAX_DOF, got: dof }));
        Ok(Self { dof, inner })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// One sample: the residual `r`, the velocity `qd` and torque `tau` the band is scheduled
    /// on (`dof` values each), at time `t` [s].
    pub fn step(
        &mut self,
        t: f64,
        r: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<DynDetection, Error> {
        for (name, x) in [("r", r), ("qd", qd), ("tau", tau)] {
            check_len(name, x, self.dof)?;
        }
        Ok(self.inner.step(t, r, qd, tau))
    }

    /// The contact under way, ended at the last sample (the end of a log).
    pub fn finish(&mut self) -> Option<DynContact> {
        self.inner.finish()
    }

    /// Back to no contact (the parameters stay).
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}
