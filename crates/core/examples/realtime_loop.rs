//! Dropping the USDE into your own 1 kHz control loop, as on a drive.
//!
//! The loop below is what runs on the target: read the encoders, the measured period and the
//! torque the drive applied, call `step`, write the torque. Here the "hardware" is a crude Euler
//! simulation of the paper's SCARA with a constant unknown load, a drive that saturates at
//! 12 N m, a period that jitters by +-10 %, and one corrupted encoder reading, so the example
//! runs anywhere: `cargo run -p usde-core --example realtime_loop`.
//!
//! The USDE knows only `M(q)` (here the paper's model); Coriolis, gravity, friction and the load
//! are estimated together as `eps_hat` and cancelled. Velocity comes from the positions (the
//! loop's filtered backward difference), as on a drive with encoders only.

use usde_core::prelude::*;

fn main() -> Result<(), Error> {
    let model = Scara::paper();
    let limits = Vector::<2>::new(12.0, 12.0);
    let control = SampledLoop::new(
        Usde::new(0.02)?, // filter constant k [s]
        UsdeControl::new(Matrix::<2>::identity() * 5.0, Matrix::<2>::identity())?,
        1e-3, // nominal period [s]
    )?
    .with_torque_limits(limits)?
    .with_bounds(Vector::repeat(3.2), Vector::repeat(20.0))?
    .with_on_reject(OnReject::Hold)
    .with_velocity(Velocity::FromPosition { filter: 0.002 })?;

    // The "robot": true state and an unknown constant load on both joints.
    let (mut q, mut qd) = (Vector::<2>::zeros(), Vector::<2>::zeros());
    let load = Vector::<2>::new(0.8, -0.4);
    let mut applied = Vector::<2>::zeros(); // what the drive applied over the last period
    let mut state = control.init_state(&model);
    // The period the loop measures: 1 ms +- 10 %, deterministic here.
    let jitter = |n: usize| 1e-3 * (0.9 + 0.01 * ((n * 7919) % 21) as f64);
    let (mut t, mut dt): (f64, f64) = (0.0, 1e-3);
    for n in 0..=5000 {
        // 1. measure (tick 2500: the encoder of joint 2 returns garbage)
        let mut q_meas = q;
        if n == 2500 {
            q_meas[1] = f64::NAN;
        }
        let input = Input::position(q_meas, dt).with_applied(applied);
        let reference = Reference {
            q: Vector::<2>::new(t.sin(), t.sin()),
            qd: Vector::<2>::new(t.cos(), t.cos()),
            qdd: Vector::<2>::new(-t.sin(), -t.sin()),
        };
        // 2.-4. one dynamics pass, estimate, torque: allocation-free, bounded, never panics.
        let out = control.step(&model, &mut state, &input, &reference);
        if !out.status.is_ok() {
            println!(
                "t = {t:.3} s  sample rejected: {} (torque held)",
                out.status
            );
        }
        // 5. the drive applies tau[n] (clamped by its own limits) until the next tick.
        applied = out.tau.zip_map(&limits, |x, l| x.clamp(-l, l));
        let next_dt = jitter(n + 1);
        for _ in 0..10 {
            let m = model.mass_matrix(&q);
            let c = model.coriolis_matrix(&q, &qd);
            let qdd = m
                .cholesky()
                .expect("M is positive definite")
                .solve(&(applied + load - c * qd));
            q += qd * (next_dt / 10.0);
            qd += qdd * (next_dt / 10.0);
        }
        if n % 1000 == 0 {
            let eps = load - model.h(&q, &qd);
            println!(
                "t = {t:.1} s  e = [{:+.2e}, {:+.2e}] rad  eps_hat - eps = [{:+.2e}, {:+.2e}] N m",
                q[0] - reference.q[0],
                q[1] - reference.q[1],
                out.estimate[0] - eps[0],
                out.estimate[1] - eps[1],
            );
        }
        t += next_dt;
        dt = next_dt;
    }
    Ok(())
}
