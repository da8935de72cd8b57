//! An estimator and a controller composed into one loop, with the order within a tick fixed:
//!
//! 1. measure `y[n]` (and, if the drive reports it, the torque it applied over the last period)
//!    and the period `dt[n]` since the last tick;
//! 2. the model's one dynamics pass fills the loop's [`Data`] at `y[n]`;
//! 3. the estimator updates from `y[n]` and the torque applied since the last sample;
//! 4. the controller computes `tau[n]` from the same [`Data`], the reference and the estimate;
//!    `tau[n]` is clamped to the torque limits;
//! 5. the drive applies `tau[n]` until `n + 1`.
//!
//! The torque does not feed through to the estimate within a tick, so there is no algebraic
//! loop. [`SampledLoop::step`] is what goes into a real-time loop: it allocates nothing, locks
//! nothing, prints nothing, never panics, and runs in bounded time.
//!
//! **On hardware**:
//!
//! * *Bad samples.* A NaN or infinite `q`, `q'`, applied torque or `dt`, a non-positive `dt`, or
//!   `|q_i|`, `|q'_i|` beyond the bounds given at construction: the estimator is left untouched,
//!   the [`Status`] says what was wrong, and the torque follows the [`OnReject`] policy (hold the
//!   last command, or zero). A rejected tick is as if it had not happened, except that its
//!   period and the torque applied during it count toward the interval that the next accepted
//!   sample closes; so after bad samples the loop goes on exactly as a loop that never saw them
//!   and whose next period was their sum (tested bit for bit). If the estimate or the torque
//!   comes out non-finite, the estimator's memory is rolled back and the tick is rejected too.
//! * *The torque actually applied.* The estimator is fed the torque applied over the last
//!   interval, never the unclamped command (it would integrate the clipping as a disturbance and
//!   wind up): the drive's report when the input carries one, else the loop's own clamped
//!   command. Torque limits are per joint ([`SampledLoop::with_torque_limits`]).
//! * *A measured period.* Every tick takes its `dt`; the estimators' coefficients follow
//!   `a = exp(-h/k)` with `h` the length of the interval since the last accepted sample, and
//!   their realizations follow `h` as each estimator's module states (the USDE's stays exact).
//! * *Velocity from position.* [`Velocity::FromPosition`]: the backward difference of the
//!   measured positions through a first-order low-pass, `v[n] = a v[n-1] + (1 - a) (q[n] -
//!   q[n-1])/h`, `a = exp(-h/T_v)`, zero at the first sample (the arm starts at rest).
//!
//! [`ContinuousLoop`] is the same composition in continuous time, for a simulator that
//! integrates the estimator state with the plant.

use core::fmt;

use crate::controller::Controller;
use crate::error::{positive, positive_entries, Error};
use crate::estimator::Estimator;
use crate::filter::{LowPass, Pole};
use crate::model::{Data, RobotModel};
use crate::signal::{Measurement, Reference};
use crate::{all_finite, Real, Vector};

/// What a tick receives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input<const N: usize, T = f64> {
    /// Measured joint positions `q[n]`.
    pub q: Vector<N, T>,
    /// Measured joint velocities `q'[n]` (ignored with [`Velocity::FromPosition`]).
    pub qd: Vector<N, T>,
    /// Time since the last tick \[s\] (for the first tick, the nominal period).
    pub dt: T,
    /// The torque the drive applied over the last period, if it reports one; else the loop
    /// assumes its own clamped command was applied.
    pub tau_applied: Option<Vector<N, T>>,
}

impl<T: Real, const N: usize> Input<N, T> {
    /// A sample of positions and velocities, `dt` after the last one.
    pub fn new(q: Vector<N, T>, qd: Vector<N, T>, dt: T) -> Self {
        Self {
            q,
            qd,
            dt,
            tau_applied: None,
        }
    }

    /// A sample of positions only (for a loop with [`Velocity::FromPosition`]).
    pub fn position(q: Vector<N, T>, dt: T) -> Self {
        Self::new(q, Vector::zeros(), dt)
    }

