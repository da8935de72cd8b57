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
//! **Lockstep** ([`sampled_lanes`], for sweeps): several sampled runs of one arm and timing,
//! each run's tick as in [`sampled`] and their plants' sub-steps side by side; each run's trace
//! is the one [`sampled`] gives it, to the last bit.
//!
//! Both record, at each output time, the true state, the reference, the torque, the estimate and
//! the true `d` and `H` (so `eps = d - H`) from the plant itself, each with the controllers'
//! known friction moved from `d` into the model (`d + f(q')`, `H + f(q')`: what the MUDE, GMO and
//! NDO estimate when their model knows the friction). A non-finite state or
//! `|q| > 1e3` stops the run with [`SimError::Diverged`]; the [`Stopped`] error keeps the trace
//! recorded before.

use std::fmt;

use usde_core::control_loop::{ContinuousLoop, Input, LoopState, SampledLoop, Status};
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

/// A run that stopped early: why, and its record up to the last sample before it stopped (to
/// look at how it went wrong).
#[derive(Clone, PartialEq)]
pub struct Stopped {
    /// Why it stopped.
    pub error: SimError,
    /// What was recorded before (boxed: an error is kept small).
    pub trace: Box<Trace>,
}

impl fmt::Debug for Stopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Stopped")
            .field("error", &self.error)
            .field("samples", &self.trace.t.len())
            .finish()
    }
}

impl fmt::Display for Stopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for Stopped {}

impl Stopped {
    fn new(error: SimError, trace: Trace) -> Self {
        Self {
            error,
            trace: Box::new(trace),
        }
    }
}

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
) -> Result<Trace, Stopped>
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
            return Err(Stopped::new(SimError::Diverged { t: t_next, joint }, trace));
        }
        if (i + 1) % every == 0 {
            trace.push(&record(t_next, &x));
            progress.one();
        }
    }
    Ok(trace)
}

/// One sampled run between ticks: everything but the plant's state, which [`sampled`] steps
/// alone and [`sampled_lanes`] together with other runs'.
struct SampledRun<'a, P, R, E: Estimator<N, T>, C, T: Real, const N: usize>
where
    R: RobotModel<N, T>,
{
    plant: &'a Plant<P, N>,
    model: &'a R,
    control: &'a SampledLoop<E, C, N, T>,
    reference: &'a Trajectory<N>,
    report: bool,
    every: usize,
    sensor: Sensor,
    state: LoopState<E::Memory, N, T, R::Kinematics>,
    trace: Trace,
    progress: Progress<'a>,
    additive: AdditiveCache<N>,
    /// The torque the drive applies over the coming period.
    applied: Vector<N>,
}

impl<'a, P, R, E, C, T, const N: usize> SampledRun<'a, P, R, E, C, T, N>
where
    P: RobotModel<N>,
    T: Real,
    R: RobotModel<N, T>,
    E: Estimator<N, T>,
    C: Controller<N, T>,
{
    fn new(
        plant: &'a Plant<P, N>,
        model: &'a R,
        control: &'a SampledLoop<E, C, N, T>,
        sensor: SensorModel,
        reference: &'a Trajectory<N>,
        timing: SampledTiming,
        progress: &'a (dyn Fn(u64) + Sync),
    ) -> Self {
        let every = timing.output_every.max(1);
        Self {
            plant,
            model,
            control,
            reference,
            report: sensor.applied_torque,
            every,
            sensor: Sensor::new(sensor),
            state: control.init_state(model),
            trace: Trace::with_capacity(N, ticks(control, timing) / every + 1),
            progress: Progress::new(progress),
            additive: AdditiveCache::new(),
            applied: Vector::zeros(),
        }
    }

    /// Tick `n` at time `t` on the plant's state `(q, q')`: measure, step the loop, set the
    /// applied torque, record.
    fn tick(&mut self, n: usize, t: f64, q: &Vector<N>, qd: &Vector<N>) -> Result<(), SimError> {
        let wide = |v: &Vector<N, T>| v.map(|x| x.to_f64());
        let y = self.sensor.measure(q, qd).cast::<T>();
        let r = self.reference.at(t);
        let mut input = Input::measured(&y, self.control.period());
        if self.report {
            input = input.with_applied(self.applied.map(T::of));
        }
        let out = self
            .control
            .step(self.model, &mut self.state, &input, &r.cast());
        if !out.status.is_ok() {
            return Err(SimError::Rejected {
                t,
                status: out.status,
            });
        }
        let tau = wide(&out.tau);
        self.applied = self.plant.applied(&tau);
        if n % self.every == 0 {
            let known = known_friction(&self.plant.model, self.model, qd);
            self.trace.push(&Sample {
                t,
                q: *q,
                dq: *qd,
                q_d: r.q,
                dq_d: r.qd,
                ddq_d: r.qdd,
                tau,
                estimate: wide(&out.estimate),
                d: self
                    .plant
                    .disturbance_cached(&self.additive, t, qd, &self.applied)
                    + known,
                h: self.plant.model.h(q, qd) + known,
                q_meas: wide(&y.q),
                qd_meas: wide(&self.state.memory.qd),
                tau_applied: self.applied,
            });
            if n > 0 {
                self.progress.one();
            }
        }
        Ok(())
    }
}

