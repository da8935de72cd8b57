//! [`DynController`]: any kind's loop on any [`DynArm`], its [`Config`] and the friction check.

extern crate alloc;

use alloc::boxed::Box;
use alloc::vec::Vec;

use super::{check_len, vector, with_arm, DynArm, DynWrench};
use crate::compose::{defaults, Compose, Gains, Kind};
use crate::control_loop::{
    Input, LoopOptions, LoopState, OnReject, OnRunaway, RunawayTorque, SampledLoop, Status,
    Velocity,
};
use crate::controller::{Controller, NoControl};
use crate::error::Error;
use crate::estimator::{Estimator, NdoScheme};
use crate::model::RobotModel;
use crate::signal::Reference;
use crate::Vector;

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
    /// What [`DynController::new`] does with a model friction too steep for the loop
    /// ([`FrictionCheck`]).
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
    pub friction_check: FrictionCheck,
    /// Where velocity comes from.
    pub velocity: Velocity,
}

/// What a controller does with a model friction too steep for the loop: a joint's viscous slope
/// beyond its feedback gain `K` (the Coulomb term is not checked; a runaway it pushes is caught
/// by the runaway status). Why: `Config::friction_check`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrictionCheck {
    /// Cap the joint's viscous friction at the largest stable slope, and say so (the
    /// controller's friction clamps, a warning). The default.
    #[default]
    Clamp = 0,
    /// Refuse the controller, naming the joint, the slope and the largest stable one.
    Refuse = 1,
}

crate::error::choices!(FrictionCheck, "friction_check", "\"clamp\" or \"refuse\"", {
    Clamp = "clamp",
    Refuse = "refuse",
});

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

/// One tick's signals as slices, each already checked against the joint count.
pub(super) struct Tick<'a> {
    pub q: &'a [f64],
    pub qd: &'a [f64],
    pub dt: f64,
    pub tau_applied: Option<&'a [f64]>,
    pub q_d: &'a [f64],
    pub qd_d: &'a [f64],
    pub qdd_d: &'a [f64],
}

/// One sampled loop, its model and its state, behind sizes known at run time.
pub(super) trait Stepper: Send + Sync {
    fn step(&mut self, tick: &Tick<'_>, tau: &mut [f64]) -> Status;
    fn estimate(&self, out: &mut [f64]);
    fn residual(&self, out: &mut [f64]);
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
    fn step(&mut self, tick: &Tick<'_>, tau: &mut [f64]) -> Status {
        let mut input = Input::new(fixed::<N>(tick.q), fixed::<N>(tick.qd), tick.dt);
        if let Some(t) = tick.tau_applied {
            input = input.with_applied(fixed::<N>(t));
        }
        let r = Reference {
            q: fixed::<N>(tick.q_d),
            qd: fixed::<N>(tick.qd_d),
            qdd: fixed::<N>(tick.qdd_d),
        };
        let out = self.control.step(&self.model, &mut self.state, &input, &r);
        tau.copy_from_slice(out.tau.as_slice());
        out.status
    }

    fn estimate(&self, out: &mut [f64]) {
        out.copy_from_slice(self.state.memory.estimate.as_slice());
    }

    fn residual(&self, out: &mut [f64]) {
        out.copy_from_slice(self.state.memory.residual.as_slice());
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
    /// The wrench at a point, from each good tick's residual ([`DynController::set_wrench`]).
    wrench: Option<DynWrench>,
}

impl core::fmt::Debug for DynController {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("DynController")
            .field("dof", &self.dof)
            .field("kind", &self.kind)
            .finish_non_exhaustive()
    }
}

/// The loop options of `cfg` for `N` joints, validated (the residual on: the bindings' loops
/// all give it).
pub(super) fn options<const N: usize>(cfg: &Config) -> Result<LoopOptions<N>, Error> {
    let mut options = LoopOptions::new(cfg.period)?
        .with_on_reject(cfg.on_reject)
        .with_velocity(cfg.velocity)?
        .with_residual(true);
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

/// Binds a composed pair to a model and validated options, boxed behind [`Stepper`]; `alone`:
/// the estimator with [`NoControl`] instead of the pair's controller.
pub(super) struct Binder<R: RobotModel<N>, const N: usize> {
    pub(super) model: R,
    pub(super) options: LoopOptions<N>,
    pub(super) alone: bool,
}

impl<R: RobotModel<N> + 'static, const N: usize> Binder<R, N>
where
    R::Kinematics: Send,
{
    fn bind<E, C>(self, estimator: E, controller: C) -> Box<dyn Stepper>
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
        if self.alone {
            self.bind(estimator, NoControl)
        } else {
            self.bind(estimator, controller)
        }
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
    let brake = (0..N).map(|i| defaults::brake_gain(m[(i, i)])).collect();
    let gains = match &cfg.gains {
        Some(g) => {
            check_len("K", g, N)?;
            g.clone()
        }
        None => (0..N).map(|i| defaults::feedback_gain(m[(i, i)])).collect(),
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
    Ok(cfg.kind.compose(
        &gains,
        Binder {
            model,
            options,
            alone: false,
        },
    ))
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
        let clamps = match cfg.kind {
            Kind::Usde => Vec::new(),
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
            wrench: None,
        })
    }

    /// Estimates a wrench from now on (`Some`), or stops (`None`): after each tick whose sample
    /// was used, `sensor` is stepped on its `q` and the residual ([`DynController::wrench`]).
    /// Its arm should be this controller's (the joint counts are checked).
    pub fn set_wrench(&mut self, sensor: Option<DynWrench>) -> Result<(), Error> {
        if let Some(s) = &sensor {
            if s.dof() != self.dof {
                return Err(Error::DimensionMismatch {
                    name: "wrench sensor's joints",
                    expected: self.dof,
                    got: s.dof(),
                });
            }
        }
        self.wrench = sensor;
        Ok(())
    }

    /// The wrench sensor, if one is set: its last estimate, its tare.
    pub fn wrench(&self) -> Option<&DynWrench> {
        self.wrench.as_ref()
    }

    /// The wrench sensor, to tare it.
    pub fn wrench_mut(&mut self) -> Option<&mut DynWrench> {
        self.wrench.as_mut()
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
        let tick = Tick {
            q,
            qd,
            dt,
            tau_applied,
            q_d,
            qd_d,
            qdd_d,
        };
        let status = self.inner.step(&tick, tau);
        if let (Some(sensor), Status::Ok) = (&mut self.wrench, &status) {
            let mut residual = [0.0; crate::dof::MAX_DOF];
            self.inner.residual(&mut residual[..n]);
            // A sample the loop used is finite, so the estimate should not fail on it; if it
            // does, no wrench is better than the last one passed off as this tick's.
            if sensor.step(q, &residual[..n]).is_err() {
                sensor.reset();
            }
        }
        Ok(status)
    }

    /// The last good external-torque residual into `out` (`dof` entries): `d_hat` of the
    /// MUDE, GMO and NDO, `eps_hat + H_f` of the USDE ([`Estimator::residual`]), zero for PD;
    /// what [`super::DynDetector::step`] takes.
    pub fn residual(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("residual", out, self.dof)?;
        self.inner.residual(out);
        Ok(())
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
        if let Some(s) = &mut self.wrench {
            s.reset();
        }
    }
}
