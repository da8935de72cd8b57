//! Arms from URDF in the simulator: energy balance on a frictionless run, and the USDE tracking
//! the Puma 560 and the Panda-like arm with no model of gravity or Coriolis.

use std::path::PathBuf;

use nalgebra::Vector3;
use usde_core::prelude::*;
use usde_sim::plant::Plant;
use usde_sim::reference::Trajectory;
use usde_sim::simulate::{self, ContinuousTiming};
use usde_sim::{Kind, Scenario};
use usde_urdf::UrdfArm;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

#[test]
fn energy_balance_on_a_frictionless_puma_run() {
    // d/dt (q'^T M q' / 2 + V) = q'^T tau: integrated, E(T) - E(0) = int q'^T tau dt.
    let arm = UrdfArm::from_file(&repo("models/puma560.urdf")).unwrap();
    let chain = arm.chain::<6>(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let plant = Plant {
        model: chain,
        friction: None,
        additive: vec![],
        torque_limits: None,
    };
    let k = Matrix::<6>::from_diagonal(&Vector::<6>::from_column_slice(&[
        25.0, 17.0, 3.0, 0.02, 0.01, 0.001,
    ]));
    let control = ContinuousLoop::new(
        NoEstimator,
        MudeControl::new(k, Matrix::identity()).unwrap(),
    );
    let reference = Trajectory::Sine {
        amplitude: Vector::<6>::repeat(0.8),
        omega: 1.5,
    };
    let timing = ContinuousTiming {
        duration: 2.0,
        step: 1e-4,
        output_every: 1,
    };
    let tr = simulate::continuous(&plant, &chain, &control, &reference, timing, &|_| {}).unwrap();
    let col = |c: &Vec<Vec<f64>>, i: usize| Vector::<6>::from_fn(|j, _| c[j][i]);
    let energy = |i: usize| {
        let (q, qd) = (col(&tr.q, i), col(&tr.dq, i));
        0.5 * (qd.transpose() * chain.mass_matrix(&q) * qd)[0] + chain.potential_energy(&q)
    };
    let power = |i: usize| col(&tr.dq, i).dot(&col(&tr.tau, i));
    let (mut work, mut scale) = (0.0, 0.0);
    for i in 1..tr.len() {
        let dt = tr.t[i] - tr.t[i - 1];
        work += 0.5 * (power(i) + power(i - 1)) * dt;
        scale += 0.5 * (power(i).abs() + power(i - 1).abs()) * dt;
    }
    let gained = energy(tr.len() - 1) - energy(0);
    assert!(scale > 1.0, "the run should exchange energy, {scale} J");
    assert!(
        (gained - work).abs() < 1e-6 * scale,
        "energy {gained} J against work {work} J"
    );
}

fn gravity_scenario(name: &str) -> Scenario {
    let path = repo(&format!("scenarios/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap();
    Scenario::from_toml(&path.display().to_string(), &text).unwrap()
}

/// RMS over `[1 s, end]` of each joint's gravity torque along the recorded motion.
fn gravity_rms<const N: usize>(urdf: &str, tr: &usde_sim::Trace) -> Vec<f64> {
    let chain = UrdfArm::from_file(&repo(urdf))
        .unwrap()
        .chain::<N>(Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    let start = tr.t.partition_point(|&t| t < 1.0);
    let mut sum = vec![0.0; N];
    for i in start..tr.len() {
        let g = chain.gravity(&Vector::<N>::from_fn(|j, _| tr.q[j][i]));
        for j in 0..N {
            sum[j] += g[j] * g[j];
        }
    }
    sum.iter()
        .map(|s| (s / (tr.len() - start) as f64).sqrt())
        .collect()
}

fn check_gravity_arm(name: &str, gravity: Vec<f64>, s: &Scenario, usde: &usde_sim::RunResult) {
    let pd = s.run(Kind::Pd, &|_| {}).unwrap();
    // With no model of gravity or Coriolis, the USDE-based controller tracks better than PD with
    // the whole model (controller (23) with d_hat = 0 keeps M q_r' + C q_r + G), on every joint.
    for j in 0..s.joints() {
        assert!(
            usde.metrics.as_ref().unwrap().rmse_e[j] < pd.metrics.as_ref().unwrap().rmse_e[j],
            "{name} joint {}: USDE {} against PD {}",
            j + 1,
            usde.metrics.as_ref().unwrap().rmse_e[j],
            pd.metrics.as_ref().unwrap().rmse_e[j]
        );
    }
    // Its estimate follows the lumped eps, gravity included: within 10 % RMS on every joint
    // that carries more than 1 N m of gravity.
    let (err, truth) = (
        usde.metrics.as_ref().unwrap().rms_est_err.as_ref().unwrap(),
        usde.metrics.as_ref().unwrap().rms_truth.as_ref().unwrap(),
    );
    let loaded: Vec<usize> = (0..s.joints()).filter(|&j| gravity[j] > 1.0).collect();
    assert!(loaded.len() >= 2, "{name}: {gravity:?}");
    for j in loaded {
        assert!(
            err[j] < 0.1 * truth[j],
            "{name} joint {}: {} of {}",
            j + 1,
            err[j],
            truth[j]
        );
    }
}

#[test]
fn usde_tracks_the_puma_and_the_panda_with_no_gravity_model() {
    let s = gravity_scenario("gravity-puma560");
    let usde = s.run(Kind::Usde, &|_| {}).unwrap();
    check_gravity_arm(
        "gravity-puma560",
        gravity_rms::<6>("models/puma560.urdf", &usde.trace),
        &s,
        &usde,
    );
    let s = gravity_scenario("gravity-panda");
    let usde = s.run(Kind::Usde, &|_| {}).unwrap();
    check_gravity_arm(
        "gravity-panda",
        gravity_rms::<7>("models/panda-like.urdf", &usde.trace),
        &s,
        &usde,
    );
}

/// Friction known to the model (`Chain::with_friction`, as a URDF's `<dynamics>` gives it): on a
/// plant with exactly that friction and a constant external torque, the MUDE and the GMO recover
/// the external torque alone, exactly once the filter's transient has died out; the same
/// estimators on the rigid model see friction in it too.
#[test]
fn known_friction_leaves_the_external_torque_alone_to_the_mude_and_the_gmo() {
    let arm = UrdfArm::from_file(&repo("models/vertical-2r.urdf")).unwrap();
    let rigid = arm.chain::<2>(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let with = rigid
        .with_friction(usde_core::model::JointFriction {
            viscous: [0.8, 0.5],
            coulomb: [1.5, 0.7],
            coulomb_velocity: 0.05,
        })
        .unwrap();
    let d = Vector::<2>::new(2.0, -1.0);
    let plant = Plant {
        model: with,
        friction: None,
        additive: vec![usde_sim::disturbance::Additive::Constant { value: d }],
        torque_limits: None,
    };
    let reference = Trajectory::Sine {
        amplitude: Vector::<2>::new(0.8, 0.8),
        omega: 2.0,
    };
    let timing = ContinuousTiming {
        duration: 1.0,
        step: 1e-4,
        output_every: 10,
    };
    let (k, gains, eta) = (
        0.01,
        Matrix::<2>::identity() * 20.0,
        Matrix::<2>::identity(),
    );
    let last = |tr: &usde_sim::Trace| {
        let i = tr.len() - 1;
        let e = (0..2).map(|j| (tr.estimate[j][i] - d[j]).abs());
        e.fold(
            0.0,
            |m: f64, x| if x.is_nan() { f64::NAN } else { m.max(x) },
        )
    };
    let mude = ContinuousLoop::new(Mude::new(k).unwrap(), MudeControl::new(gains, eta).unwrap());
    let gmo = ContinuousLoop::new(
        Gmo::new(Matrix::<2>::identity() / k).unwrap(),
        MudeControl::new(gains, eta).unwrap(),
    );
    let run_mude = |model: &usde_core::model::Chain<2>| {
        simulate::continuous(&plant, model, &mude, &reference, timing, &|_| {}).unwrap()
    };
    let run_gmo = |model: &usde_core::model::Chain<2>| {
        simulate::continuous(&plant, model, &gmo, &reference, timing, &|_| {}).unwrap()
    };
    for (name, known, rigid) in [
        ("MUDE", run_mude(&with), run_mude(&rigid)),
        ("GMO", run_gmo(&with), run_gmo(&rigid)),
    ] {
        assert!(
            last(&known) < 1e-8,
            "{name}, friction known: {:e}",
            last(&known)
        );
        assert!(
            last(&rigid) > 0.1,
            "{name}, rigid model: {:e}",
            last(&rigid)
        );
        // The recorded truth is the disturbance beyond each model: d with it, d - f(q') without.
        let i = known.len() - 1;
        assert!((0..2).all(|j| (known.d[j][i] - d[j]).abs() < 1e-12));
        for i in 0..rigid.len() {
            let qd = Vector::<2>::new(rigid.dq[0][i], rigid.dq[1][i]);
            let f = with.friction().torque(&qd);
            assert!((0..2).all(|j| (rigid.d[j][i] - (d[j] - f[j])).abs() < 1e-12));
        }
    }
}