    /// A measurement, `dt` after the last one.
    pub fn measured(y: &Measurement<N, T>, dt: T) -> Self {
        Self::new(y.q, y.qd, dt)
    }

    /// The same input with the torque the drive reports having applied over the last period.
    pub fn with_applied(self, tau: Vector<N, T>) -> Self {
        Self {
            tau_applied: Some(tau),
            ..self
        }
    }
}

/// Which measured signal a [`Status`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Joint positions `q`.
    Position,
    /// Joint velocities `q'` (measured, or differentiated from positions).
    Velocity,
    /// The applied torque reported by the drive.
    AppliedTorque,
    /// The tracking error `e = q - q_d`.
    TrackingError,
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Signal::Position => "q",
            Signal::Velocity => "qd",
            Signal::AppliedTorque => "tau_applied",
            Signal::TrackingError => "e",
        })
    }
}

/// What became of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Status {
    /// The sample was used.
    #[default]
    Ok,
    /// A NaN or infinite entry of `signal` at `joint` (0-based).
    NotFinite {
        /// The signal.
        signal: Signal,
        /// The joint.
        joint: usize,
    },
    /// `|signal[joint]|` beyond its bound.
    OutOfBounds {
        /// The signal.
        signal: Signal,
        /// The joint.
        joint: usize,
    },
    /// A runaway: the tracking error or the velocity of `joint` past its runaway limit
    /// ([`LoopOptions::with_runaway_limits`]). The loop stops pushing: this tick and every
    /// later one until [`SampledLoop::reset`] return the [`OnRunaway`] torque and this status
    /// (the first tick's signal, value and limit).
    Runaway {
        /// [`Signal::TrackingError`] or [`Signal::Velocity`].
        signal: Signal,
        /// The joint.
        joint: usize,
        /// `|signal|` at the tick it was caught [rad, m, rad/s or m/s].
        value: f64,
        /// Its runaway limit.
        limit: f64,
    },
    /// `dt` is NaN, infinite, zero or negative (this tick's time is not counted).
    BadPeriod,
    /// The estimate or the torque came out non-finite (the estimator was rolled back).
    NonFiniteOutput,
}

impl Status {
    /// Whether the sample was used.
    pub fn is_ok(&self) -> bool {
        *self == Status::Ok
    }

    /// Its code for machines (CSV columns, Python's `status_code`): `ok`, `not-finite`,
    /// `out-of-bounds`, `bad-period` or `non-finite-output`.
    pub fn code(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NotFinite { .. } => "not-finite",
            Status::OutOfBounds { .. } => "out-of-bounds",
            Status::Runaway { .. } => "runaway",
            Status::BadPeriod => "bad-period",
            Status::NonFiniteOutput => "non-finite-output",
        }
    }

    /// The signal it is about, if any.
    pub fn signal(&self) -> Option<Signal> {
        match self {
            Status::NotFinite { signal, .. }
            | Status::OutOfBounds { signal, .. }
            | Status::Runaway { signal, .. } => Some(*signal),
            _ => None,
        }
    }

    /// The joint it is about (0-based), if any: for machine fields only.
    pub fn joint(&self) -> Option<usize> {
        match self {
            Status::NotFinite { joint, .. }
            | Status::OutOfBounds { joint, .. }
            | Status::Runaway { joint, .. } => Some(*joint),
            _ => None,
        }
    }

    /// The one spelling for people, with the joints named: ``q of joint `elbow` is not
    /// finite``. `joints` are the arm's joint names, root to tip; a joint beyond them is
    /// called by its number from 1 (as the columns `q1`, `q2`, ... are). Plain
    /// [`Display`](fmt::Display) is this with no names.
    pub fn describe<'a, S: AsRef<str>>(&self, joints: &'a [S]) -> Described<'a, S> {
        Described {
            status: *self,
            joints,
        }
    }
}

