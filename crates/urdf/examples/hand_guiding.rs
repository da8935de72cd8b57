//! Hand guiding without a force/torque sensor, in Rust: the Panda-like arm's GMO with
//! controller (23) estimates the tool wrench each tick (`DynController::set_wrench`), and the
//! admittance (`DynGuide`) turns it into the joint reference the controller tracks. The "robot"
//! is the arm's own rigid-body dynamics with a hand pushing the tool (`J^T F` on the joints):
//! 12 N towards the base for a second, then nobody. Prints the tool's speed against the
//! admittance law's (`(|F| - dead band) / D_a` once settled) and its drift after the push. From
//! the repository root: `cargo run --release -p usde-urdf --example hand_guiding`.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use usde_core::compose::Kind;
use usde_core::control_loop::Status;
use usde_core::dynamic::{Config, DynController, DynGuide, DynWrench};
use usde_core::guiding::Admittance;
use usde_core::wrench::{Damping, Frame};
use usde_urdf::{Selection, UrdfArm};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let urdf = UrdfArm::open(
        Path::new("models/panda-like.urdf"),
        &Selection::default(),
        false,
    )?;
    let arm = urdf.dyn_arm([0.0, 0.0, -9.81].into())?;
    let n = arm.dof();
    let tool = urdf.point_at(Some("flange"), [0.0, 0.0, 0.1])?;
    let mut cfg = Config::new(Kind::Gmo, n, 1e-3);
    cfg.eta = vec![10.0; n];
    let mut ctl = DynController::new(&arm, &cfg)?;
    // The tool wrench in the world's axes, from each tick's residual.
    ctl.set_wrench(Some(DynWrench::new(
        &arm,
        tool,
        Damping::default(),
        Frame::World,
    )?))?;
    let home = [0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0];
    let params = Admittance::default();
    let mut guide = DynGuide::new(&arm, tool, params, &home)?;

    let (mut q, mut qd, mut tau) = (home.to_vec(), vec![0.0; n], vec![0.0; n]);
    let (zeros, mut jac) = (vec![0.0; n], vec![0.0; 6 * n]);
    let hand = [-12.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    // The tool's speed late in the push, and its travel over the last second (nobody pushing).
    let (mut pushed_speed, mut travel) = (0.0, DVector::<f64>::zeros(3));
    for tick in 0..3000 {
        let t = tick as f64 * 1e-3;
        // Every tick: the controller on the guide's reference, then the guide on the wrench.
        let (q_d, qd_d, qdd_d) = guide.reference();
        let (q_d, qd_d, qdd_d) = (q_d.to_vec(), qd_d.to_vec(), qdd_d.to_vec());
        let status = ctl.step(&q, &qd, 1e-3, None, &q_d, &qd_d, &qdd_d, &mut tau)?;
        assert_eq!(status, Status::Ok, "at t = {t}");
        let wrench = ctl.wrench().and_then(DynWrench::last).ok_or("no wrench")?;
        let w = wrench.as_vector();
        guide.step(&[w[0], w[1], w[2], w[3], w[4], w[5]], 1e-3)?;

        // Your robot goes here; this one is the arm's own dynamics, pushed at the tool.
        let pushing = t < 1.0;
        arm.point_jacobian(&q, &tool, &mut jac)?;
        let j = DMatrix::from_row_slice(6, n, &jac);
        let tool_velocity = &j * DVector::from_column_slice(&qd);
        if (0.8..1.0).contains(&t) {
            pushed_speed = tool_velocity[0];
        }
        let (mut m, mut c, mut g, mut inv) = (
            vec![0.0; n * n],
            vec![0.0; n * n],
            vec![0.0; n],
            vec![0.0; n],
        );
        arm.dynamics(&q, &qd, &zeros, &mut m, &mut c, &mut g, &mut inv)?;
        let external = if pushing {
            j.transpose() * DVector::from_column_slice(&hand)
        } else {
            DVector::zeros(n)
        };
        let rhs = DVector::from_column_slice(&tau) + external
            - DMatrix::from_row_slice(n, n, &c) * DVector::from_column_slice(&qd)
            - DVector::from_column_slice(&g);
        let qdd = DMatrix::from_row_slice(n, n, &m)
            .cholesky()
            .ok_or("M is not positive definite")?
            .solve(&rhs);
        for k in 0..n {
            qd[k] += qdd[k] * 1e-3;
            q[k] += qd[k] * 1e-3;
        }
        if tick >= 2000 {
            travel += tool_velocity.rows(0, 3) * 1e-3;
        }
    }
    // The admittance law under 12 N, once settled: (12 - dead band) / D_a.
    let law = -(12.0 - params.dead_band[0]) / params.damping[0];
    let drift = travel.norm(); // over 1 s: m/s
    println!(
        "pushed with 12 N: the tool moved at {:.1} mm/s (the law: {:.1} mm/s); \
         then nobody pushing: it drifted {:.3} mm/s",
        pushed_speed * 1e3,
        law * 1e3,
        drift * 1e3
    );
    assert!(
        (pushed_speed - law).abs() < 0.1 * law.abs(),
        "not the law's speed"
    );
    assert!(drift < 1e-3, "the tool drifts");
    Ok(())
}