/// The ticks of a sampled run (it records at ticks `0..=ticks`).
fn ticks<E: Estimator<N, T>, C: Controller<N, T>, T: Real, const N: usize>(
    control: &SampledLoop<E, C, N, T>,
    timing: SampledTiming,
) -> usize {
    (timing.duration / control.period().to_f64()).round() as usize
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
) -> Result<Trace, Stopped>
where
    P: RobotModel<N>,
    T: Real,
    R: RobotModel<N, T>,
    E: Estimator<N, T>,
    C: Controller<N, T>,
{
    let ts = control.period().to_f64();
    let ticks = ticks(control, timing);
    let substeps = timing.substeps.max(1);
    let h = ts / substeps as f64;
    let mut run = SampledRun::new(plant, model, control, sensor, reference, timing, progress);
    let (mut q, mut qd) = (Vector::<N>::zeros(), Vector::<N>::zeros());
    for n in 0..=ticks {
        let t = n as f64 * ts;
        if let Err(e) = run.tick(n, t, &q, &qd) {
            return Err(Stopped::new(e, run.trace));
        }
        if n == ticks {
            break;
        }
        // The plant alone under the held torque (its state: q, q'; no estimator state).
        let accel = |t: f64, q: &Vector<N>, qd: &Vector<N>| {
            let d = plant.disturbance_cached(&run.additive, t, qd, &run.applied);
            plant.acceleration(q, qd, &(run.applied + d))
        };
        let rate = |t: f64, x: &Joint<(), N>| Joint {
            q: x.qd,
            qd: accel(t, &x.q, &x.qd),
            est: (),
        };
        let mut x = Joint { q, qd, est: () };
        for s in 0..substeps {
            x = rk4::<f64, _, N>(&x, t + s as f64 * h, h, rate);
        }
        (q, qd) = (x.q, x.qd);
        if let Some(joint) = unhealthy(&q, &qd) {
            let error = SimError::Diverged {
                t: t + ts,
                joint: Some(joint),
            };
            return Err(Stopped::new(error, run.trace));
        }
    }
    Ok(run.trace)
}

/// One run of [`sampled_lanes`]: what [`sampled`] takes but the timing, which the lanes share.
pub struct Lane<'a, P, R, E, C, T, const N: usize> {
    /// The plant.
    pub plant: &'a Plant<P, N>,
    /// The loop's model.
    pub model: &'a R,
    /// The loop.
    pub control: &'a SampledLoop<E, C, N, T>,
    /// The sensor.
    pub sensor: SensorModel,
    /// The reference.
    pub reference: &'a Trajectory<N>,
}