/// A [`Status`] spelled for people ([`Status::describe`]).
#[derive(Debug, Clone, Copy)]
pub struct Described<'a, S> {
    status: Status,
    joints: &'a [S],
}

impl<S: AsRef<str>> fmt::Display for Described<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let joint = |f: &mut fmt::Formatter<'_>, j: usize| match self.joints.get(j) {
            Some(name) => write!(f, "joint `{}`", name.as_ref()),
            None => write!(f, "joint {}", j + 1),
        };
        match self.status {
            Status::Ok => f.write_str("ok"),
            Status::NotFinite { signal, joint: j } => {
                write!(f, "{signal} of ")?;
                joint(f, j)?;
                f.write_str(" is not finite")
            }
            Status::OutOfBounds { signal, joint: j } => {
                write!(f, "|{signal}| of ")?;
                joint(f, j)?;
                f.write_str(" is beyond its bound")
            }
            Status::Runaway {
                signal,
                joint: j,
                value,
                limit,
            } => {
                write!(f, "runaway: |{signal}| of ")?;
                joint(f, j)?;
                write!(
                    f,
                    " is {}, past its runaway limit {}",
                    Short(value),
                    Short(limit)
                )
            }
            Status::BadPeriod => f.write_str("dt is not a finite positive period"),
            Status::NonFiniteOutput => f.write_str("the estimate or the torque is not finite"),
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.describe::<&str>(&[]).fmt(f)
    }
}

/// The torque a rejected tick returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnReject {
    /// The last command (what a drive that misses a command does anyway).
    #[default]
    Hold,
    /// Zero torque.
    Zero,
}

/// The torque every tick returns once the loop has run away ([`Status::Runaway`]), until
/// [`SampledLoop::reset`]. Never the held command: a runaway is the command's own doing.
///
/// The default ([`OnRunaway::Damp`], which a [`crate::dynamic::DynController`] gives
/// `D_i = min(K_i, BRAKE_BANDWIDTH M_ii(0))`, the feedback gains capped at 10 /s of the inertia)
/// brakes each joint with `tau_i = -D_i q'_i` (within the torque limits):
/// its power `tau . q' = -sum D_i q'_i^2` is never positive, so it takes energy out of a spinning
/// wrist and slows a falling arm, and it is zero on a blocked arm (`q' = 0`), where it pushes on
/// nothing. Held over a sample, a brake can itself go unstable on a coupled arm (the eigenvalues
/// of `M^-1 D` exceed the diagonal's `D_i / M_ii`); capped at 10 /s of `M_ii(0)`, `D h / M` is
/// a hundredth at 1 kHz, and a tick that comes later than the nominal period brakes with
/// `D_i period / dt`, so it stays so. [`OnRunaway::Zero`]
/// lets the arm coast (and fall under gravity): choose it where the drive's own brake takes over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OnRunaway<const N: usize, T = f64> {
    /// `tau_i = -D_i q'_i`, `D_i >= 0` [N m s/rad or N s/m].
    Damp(Vector<N, T>),
    /// Zero torque.
    Zero,
}

/// How [`OnRunaway`] is chosen where the gains come later (bindings, scenarios): the kind alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RunawayTorque {
    /// [`OnRunaway::Damp`] with the feedback gains capped at 10 /s of the inertia,
    /// `D_i = min(K_i, BRAKE_BANDWIDTH M_ii(0))` (the default).
    #[default]
    Damp,
    /// [`OnRunaway::Zero`].
    Zero,
}

impl RunawayTorque {
    /// Its name in files, flags, Python and C: `damp` or `zero`.
    pub const fn name(self) -> &'static str {
        match self {
            RunawayTorque::Damp => "damp",
            RunawayTorque::Zero => "zero",
        }
    }
}

impl core::str::FromStr for RunawayTorque {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "damp" => Ok(RunawayTorque::Damp),
            "zero" => Ok(RunawayTorque::Zero),
            _ => Err(Error::UnknownName {
                name: "on_runaway",
                expected: "\"damp\" or \"zero\"",
            }),
        }
    }
}

