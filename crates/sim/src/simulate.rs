//! Running a closed loop on a plant.
//!
//! **Continuous** ([`continuous`]): the plant state `(q, q')` and the estimator state are one
//! ODE, integrated by classical RK4 with a fixed step; the controller and estimator see the exact
//! state at every stage. The right-hand side has kinks (saturation in the friction), so RK4 is
//! fourth order only between them.
//!
//! **Sampled** ([`sampled`]): every period `Ts`, the sensor measures `y[n]`, the
//! [`SampledLoop`] ticks (estimator from `y[n]` and `tau[n-1]`, then the controller), and the
//! plant advances over `[t_n, t_n + Ts]` under the held `tau[n]` with `substeps` RK4 steps (the
//! friction, which depends on `q'`, is evaluated at every stage).
//!
//! Both record, at each output time, the true state, the reference, the torque, the estimate and
//! the true `d` and `H` (so `eps = d - H`) from the plant itself. A non-finite state or
//! `|q| > 1e3` stops the run with [`SimError::Diverged`].

use std::fmt;

use usde_core::control_loop::{ContinuousLoop, SampledLoop};
use usde_core::controller::Controller;
use usde_core::estimator::{Estimator, StateVector};
use usde_core::model::RobotModel;
use usde_core::signal::Measurement;
use usde_core::Vector;

use crate::plant::Plant;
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
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Diverged { t } => write!(
                f,
                "the run diverged at t = {t:.4} s (state not finite or |q| > 1e3 rad)"
            ),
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

fn healthy<const N: usize>(q: &Vector<N>, qd: &Vector<N>) -> bool {
    q.iter().chain(qd.iter()).all(|x| x.is_finite()) && q.amax() <= Q_LIMIT
}

/// The combined ODE state of a continuous run.
#[derive(Debug, Clone)]
struct Joint<S, const N: usize> {
    q: Vector<N>,
    qd: Vector<N>,
    est: S,
}

impl<S: StateVector, const N: usize> Joint<S, N> {
    fn add(&self, h: f64, r: &Self) -> Self {
        Self {
            q: self.q + r.q * h,
            qd: self.qd + r.qd * h,
            est: self.est.add_scaled(h, &r.est),
        }
    }
}

/// One classical RK4 step of `x' = rate(t, x)`.
fn rk4<S: StateVector, const N: usize>(
    x: &Joint<S, N>,
    t: f64,
    h: f64,
    rate: impl Fn(f64, &Joint<S, N>) -> Joint<S, N>,
) -> Joint<S, N> {
    let k1 = rate(t, x);
    let k2 = rate(t + h / 2.0, &x.add(h / 2.0, &k1));
    let k3 = rate(t + h / 2.0, &x.add(h / 2.0, &k2));
    let k4 = rate(t + h, &x.add(h, &k3));
    x.add(h / 6.0, &k1)
        .add(h / 3.0, &k2)
        .add(h / 3.0, &k3)
        .add(h / 6.0, &k4)
}

