//! Running a closed loop on a plant.
//!
//! **Continuous** ([`continuous`]): the plant state `(q, q')` and the estimator state are one
//! ODE, integrated by classical RK4 with a fixed step; the controller and estimator see the exact
//! state at every stage. The right-hand side has kinks (saturation in the friction), so RK4 is
//! fourth order only between them.
//!
//! **Sampled** ([`sampled`]): every period `Ts`, the sensor measures `y[n]`, the
//! [`SampledLoop`] ticks (estimator from `y[n]` and `tau[n-1]`, then the controller), and the
//! plant advances over `[t_n, t_n + Ts]` under the held `tau[n]`, clamped by the drive's torque
//! limits if it has any, with `substeps` RK4 steps (the friction, which depends on `q'`, is
//! evaluated at every stage). If the sensor says so, the drive reports the applied torque to the
//! loop at the next tick.
//!
//! Both record, at each output time, the true state, the reference, the torque, the estimate and
//! the true `d` and `H` (so `eps = d - H`) from the plant itself, each with the controllers'
//! known friction moved from `d` into the model (`d + f(q')`, `H + f(q')`: what the MUDE, GMO and
//! NDO estimate when their model knows the friction). A non-finite state or
//! `|q| > 1e3` stops the run with [`SimError::Diverged`].

use std::fmt;

use usde_core::control_loop::{ContinuousLoop, Input, SampledLoop, Status};
use usde_core::controller::Controller;
use usde_core::estimator::{Estimator, StateVector};
use usde_core::model::RobotModel;
use usde_core::signal::Measurement;
use usde_core::{Real, Vector};

use crate::plant::{AdditiveCache, Plant};
use crate::reference::Trajectory;
use crate::sensor::{Sensor, SensorModel};
use crate::trace::{Sample, Trace};

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The state became non-finite or left `|q| <= 1e3`.
    Diverged {
        /// Time at which it was detected \[s\].
        t: f64,
        /// The first joint (0-based) whose state was bad; `None` if only the estimator's was.
        joint: Option<usize>,
    },
    /// The sampled loop rejected a tick (its estimate or torque was not finite).
    Rejected {
        /// Time of the tick \[s\].
        t: f64,
        /// Why.
        status: Status,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Diverged { t, joint } => match joint {
                Some(j) => write!(
                    f,
                    "the run diverged at t = {t:.4} s on joint {} (q or q' not finite, or |q| > 1e3)",
                    j + 1
                ),
                None => write!(f, "the run diverged at t = {t:.4} s (the estimator state is not finite)"),
            },
            SimError::Rejected { t, status } => {
                write!(f, "the loop rejected the tick at t = {t:.4} s: {status}")
            }
        }
    }
}

impl std::error::Error for SimError {}

/// Timing of a continuous run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousTiming {
    /// Run length \[s\].
    pub duration: f64,
    /// RK4 step \[s\].
    pub step: f64,
    /// Steps between output samples.
    pub output_every: usize,
}

/// Timing of a sampled run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledTiming {
    /// Run length \[s\].
    pub duration: f64,
    /// RK4 sub-steps of the plant per period.
    pub substeps: usize,
    /// Periods between output samples.
    pub output_every: usize,
}

const Q_LIMIT: f64 = 1e3;

/// The controllers' known friction `f(q')` at the true velocity, less any the plant's own model
/// holds: what moves from the plant's disturbance into the controllers' model, so that the
/// recorded `d` (and `H`) are the ones the model-based estimators estimate against,
/// `M q'' + C q' + G + f(q') = tau + d` (`eps = d - H` is the plant's either way). Zero, and
/// the record unchanged to the bit, when neither model has friction.
fn known_friction<P: RobotModel<N>, R: RobotModel<N, T>, T: Real, const N: usize>(
    plant: &P,
    model: &R,
    qd: &Vector<N>,
) -> Vector<N> {
    model.friction_torque(&qd.map(T::of)).map(|x| x.to_f64()) - plant.friction_torque(qd)
}

/// Output samples counted for a run's `progress`, reported every [`Progress::EVERY`] and the
/// rest when dropped (a progress bar's increment, an atomic add and a clock read, was a
/// twentieth of a sweep's time when made per sample).
struct Progress<'a> {
    report: &'a (dyn Fn(u64) + Sync),
    pending: u64,
}

impl<'a> Progress<'a> {
    const EVERY: u64 = 256;

    fn new(report: &'a (dyn Fn(u64) + Sync)) -> Self {
        Self { report, pending: 0 }
    }