/// A number in a message: 4 significant digits.
struct Short(f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let a = libm::fabs(x);
        if (1e-3..1e5).contains(&a) {
            let digits = (3 - libm::floor(libm::log10(a)) as i32).max(0) as usize;
            write!(f, "{x:.digits$}")
        } else {
            write!(f, "{x:.3e}")
        }
    }
}

/// Where the loop's velocity comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Velocity<T = f64> {
    /// The input's `qd`.
    #[default]
    Measured,
    /// The backward difference of the positions through a low-pass of this time constant \[s\]
    /// (the paper's test-rig: 0.002).
    FromPosition {
        /// Time constant `T_v > 0` \[s\].
        filter: T,
    },
}

/// What one tick produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOutput<const N: usize, T = f64> {
    /// The torque `tau[n]` to apply (and hold) until the next tick, within the torque limits.
    pub tau: Vector<N, T>,
    /// The estimator's output at `n` (`eps_hat` or `d_hat`); the last good one if rejected.
    pub estimate: Vector<N, T>,
    /// Whether the sample was used, or why not.
    pub status: Status,
}

/// What the sampled loop keeps between ticks, apart from the estimator's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMemory<const N: usize, T = f64> {
    /// Time since the last accepted sample, including rejected ticks \[s\].
    pub elapsed: T,
    /// The average torque applied over `elapsed`.
    pub tau_bar: Vector<N, T>,
    /// The last command returned (clamped; the policy's torque on a rejected tick).
    pub tau: Vector<N, T>,
    /// The last good estimate.
    pub estimate: Vector<N, T>,
    /// Whether a sample has been accepted.
    pub started: bool,
    /// The runaway the loop stopped on, if it did (latched until [`SampledLoop::reset`]).
    pub runaway: Option<Status>,
    /// Position at the last accepted sample.
    pub q: Vector<N, T>,
    /// Velocity at the last accepted sample.
    pub qd: Vector<N, T>,
    /// The velocity filter's pole for the last interval.
    velocity_pole: Pole<T>,
}

impl<T: Real, const N: usize> LoopMemory<N, T> {
    /// The velocity from position of the module doc, `v[n] = a v[n-1] + (1 - a) (q[n] -
    /// q[n-1])/h`, from the last accepted sample's `q` and `q'` over the interval `h`.
    fn differentiate(&mut self, filter: &LowPass<T>, q: &Vector<N, T>, h: T) -> Vector<N, T> {
        let a = self.velocity_pole.at(filter, h);
        self.qd * a + (q - self.q) / h * (T::one() - a)
    }
}

/// The state of a sampled loop: the estimator's memory, the loop's own, and the model workspace.
#[derive(Debug, Clone, Copy)]
pub struct LoopState<M, const N: usize, T, K> {
    /// The estimator's sampled memory.
    pub estimator: M,
    /// The loop's memory.
    pub memory: LoopMemory<N, T>,
    /// The model workspace, filled once per tick.
    pub data: Data<N, T, K>,
}

/// The options of a sampled loop, validated once: the nominal period, per-joint torque limits
/// and bounds on `|q|`, `|q'|`, the [`OnReject`] policy and where velocity comes from. Any
/// estimator and controller bind to them without a check ([`SampledLoop::with_options`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions<const N: usize, T = f64> {
    period: T,
    torque_limits: Vector<N, T>,
    q_bounds: Vector<N, T>,
    qd_bounds: Vector<N, T>,
    /// Runaway limits on `|e|` and `|q'|` (infinity: none).
    error_limits: Vector<N, T>,
    velocity_limits: Vector<N, T>,
    on_reject: OnReject,
    on_runaway: OnRunaway<N, T>,
    /// The low-pass of the differentiated positions, if velocity comes from position.
    velocity_filter: Option<LowPass<T>>,
}