/// [`sampled`] for `L` runs stepped together, tick by tick: each run's tick as alone, then
/// their plants' RK4 sub-steps in lockstep ([`Plant::acceleration_lanes`]), the additive torques
/// computed once for all when their plants have the same ones. Every lane gives the trace (or
/// error) that [`sampled`] gives for it, to the last bit; only independent work is interleaved,
/// so that the dependency chains of one run's solve and `exp` overlap with the others'. A lane
/// that diverges or is rejected stops there; the others go on. The results are in the lanes'
/// order; `None` if the lanes' periods differ (they cannot share ticks).
pub fn sampled_lanes<P, R, E, C, T, const N: usize, const L: usize>(
    lanes: [Lane<'_, P, R, E, C, T, N>; L],
    timing: SampledTiming,
    progress: &(dyn Fn(u64) + Sync),
) -> Option<Vec<Result<Trace, Stopped>>>
where
    P: RobotModel<N>,
    T: Real,
    R: RobotModel<N, T>,
    E: Estimator<N, T>,
    C: Controller<N, T>,
{
    let period = lanes[0].control.period().to_f64();
    if lanes
        .iter()
        .any(|l| l.control.period().to_f64().to_bits() != period.to_bits())
    {
        return None;
    }
    let ticks = ticks(lanes[0].control, timing);
    let substeps = timing.substeps.max(1);
    let h = period / substeps as f64;
    let plants = lanes.each_ref().map(|l| l.plant);
    let shared = plants.iter().all(|p| p.same_additive(plants[0]));
    let mut runs = lanes.map(|l| {
        SampledRun::new(
            l.plant,
            l.model,
            l.control,
            l.sensor,
            l.reference,
            timing,
            progress,
        )
    });
    let mut failed: [Option<SimError>; L] = std::array::from_fn(|_| None);
    let (mut q, mut qd) = ([Vector::<N>::zeros(); L], [Vector::<N>::zeros(); L]);
    for n in 0..=ticks {
        let t = n as f64 * period;
        for k in 0..L {
            if failed[k].is_none() {
                if let Err(e) = runs[k].tick(n, t, &q[k], &qd[k]) {
                    failed[k] = Some(e);
                }
            }
        }
        if n == ticks || failed.iter().all(Option::is_some) {
            break;
        }
        // A stopped lane idles at rest under no torque: finite, and no one reads it.
        for k in 0..L {
            if failed[k].is_some() {
                (q[k], qd[k], runs[k].applied) =
                    (Vector::zeros(), Vector::zeros(), Vector::zeros());
            }
        }
        let tau = runs.each_ref().map(|r| r.applied);
        let caches = std::array::from_fn(|k| &runs[if shared { 0 } else { k }].additive);
        let accel = |t: f64, q: &[Vector<N>; L], qd: &[Vector<N>; L]| {
            Plant::acceleration_lanes(&plants, caches, t, q, qd, &tau)
        };
        for s in 0..substeps {
            rk4_lanes(&mut q, &mut qd, t + s as f64 * h, h, accel);
        }
        for k in 0..L {
            if failed[k].is_none() {
                if let Some(joint) = unhealthy(&q[k], &qd[k]) {
                    failed[k] = Some(SimError::Diverged {
                        t: t + period,
                        joint: Some(joint),
                    });
                }
            }
        }
    }
    let traces = runs.map(|r| r.trace);
    Some(
        failed
            .into_iter()
            .zip(traces)
            .map(|(failed, trace)| match failed {
                None => Ok(trace),
                Some(error) => Err(Stopped::new(error, trace)),
            })
            .collect(),
    )
}

/// [`rk4`] of the plant alone (`x = (q, q')`, `x' = (q', q'')`) for `L` lanes at once, each
/// lane's operations those of [`rk4`], in its order.
fn rk4_lanes<const N: usize, const L: usize>(
    q: &mut [Vector<N>; L],
    qd: &mut [Vector<N>; L],
    t: f64,
    h: f64,
    accel: impl Fn(f64, &[Vector<N>; L], &[Vector<N>; L]) -> [Vector<N>; L],
) {
    use std::array::from_fn as each;
    let a1 = accel(t, q, qd);
    let q2 = each(|k| q[k] + qd[k] * (h / 2.0));
    let qd2 = each(|k| qd[k] + a1[k] * (h / 2.0));
    let a2 = accel(t + h / 2.0, &q2, &qd2);
    let q3 = each(|k| q[k] + qd2[k] * (h / 2.0));
    let qd3 = each(|k| qd[k] + a2[k] * (h / 2.0));
    let a3 = accel(t + h / 2.0, &q3, &qd3);
    let q4 = each(|k| q[k] + qd3[k] * h);
    let qd4 = each(|k| qd[k] + a3[k] * h);
    let a4 = accel(t + h, &q4, &qd4);
    *q = each(|k| {
        q[k] + qd[k] * (h / 6.0) + qd2[k] * (h / 3.0) + qd3[k] * (h / 3.0) + qd4[k] * (h / 6.0)
    });
    *qd = each(|k| {
        qd[k] + a1[k] * (h / 6.0) + a2[k] * (h / 3.0) + a3[k] * (h / 3.0) + a4[k] * (h / 6.0)
    });
}
