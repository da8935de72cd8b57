//! The README's Rust quick start (`crates/urdf/tests/readme.rs` checks that the README shows
//! this file as it is, from `use` on): the default loop of every kind on the Puma 560 and the
//! Panda-like arm (or on the URDF files given as arguments), each closed for 3 s around the arm's
//! own rigid-body dynamics. From the repository root:
//! `cargo run --release -p usde-urdf --example quick_start [FILE.urdf ...]`.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use usde_core::compose::Kind;
use usde_core::control_loop::Status;
use usde_core::dynamic::{Config, DynController};
use usde_urdf::{Selection, UrdfArm};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        files = vec![
            "models/puma560.urdf".into(),
            "models/panda-like.urdf".into(),
        ];
    }
    for (file, kind) in files.iter().flat_map(|f| Kind::ALL.map(|k| (f, k))) {
        let urdf = UrdfArm::open(Path::new(file), &Selection::default(), false)?;
        let arm = urdf.dyn_arm([0.0, 0.0, -9.81].into())?;
        let n = arm.dof();
        // The defaults: k = 0.02 s, K = 40 rad/s times each joint's inertia, eta = 1/s;
        // a runaway past pi/2 rad of error or twice the URDF's velocity limit.
        let mut cfg = Config::new(kind, n, 1e-3);
        cfg.velocity_limits = Some(urdf.runaway_velocity_limits());
        let mut ctl = DynController::new(&arm, &cfg)?;

        let (mut q, mut qd, mut tau) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (zeros, mut worst, mut late) = (vec![0.0; n], 0.0_f64, 0.0_f64);
        for tick in 0..3000 {
            let t = tick as f64 * 1e-3;
            // From rest at the zero pose: q_d = 0.2 (1 - cos t) on every joint.
            let (q_d, qd_d, qdd_d) = (
                vec![0.2 * (1.0 - t.cos()); n],
                vec![0.2 * t.sin(); n],
                vec![0.2 * t.cos(); n],
            );
            // Every tick: the encoders, the measured period, the reference; tau to the drive.
            let status = ctl.step(&q, &qd, 1e-3, None, &q_d, &qd_d, &qdd_d, &mut tau)?;
            assert_eq!(status, Status::Ok, "{file} with {kind:?} at t = {t}");
            let e = (0..n).fold(0.0_f64, |w, j| w.max((q[j] - q_d[j]).abs()));
            worst = worst.max(e);
            if t >= 2.0 {
                late = late.max(e);
            }
            // Your robot goes here; this one is the arm's own M q'' + C q' + g = tau.
            let (mut m, mut c, mut g, mut inv) = (
                vec![0.0; n * n],
                vec![0.0; n * n],
                vec![0.0; n],
                vec![0.0; n],
            );
            arm.dynamics(&q, &qd, &zeros, &mut m, &mut c, &mut g, &mut inv)?;
            let (m, c) = (
                DMatrix::from_row_slice(n, n, &m),
                DMatrix::from_row_slice(n, n, &c),
            );
            let rhs = DVector::from_column_slice(&tau)
                - c * DVector::from_column_slice(&qd)
                - DVector::from_column_slice(&g);
            let qdd = m
                .cholesky()
                .ok_or("M is not positive definite")?
                .solve(&rhs);
            for j in 0..n {
                qd[j] += qdd[j] * 1e-3;
                q[j] += qd[j] * 1e-3;
            }
        }
        println!(
            "{file} with {}: {n} joints; largest |q - q_d|: {worst:.1e} rad, {late:.1e} in the \
             last second",
            kind.label()
        );
        assert!(late < 0.05, "{file} with {kind:?} does not track");
    }
    Ok(())
}