impl<T: Real, const N: usize> LoopOptions<N, T> {
    /// The nominal sample period `period` \[s\] (the first tick's interval; later ticks bring
    /// their own `dt`). No torque limits, no bounds, no runaway limits, measured velocity,
    /// [`OnReject::Hold`] and [`OnRunaway::Zero`] until set otherwise.
    pub fn new(period: T) -> Result<Self, Error> {
        let inf = Vector::repeat(T::of(f64::INFINITY));
        Ok(Self {
            period: positive("period", period)?,
            torque_limits: inf,
            q_bounds: inf,
            qd_bounds: inf,
            error_limits: inf,
            velocity_limits: inf,
            on_reject: OnReject::default(),
            on_runaway: OnRunaway::Zero,
            velocity_filter: None,
        })
    }

    /// Runaway limits on the tracking error `|q_i - q_d,i|` and the velocity `|q'_i|`
    /// (positive; infinity for none): a sample past one is valid but the loop is running away,
    /// so the tick gets [`Status::Runaway`] and the [`OnRunaway`] torque at once, with the
    /// estimator left untouched, and so does every later tick until [`SampledLoop::reset`].
    pub fn with_runaway_limits(
        self,
        error: Vector<N, T>,
        velocity: Vector<N, T>,
    ) -> Result<Self, Error> {
        Ok(Self {
            error_limits: positive_entries("error_limits", error)?,
            velocity_limits: positive_entries("velocity_limits", velocity)?,
            ..self
        })
    }

    /// Per-joint torque limits `|tau_i| <= limit_i` (positive; infinity for none), e.g. a URDF's
    /// `effort` limits.
    pub fn with_torque_limits(self, limits: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            torque_limits: positive_entries("torque_limits", limits)?,
            ..self
        })
    }

    /// Per-joint bounds on `|q_i|` and `|q'_i|` (positive; infinity for none): a sample beyond
    /// them is rejected.
    pub fn with_bounds(self, q: Vector<N, T>, qd: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            q_bounds: positive_entries("q_bounds", q)?,
            qd_bounds: positive_entries("qd_bounds", qd)?,
            ..self
        })
    }

    /// The torque a rejected tick returns.
    pub fn with_on_reject(self, on_reject: OnReject) -> Self {
        Self { on_reject, ..self }
    }

    /// The torque once the loop has run away (damping gains finite and not negative).
    pub fn with_on_runaway(self, on_runaway: OnRunaway<N, T>) -> Result<Self, Error> {
        if let OnRunaway::Damp(d) = &on_runaway {
            for &x in d.iter() {
                if !x.is_finite() {
                    return Err(Error::NotFinite { name: "on_runaway" });
                }
                if x < T::zero() {
                    return Err(Error::OutOfRange {
                        name: "on_runaway",
                        value: x.to_f64(),
                        range: "not negative",
                    });
                }
            }
        }
        Ok(Self { on_runaway, ..self })
    }

    /// The torque once the loop has run away.
    pub fn on_runaway(&self) -> &OnRunaway<N, T> {
        &self.on_runaway
    }

    /// Where velocity comes from; a filter constant must be positive.
    pub fn with_velocity(self, velocity: Velocity<T>) -> Result<Self, Error> {
        let velocity_filter = match velocity {
            Velocity::Measured => None,
            Velocity::FromPosition { filter } => {
                Some(LowPass::new(positive("velocity_filter", filter)?)?)
            }
        };
        Ok(Self {
            velocity_filter,
            ..self
        })
    }

    /// The nominal sample period \[s\].
    pub fn period(&self) -> T {
        self.period
    }

    /// The torque limits.
    pub fn torque_limits(&self) -> &Vector<N, T> {
        &self.torque_limits
    }

    /// Whether velocity is differentiated from position.
    pub fn differentiates(&self) -> bool {
        self.velocity_filter.is_some()
    }
}