    fn one(&mut self) {
        self.pending += 1;
        if self.pending == Self::EVERY {
            (self.report)(self.pending);
            self.pending = 0;
        }
    }
}

impl Drop for Progress<'_> {
    fn drop(&mut self) {
        if self.pending > 0 {
            (self.report)(self.pending);
        }
    }
}

/// The first joint whose state is not finite or beyond `|q| <= 1e3`, if any.
fn unhealthy<const N: usize>(q: &Vector<N>, qd: &Vector<N>) -> Option<usize> {
    (0..N).find(|&j| !(q[j].is_finite() && qd[j].is_finite() && q[j].abs() <= Q_LIMIT))
}

/// The combined ODE state of a continuous run.
#[derive(Debug, Clone)]
struct Joint<S, const N: usize> {
    q: Vector<N>,
    qd: Vector<N>,
    est: S,
}

impl<S, const N: usize> Joint<S, N> {
    fn add<T: Real>(&self, h: f64, r: &Self) -> Self
    where
        S: StateVector<T>,
    {
        Self {
            q: self.q + r.q * h,
            qd: self.qd + r.qd * h,
            est: self.est.add_scaled(T::of(h), &r.est),
        }
    }
}

/// One classical RK4 step of `x' = rate(t, x)`.
fn rk4<T: Real, S: StateVector<T>, const N: usize>(
    x: &Joint<S, N>,
    t: f64,
    h: f64,
    rate: impl Fn(f64, &Joint<S, N>) -> Joint<S, N>,
) -> Joint<S, N> {
    let k1 = rate(t, x);
    let k2 = rate(t + h / 2.0, &x.add::<T>(h / 2.0, &k1));
    let k3 = rate(t + h / 2.0, &x.add::<T>(h / 2.0, &k2));
    let k4 = rate(t + h, &x.add::<T>(h, &k3));
    x.add::<T>(h / 6.0, &k1)
        .add::<T>(h / 3.0, &k2)
        .add::<T>(h / 3.0, &k3)
        .add::<T>(h / 6.0, &k4)
}

