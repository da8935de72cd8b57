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

mod continuous;
mod options;
mod status;

pub use continuous::ContinuousLoop;
pub use options::{LoopOptions, OnReject, OnRunaway, RunawayTorque, Velocity};
pub use status::{Described, Signal, Status};

use crate::controller::Controller;
use crate::error::Error;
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

/// What one tick produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOutput<const N: usize, T = f64> {
    /// The torque `tau[n]` to apply (and hold) until the next tick, within the torque limits.
    pub tau: Vector<N, T>,
    /// The estimator's output at `n` (`eps_hat` or `d_hat`); the last good one if rejected.
    pub estimate: Vector<N, T>,
    /// The external-torque residual at `n` ([`Estimator::residual`]: `d_hat`, or the USDE's
    /// `eps_hat + H_f`) if the loop computes it ([`LoopOptions::with_residual`]); the last good
    /// one if rejected.
    pub residual: Option<Vector<N, T>>,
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
    /// The last good residual (zero before the first sample, or if the loop computes none).
    pub residual: Vector<N, T>,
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
                residual: Vector::zeros(),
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
            residual: self.options.residual.then_some(mem.residual),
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
            residual: self.options.residual.then_some(mem.residual),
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
        let needs = if self.options.residual {
            E::NEEDS.or(C::NEEDS).or(E::RESIDUAL_NEEDS)
        } else {
            E::NEEDS.or(C::NEEDS)
        };
        model.update(&mut state.data, &input.q, &qd, needs);
        let saved = state.estimator;
        let h = state.memory.elapsed;
        let tau_bar = state.memory.tau_bar;
        let estimate = self
            .estimator
            .step(&mut state.estimator, &state.data.terms, h, &tau_bar);
        let residual = if self.options.residual {
            self.estimator
                .residual(&mut state.estimator, &state.data.terms, h, &estimate)
        } else {
            Vector::zeros()
        };
        let tau = self.controller.torque(model, &state.data, r, &estimate);
        if !(all_finite(&estimate) && all_finite(&residual) && all_finite(&tau)) {
            state.estimator = saved;
            return self.reject(state, Status::NonFiniteOutput);
        }
        let tau = tau.zip_map(&self.options.torque_limits, |t, l| t.max(-l).min(l));
        let mem = &mut state.memory;
        mem.elapsed = T::zero();
        mem.tau_bar = Vector::zeros();
        mem.tau = tau;
        mem.estimate = estimate;
        mem.residual = residual;
        mem.started = true;
        mem.q = input.q;
        mem.qd = qd;
        LoopOutput {
            tau,
            estimate,
            residual: self.options.residual.then_some(residual),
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