/// A sampled estimator and a controller, with the hardware semantics of the module doc.
#[derive(Debug, Clone, Copy)]
pub struct SampledLoop<E, C, const N: usize, T = f64> {
    estimator: E,
    controller: C,
    options: LoopOptions<N, T>,
}

impl<T: Real, E: Estimator<N, T>, C: Controller<N, T>, const N: usize> SampledLoop<E, C, N, T> {
    /// Composes `estimator` and `controller` at the nominal sample period `period` \[s\]: the
    /// loop of [`LoopOptions::new`]`(period)`.
    pub fn new(estimator: E, controller: C, period: T) -> Result<Self, Error> {
        Ok(Self::with_options(
            estimator,
            controller,
            LoopOptions::new(period)?,
        ))
    }

    /// Composes `estimator` and `controller` with options validated before.
    pub fn with_options(estimator: E, controller: C, options: LoopOptions<N, T>) -> Self {
        Self {
            estimator,
            controller,
            options,
        }
    }

    /// As [`LoopOptions::with_torque_limits`].
    pub fn with_torque_limits(self, limits: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            options: self.options.with_torque_limits(limits)?,
            ..self
        })
    }

    /// As [`LoopOptions::with_bounds`].
    pub fn with_bounds(self, q: Vector<N, T>, qd: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            options: self.options.with_bounds(q, qd)?,
            ..self
        })
    }

    /// As [`LoopOptions::with_on_reject`].
    pub fn with_on_reject(self, on_reject: OnReject) -> Self {
        Self {
            options: self.options.with_on_reject(on_reject),
            ..self
        }
    }

    /// As [`LoopOptions::with_velocity`].
    pub fn with_velocity(self, velocity: Velocity<T>) -> Result<Self, Error> {
        Ok(Self {
            options: self.options.with_velocity(velocity)?,
            ..self
        })
    }

    /// The options.
    pub fn options(&self) -> &LoopOptions<N, T> {
        &self.options
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The nominal sample period \[s\].
    pub fn period(&self) -> T {
        self.options.period
    }

    /// The torque limits.
    pub fn torque_limits(&self) -> &Vector<N, T> {
        &self.options.torque_limits
    }

    /// The state before the first tick, with a workspace for `model`.
    pub fn init_state<R: RobotModel<N, T>>(
        &self,
        model: &R,
    ) -> LoopState<E::Memory, N, T, R::Kinematics> {
        LoopState {
            estimator: self.estimator.memory(),
            memory: LoopMemory {
                elapsed: T::zero(),
                tau_bar: Vector::zeros(),
                tau: Vector::zeros(),
                estimate: Vector::zeros(),
                started: false,
                runaway: None,
                q: Vector::zeros(),
                qd: Vector::zeros(),
                velocity_pole: Pole::new(),
            },
            data: model.data(),
        }
    }

    /// Back to the state before the first tick (keeps the workspace).
    pub fn reset<R: RobotModel<N, T>>(
        &self,
        model: &R,
        state: &mut LoopState<E::Memory, N, T, R::Kinematics>,
    ) {
        *state = self.init_state(model);
    }

    fn reject<K>(
        &self,
        state: &mut LoopState<E::Memory, N, T, K>,
        status: Status,
    ) -> LoopOutput<N, T> {
        let mem = &mut state.memory;
        if self.options.on_reject == OnReject::Zero {
            mem.tau = Vector::zeros();
        }
        LoopOutput {
            tau: mem.tau,
            estimate: mem.estimate,
            status,
        }
    }

    /// The [`OnRunaway`] torque at velocity `qd` (zero where `qd` is not finite), within the
    /// torque limits, as the tick's output with the runaway's status.
    fn stop<K>(
        &self,
        state: &mut LoopState<E::Memory, N, T, K>,
        status: Status,
        qd: &Vector<N, T>,
        dt: T,
    ) -> LoopOutput<N, T> {
        let mem = &mut state.memory;
        mem.runaway = Some(status);
        // A brake sized for the nominal period, held over a longer one, would overshoot:
        // it is scaled by `period / dt` when the ticks come late.
        let late = if dt.is_finite() && dt > self.options.period {
            self.options.period / dt
        } else {
            T::one()
        };
        mem.tau = match &self.options.on_runaway {
            OnRunaway::Zero => Vector::zeros(),
            OnRunaway::Damp(d) => Vector::from_fn(|i, _| {
                let t = -d[i] * late * qd[i];
                let l = self.options.torque_limits[i];
                if t.is_finite() {
                    t.max(-l).min(l)
                } else {
                    T::zero()
                }
            }),
        };
        LoopOutput {
            tau: mem.tau,
            estimate: mem.estimate,
            status,
        }
    }

    /// One tick (steps 2 to 4 of the module doc). Never panics; allocates nothing.
    pub fn step<R: RobotModel<N, T>>(
        &self,
        model: &R,
        state: &mut LoopState<E::Memory, N, T, R::Kinematics>,
        input: &Input<N, T>,
        r: &Reference<N, T>,
    ) -> LoopOutput<N, T> {
        if let Some(status) = state.memory.runaway {
            // Stopped: the runaway torque on this tick's velocity (the differentiated one goes
            // on being filtered; zero on a bad sample).
            let mem = &mut state.memory;
            let good = input.dt.is_finite()
                && input.dt > T::zero()
                && check(&input.q, &self.options.q_bounds, Signal::Position).is_none();
            let qd = match &self.options.velocity_filter {
                None => input.qd,
                Some(filter) if good => {
                    let v = mem.differentiate(filter, &input.q, input.dt);
                    mem.q = input.q;
                    mem.qd = v;
                    v
                }
                Some(_) => Vector::zeros(),
            };
            let qd = match check(&qd, &self.options.qd_bounds, Signal::Velocity) {
                None if good => qd,
                _ => Vector::zeros(),
            };
            return self.stop(state, status, &qd, input.dt);
        }
        let dt = input.dt;
        if !(dt.is_finite() && dt > T::zero()) {
            return self.reject(state, Status::BadPeriod);
        }
        // The torque applied over the last period, and the interval since the last sample.
        let mem = &mut state.memory;
        let (applied, applied_status) = match &input.tau_applied {
            Some(t) => match first_not_finite(t) {
                None => (*t, Status::Ok),
                Some(joint) => (
                    mem.tau,
                    Status::NotFinite {
                        signal: Signal::AppliedTorque,
                        joint,
                    },
                ),
            },
            None => (mem.tau, Status::Ok),
        };
        let elapsed = mem.elapsed + dt;
        mem.tau_bar += (applied - mem.tau_bar) * (dt / elapsed);
        mem.elapsed = elapsed;
        if !applied_status.is_ok() {
            return self.reject(state, applied_status);
        }
        if let Some(status) = check(&input.q, &self.options.q_bounds, Signal::Position) {
            return self.reject(state, status);
        }
        let qd = match &self.options.velocity_filter {
            None => input.qd,
            Some(filter) if mem.started => mem.differentiate(filter, &input.q, elapsed),
            Some(_) => Vector::zeros(),
        };
        if let Some(status) = check(&qd, &self.options.qd_bounds, Signal::Velocity) {
            return self.reject(state, status);
        }
        if let Some(status) = runaway(&(input.q - r.q), &qd, &self.options) {
            state.memory.q = input.q;
            state.memory.qd = qd;
            return self.stop(state, status, &qd, dt);
        }
        // The one dynamics pass, then the estimator and the controller on it.
        model.update(&mut state.data, &input.q, &qd, E::NEEDS.or(C::NEEDS));
        let saved = state.estimator;
        let h = state.memory.elapsed;
        let tau_bar = state.memory.tau_bar;
        let estimate = self
            .estimator
            .step(&mut state.estimator, &state.data.terms, h, &tau_bar);
        let tau = self.controller.torque(model, &state.data, r, &estimate);
        if !(all_finite(&estimate) && all_finite(&tau)) {
            state.estimator = saved;
            return self.reject(state, Status::NonFiniteOutput);
        }
        let tau = tau.zip_map(&self.options.torque_limits, |t, l| t.max(-l).min(l));
        let mem = &mut state.memory;
        mem.elapsed = T::zero();
        mem.tau_bar = Vector::zeros();
        mem.tau = tau;
        mem.estimate = estimate;
        mem.started = true;
        mem.q = input.q;
        mem.qd = qd;
        LoopOutput {
            tau,
            estimate,
            status: Status::Ok,
        }
    }
}

