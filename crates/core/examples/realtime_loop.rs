//! Dropping the USDE into your own 1 kHz control loop.
//!
//! The loop below is what runs on the target: read the encoders, call `step`, write the torque.
//! Here the "hardware" is a crude Euler simulation of the paper's SCARA with a constant unknown
//! load, so the example runs anywhere: `cargo run -p usde-core --example realtime_loop`.
//!
//! The USDE knows only `M(q)` (here the paper's model); Coriolis, gravity, friction and the load
//! are estimated together as `eps_hat` and cancelled.

use usde_core::prelude::*;

fn main() -> Result<(), Error> {
    let model = Scara::paper();
    let ts = 1e-3; // 1 kHz
    let control = SampledLoop::new(
        Usde::new(0.02)?, // filter constant k [s]
        UsdeControl::new(Matrix::<2>::identity() * 5.0, Matrix::<2>::identity())?,
        ts,
    )?;

    // The "robot": true state and an unknown constant load on both joints.
    let (mut q, mut qd) = (Vector::<2>::zeros(), Vector::<2>::zeros());
    let load = Vector::<2>::new(0.8, -0.4);

    let mut state = control.init_state(&model, &Measurement::new(q, qd));
    for n in 0..=5000 {
        let t = n as f64 * ts;
        // 1. measure
        let y = Measurement::new(q, qd);
        // 2.-3. estimate from y[n] and tau[n-1], then compute tau[n]: allocation-free, bounded.
        let reference = Reference {
            q: Vector::<2>::new(t.sin(), t.sin()),
            qd: Vector::<2>::new(t.cos(), t.cos()),
            qdd: Vector::<2>::new(-t.sin(), -t.sin()),
        };
        let out = control.step(&model, &mut state, &y, &reference);
        // 4. apply tau[n] until the next tick (here: 10 Euler sub-steps of the true arm).
        for _ in 0..10 {
            let m = model.mass_matrix(&q);
            let c = model.coriolis_matrix(&q, &qd);
            let qdd = m
                .cholesky()
                .expect("M is positive definite")
                .solve(&(out.tau + load - c * qd));
            q += qd * (ts / 10.0);
            qd += qdd * (ts / 10.0);
        }
        if n % 1000 == 0 {
            let eps = load - model.h(&y.q, &y.qd);
            println!(
                "t = {t:.1} s  e = [{:+.2e}, {:+.2e}] rad  eps_hat - eps = [{:+.2e}, {:+.2e}] N m",
                y.q[0] - reference.q[0],
                y.q[1] - reference.q[1],
                out.estimate[0] - eps[0],
                out.estimate[1] - eps[1],
            );
        }
    }
    Ok(())
}