/// Runs `control` on `plant` in continuous time. The loop's estimator and controller use
/// `model` (the controller's model, which may differ from the plant's); the arm starts at rest.
/// `progress` is called with the number of output samples written since its last call.
pub fn continuous<P, R, E, C, const N: usize>(
    plant: &Plant<P, N>,
    model: &R,
    control: &ContinuousLoop<E, C, N>,
    reference: &Trajectory<N>,
    timing: ContinuousTiming,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Trace, SimError>
where
    P: RobotModel<N>,
    R: RobotModel<N>,
    E: Estimator<N>,
    C: Controller<N>,
{
    let h = timing.step;
    let steps = (timing.duration / h).round() as usize;
    let every = timing.output_every.max(1);
    let q0 = Vector::<N>::zeros();
    let y0 = Measurement::new(q0, Vector::zeros());
    let mut x = Joint {
        q: q0,
        qd: Vector::zeros(),
        est: control.init_state(model, &y0),
    };
    let rate = |t: f64, x: &Joint<E::State, N>| -> Joint<E::State, N> {
        let y = Measurement::new(x.q, x.qd);
        let out = control.output(model, &x.est, &y, &reference.at(t));
        let d = plant.disturbance(t, &x.qd, &out.tau);
        Joint {
            q: x.qd,
            qd: plant.acceleration(&x.q, &x.qd, &(out.tau + d)),
            est: control.derivative(model, &x.est, &y, &out.tau),
        }
    };
    let record = |t: f64, x: &Joint<E::State, N>| -> Sample<N> {
        let r = reference.at(t);
        let out = control.output(model, &x.est, &Measurement::new(x.q, x.qd), &r);
        Sample {
            t,
            q: x.q,
            qd: x.qd,
            q_ref: r.q,
            tau: out.tau,
            estimate: out.estimate,
            d: plant.disturbance(t, &x.qd, &out.tau),
            h: plant.model.h(&x.q, &x.qd),
        }
    };
    let mut trace = Trace::with_capacity(N, steps / every + 1);
    trace.push(&record(0.0, &x));
    for i in 0..steps {
        x = rk4(&x, i as f64 * h, h, rate);
        let t_next = (i + 1) as f64 * h;
        if !healthy(&x.q, &x.qd) || !x.est.is_finite() {
            return Err(SimError::Diverged { t: t_next });
        }
        if (i + 1) % every == 0 {
            trace.push(&record(t_next, &x));
            progress(1);
        }
    }
    Ok(trace)
}

/// Runs `control` on `plant` as a sampled-data loop with sensor `sensor`. See the module doc
/// for the order within a tick; `progress` as for [`continuous`].
pub fn sampled<P, R, E, C, const N: usize>(
    plant: &Plant<P, N>,
    model: &R,
    control: &SampledLoop<E, C, N>,
    sensor: SensorModel,
    reference: &Trajectory<N>,
    timing: SampledTiming,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Trace, SimError>
where
    P: RobotModel<N>,
    R: RobotModel<N>,
    E: Estimator<N>,
    C: Controller<N>,
{
    let ts = control.period();
    let ticks = (timing.duration / ts).round() as usize;
    let every = timing.output_every.max(1);
    let h = ts / timing.substeps.max(1) as f64;
    let mut sensor = Sensor::<N>::new(sensor, ts);
    let mut q = Vector::<N>::zeros();
    let mut qd = Vector::<N>::zeros();
    let mut state = control.init_state(model, &Measurement::new(q, qd));
    let mut trace = Trace::with_capacity(N, ticks / every + 1);
    let accel = |t: f64, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>| {
        plant.acceleration(q, qd, &(tau + plant.disturbance(t, qd, tau)))
    };
    for n in 0..=ticks {
        let t = n as f64 * ts;
        let y = sensor.measure(&q, &qd);
        let r = reference.at(t);
        let out = control.step(model, &mut state, &y, &r);
        if n % every == 0 {
            trace.push(&Sample {
                t,
                q,
                qd,
                q_ref: r.q,
                tau: out.tau,
                estimate: out.estimate,
                d: plant.disturbance(t, &qd, &out.tau),
                h: plant.model.h(&q, &qd),
            });
            if n > 0 {
                progress(1);
            }
        }
        if n == ticks {
            break;
        }
        // The plant alone under the held torque (its state: q, q'; no estimator state).
        let rate = |t: f64, x: &Joint<(), N>| Joint {
            q: x.qd,
            qd: accel(t, &x.q, &x.qd, &out.tau),
            est: (),
        };
        let mut x = Joint { q, qd, est: () };
        for s in 0..timing.substeps.max(1) {
            x = rk4(&x, t + s as f64 * h, h, rate);
        }
        (q, qd) = (x.q, x.qd);
        if !healthy(&q, &qd) || !state.estimator.is_finite() {
            return Err(SimError::Diverged { t: t + ts });
        }
    }
    Ok(trace)
}