fn first_not_finite<T: Real, const N: usize>(v: &Vector<N, T>) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// `None` if every entry is finite and within its bound, else the status naming the first joint.
fn check<T: Real, const N: usize>(
    v: &Vector<N, T>,
    bounds: &Vector<N, T>,
    signal: Signal,
) -> Option<Status> {
    for joint in 0..N {
        if !v[joint].is_finite() {
            return Some(Status::NotFinite { signal, joint });
        }
        if v[joint].abs() > bounds[joint] {
            return Some(Status::OutOfBounds { signal, joint });
        }
    }
    None
}

/// [`Status::Runaway`] for the first joint whose tracking error `e` or velocity `qd` is past its
/// runaway limit, if any.
fn runaway<T: Real, const N: usize>(
    e: &Vector<N, T>,
    qd: &Vector<N, T>,
    o: &LoopOptions<N, T>,
) -> Option<Status> {
    for joint in 0..N {
        if e[joint].abs() > o.error_limits[joint] {
            return Some(Status::Runaway {
                signal: Signal::TrackingError,
                joint,
                value: e[joint].abs().to_f64(),
                limit: o.error_limits[joint].to_f64(),
            });
        }
        if qd[joint].abs() > o.velocity_limits[joint] {
            return Some(Status::Runaway {
                signal: Signal::Velocity,
                joint,
                value: qd[joint].abs().to_f64(),
                limit: o.velocity_limits[joint].to_f64(),
            });
        }
    }
    None
}