/// Runs `control` on `plant` in continuous time. The loop's estimator and controller use
/// `model` (the controller's model, which may differ from the plant's); the arm starts at rest.
/// `progress` is called with the number of output samples written since its last call. The loop
/// may run in another scalar than the plant, as for [`sampled`].
pub fn continuous<P, R, E, C, T, const N: usize>(
    plant: &Plant<P, N>,
    model: &R,
    control: &ContinuousLoop<E, C>,
    reference: &Trajectory<N>,
    timing: ContinuousTiming,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Trace, SimError>
where
    P: RobotModel<N>,
    T: Real,
    R: RobotModel<N, T>,
    E: Estimator<N, T>,
    C: Controller<N, T>,
{
    let wide = |v: &Vector<N, T>| v.map(|x| x.to_f64());
    let h = timing.step;
    let steps = (timing.duration / h).round() as usize;
    let every = timing.output_every.max(1);
    let q0 = Vector::<N>::zeros();
    let y0 = Measurement::new(q0, Vector::zeros());
    let mut x = Joint {
        q: q0,
        qd: Vector::zeros(),
        est: control.init_state(model, &y0.cast::<T>()),
    };
    let rate = |t: f64, x: &Joint<E::State, N>| -> Joint<E::State, N> {
        let y = Measurement::new(x.q, x.qd).cast::<T>();
        let mut data = model.data();
        let out = control.output(model, &mut data, &x.est, &y, &reference.at(t).cast());
        let tau = wide(&out.tau);
        let d = plant.disturbance(t, &x.qd, &tau);
        Joint {
            q: x.qd,
            qd: plant.acceleration(&x.q, &x.qd, &(tau + d)),
            est: control.derivative(&data, &x.est, &out.tau),
        }
    };
    let known = |qd: &Vector<N>| known_friction(&plant.model, model, qd);
    let record = |t: f64, x: &Joint<E::State, N>| -> Sample<N> {
        let r = reference.at(t);
        let mut data = model.data();
        let y = Measurement::new(x.q, x.qd).cast::<T>();
        let out = control.output(model, &mut data, &x.est, &y, &r.cast());
        let (tau, estimate) = (wide(&out.tau), wide(&out.estimate));
        Sample {
            t,
            q: x.q,
            dq: x.qd,
            q_d: r.q,
            dq_d: r.qd,
            ddq_d: r.qdd,
            tau,
            estimate,
            d: plant.disturbance(t, &x.qd, &tau) + known(&x.qd),
            h: plant.model.h(&x.q, &x.qd) + known(&x.qd),
            // Continuous time: the loop sees the state itself and the torque is applied as is.
            q_meas: x.q,
            qd_meas: x.qd,
            tau_applied: tau,
        }
    };
    let mut trace = Trace::with_capacity(N, steps / every + 1);
    let mut progress = Progress::new(progress);
    trace.push(&record(0.0, &x));
    for i in 0..steps {
        x = rk4(&x, i as f64 * h, h, rate);
        let t_next = (i + 1) as f64 * h;
        let joint = unhealthy(&x.q, &x.qd);
        if joint.is_some() || !x.est.is_finite() {
            return Err(SimError::Diverged { t: t_next, joint });
        }
        if (i + 1) % every == 0 {
            trace.push(&record(t_next, &x));
            progress.one();
        }
    }
    Ok(trace)
}

/// Runs `control` on `plant` as a sampled-data loop with sensor `sensor`. See the module doc
/// for the order within a tick; `progress` as for [`continuous`]. The loop and its model may run
/// in another scalar than the plant (`T = f32`): measurements are rounded to `T` on the way in
/// and torques widened on the way out.
#[allow(clippy::too_many_arguments)]
pub fn sampled<P, R, E, C, T, const N: usize>(
    plant: &Plant<P, N>,
    model: &R,
    control: &SampledLoop<E, C, N, T>,
    sensor: SensorModel,
    reference: &Trajectory<N>,
    timing: SampledTiming,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Trace, SimError>
where
    P: RobotModel<N>,
    T: Real,
    R: RobotModel<N, T>,
    E: Estimator<N, T>,
    C: Controller<N, T>,
{
    let ts = control.period().to_f64();
    let ticks = (timing.duration / ts).round() as usize;
    let every = timing.output_every.max(1);
    let h = ts / timing.substeps.max(1) as f64;
    let report = sensor.applied_torque;
    let mut sensor = Sensor::new(sensor);
    let mut q = Vector::<N>::zeros();
    let mut qd = Vector::<N>::zeros();
    let mut state = control.init_state(model);
    let mut trace = Trace::with_capacity(N, ticks / every + 1);
    let mut progress = Progress::new(progress);
    let additive = AdditiveCache::new();
    let accel = |t: f64, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>| {
        plant.acceleration(
            q,
            qd,
            &(tau + plant.disturbance_cached(&additive, t, qd, tau)),
        )
    };
    let period = control.period();
    let wide = |v: &Vector<N, T>| v.map(|x| x.to_f64());
    let known = |qd: &Vector<N>| known_friction(&plant.model, model, qd);
    let mut applied = Vector::<N>::zeros();
    for n in 0..=ticks {
        let t = n as f64 * ts;
        let y = sensor.measure(&q, &qd).cast::<T>();
        let r = reference.at(t);
        let mut input = Input::measured(&y, period);
        if report {
            input = input.with_applied(applied.map(T::of));
        }
        let out = control.step(model, &mut state, &input, &r.cast());
        if !out.status.is_ok() {
            return Err(SimError::Rejected {
                t,
                status: out.status,
            });
        }
        let tau = wide(&out.tau);
        applied = plant.applied(&tau);
        if n % every == 0 {
            trace.push(&Sample {
                t,
                q,
                dq: qd,
                q_d: r.q,
                dq_d: r.qd,
                ddq_d: r.qdd,
                tau,
                estimate: wide(&out.estimate),
                d: plant.disturbance_cached(&additive, t, &qd, &applied) + known(&qd),
                h: plant.model.h(&q, &qd) + known(&qd),
                q_meas: wide(&y.q),
                qd_meas: wide(&state.memory.qd),
                tau_applied: applied,
            });
            if n > 0 {
                progress.one();
            }
        }
        if n == ticks {
            break;
        }
        // The plant alone under the held torque (its state: q, q'; no estimator state).
        let rate = |t: f64, x: &Joint<(), N>| Joint {
            q: x.qd,
            qd: accel(t, &x.q, &x.qd, &applied),
            est: (),
        };
        let mut x = Joint { q, qd, est: () };
        for s in 0..timing.substeps.max(1) {
            x = rk4::<f64, _, N>(&x, t + s as f64 * h, h, rate);
        }
        (q, qd) = (x.q, x.qd);
        if let Some(joint) = unhealthy(&q, &qd) {
            return Err(SimError::Diverged {
                t: t + ts,
                joint: Some(joint),
            });
        }
    }
    Ok(trace)
}