/// A continuous-time estimator and a controller.
#[derive(Debug, Clone, Copy)]
pub struct ContinuousLoop<E, C> {
    estimator: E,
    controller: C,
}

impl<E, C> ContinuousLoop<E, C> {
    /// Composes `estimator` and `controller`.
    pub fn new(estimator: E, controller: C) -> Self {
        Self {
            estimator,
            controller,
        }
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The estimator state at `t = 0` for the first measurement `y0`.
    pub fn init_state<T: Real, const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        y0: &Measurement<N, T>,
    ) -> E::State
    where
        E: Estimator<N, T>,
    {
        let mut data = model.data();
        model.update(&mut data, &y0.q, &y0.qd, E::NEEDS);
        self.estimator.initial_state(&data.terms)
    }

    /// Torque and estimate at one instant; fills `data` at `y` (reuse it for
    /// [`ContinuousLoop::derivative`] at the same instant).
    pub fn output<T: Real, const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        data: &mut Data<N, T, R::Kinematics>,
        state: &E::State,
        y: &Measurement<N, T>,
        r: &Reference<N, T>,
    ) -> LoopOutput<N, T>
    where
        E: Estimator<N, T>,
        C: Controller<N, T>,
    {
        model.update(data, &y.q, &y.qd, E::NEEDS.or(C::NEEDS));
        let estimate = self.estimator.estimate(state, &data.terms);
        let tau = self.controller.torque(model, data, r, &estimate);
        LoopOutput {
            tau,
            estimate,
            status: Status::Ok,
        }
    }

    /// The estimator state's rate under torque `tau`, at the instant `data` was filled for.
    pub fn derivative<T: Real, const N: usize, K>(
        &self,
        data: &Data<N, T, K>,
        state: &E::State,
        tau: &Vector<N, T>,
    ) -> E::State
    where
        E: Estimator<N, T>,
    {
        self.estimator.derivative(state, &data.terms, tau)
    }
}
