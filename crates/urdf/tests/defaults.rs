//! The runtime controller's defaults mean the same on every arm: on each shipped arm, with
//! gravity, every kind with its default gains (a bandwidth scaled by the arm's inertia) tracks
//! a step on a rigid-body plant at 1 kHz with every tick used; the gains that ran the Puma's
//! wrist away (K = 5 on 4e-5 kg m^2) are refused, naming the joint; and a loop that runs away
//! anyway gets its own status at once.

use nalgebra::{DVector, Vector3};
use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{OnReject, Signal, Status};
use usde_core::dynamic::{Config, DynArm, DynController};
use usde_core::error::Error;
use usde_urdf::UrdfArm;

mod common;
use common::acceleration;

fn arm(name: &str) -> (DynArm, UrdfArm) {
    let path = format!("{}/../../models/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
    let urdf = UrdfArm::from_file(std::path::Path::new(&path)).unwrap();
    let arm = urdf.dyn_arm(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    (arm, urdf)
}

/// Closes the loop for `seconds` at 1 kHz (RK4, 4 plant sub-steps per tick, torque held) from
/// rest at zero toward `target`; the largest |e| over the last second, and the statuses.
fn track(
    arm: &DynArm,
    ctl: &mut DynController,
    target: &[f64],
    seconds: f64,
) -> (f64, Vec<Status>) {
    let n = arm.dof();
    let (ts, sub) = (1e-3, 4);
    let mut q = DVector::<f64>::zeros(n);
    let mut qd = DVector::<f64>::zeros(n);
    let zero = vec![0.0; n];
    let mut tau = vec![0.0; n];
    let mut late: f64 = 0.0;
    let mut statuses = Vec::new();
    let ticks = (seconds / ts) as usize;
    for tick in 0..ticks {
        let s = ctl
            .step(
                q.as_slice(),
                qd.as_slice(),
                ts,
                None,
                target,
                &zero,
                &zero,
                &mut tau,
            )
            .unwrap();
        statuses.push(s);
        let u = DVector::from_column_slice(&tau);
        let h = ts / sub as f64;
        for _ in 0..sub {
            let f = |q: &DVector<f64>, v: &DVector<f64>| (v.clone(), acceleration(arm, q, v, &u));
            let (k1q, k1v) = f(&q, &qd);
            let (k2q, k2v) = f(&(&q + &k1q * (h / 2.0)), &(&qd + &k1v * (h / 2.0)));
            let (k3q, k3v) = f(&(&q + &k2q * (h / 2.0)), &(&qd + &k2v * (h / 2.0)));
            let (k4q, k4v) = f(&(&q + &k3q * h), &(&qd + &k3v * h));
            q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
            qd += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        if tick as f64 * ts >= seconds - 1.0 {
            for j in 0..n {
                let e = (q[j] - target[j]).abs();
                late = if e.is_nan() || e > late {
                    if e.is_nan() {
                        f64::INFINITY
                    } else {
                        e
                    }
                } else {
                    late
                };
            }
        }
    }
    (late, statuses)
}

#[test]
fn the_defaults_track_a_step_on_every_shipped_arm() {
    for name in ["scara", "vertical-2r", "puma560", "panda-like"] {
        let (arm, _) = arm(name);
        let n = arm.dof();
        let target: Vec<f64> = (0..n)
            .map(|j| 0.2 * if j % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        for kind in [Kind::Usde, Kind::Mude, Kind::Gmo, Kind::Ndo] {
            let mut ctl = DynController::new(&arm, &Config::new(kind, n, 1e-3)).unwrap();
            let (late, statuses) = track(&arm, &mut ctl, &target, 8.0);
            assert!(
                statuses.iter().all(Status::is_ok),
                "{name} {kind}: a tick was not used"
            );
            // eta = 1/s: after 7 s the 0.2 rad step is down to 0.2 e^-7 (2e-4 rad), plus what
            // the estimate leaves.
            assert!(
                late < 5e-3,
                "{name} {kind}: |e| over the last second reaches {late:.3e} rad"
            );
        }
    }
}

#[test]
fn a_gain_the_period_cannot_hold_is_refused_naming_the_joint() {
    let (arm, urdf) = arm("puma560");
    let mut cfg = Config::new(Kind::Usde, 6, 1e-3);
    cfg.gains = Some(vec![5.0; 6]); // the paper's K, tuned for the SCARA
    let e = DynController::new(&arm, &cfg).unwrap_err();
    let Error::LoopGain {
        joint,
        loop_gain,
        largest,
        ..
    } = e
    else {
        panic!("{e}");
    };
    assert_eq!(
        joint, 3,
        "joint_4 (1.6e-3 kg m^2) is the first that 5 overdrives"
    );
    assert!(
        loop_gain > 1.0 && largest < 5.0 && largest > 1e-3,
        "{loop_gain} {largest}"
    );
    let message = e.describe(&urdf.joint_names).to_string();
    assert!(message.starts_with("`K` on joint `joint_4`: "), "{message}");
    assert!(message.contains(&format!("{largest:.3e}")), "{message}");
    // The largest safe value is accepted, a little more is not.
    let mut at = vec![5.0, 5.0, 5.0, largest, 1.0, 1e-5];
    cfg.gains = Some(at.clone());
    assert!(matches!(
        DynController::new(&arm, &cfg),
        Err(Error::LoopGain { joint: 4, .. })
    ));
    at[4] = 5e-4;
    at[5] = 3e-5;
    cfg.gains = Some(at.clone());
    assert!(DynController::new(&arm, &cfg).is_ok());
    at[3] = largest * 1.01;
    cfg.gains = Some(at);
    assert!(matches!(
        DynController::new(&arm, &cfg),
        Err(Error::LoopGain { joint: 3, .. })
    ));
}

/// A loop driven unstable on purpose (the largest safe gains on a period ten times too long for
/// them) is told apart from a good one at once: the first tick past a runaway limit gets
/// `Status::Runaway` and the reject policy's torque.
#[test]
fn a_runaway_gets_its_own_status_at_once() {
    let (arm, urdf) = arm("puma560");
    let mut cfg = Config::new(Kind::Mude, 6, 1e-3);
    cfg.on_reject = OnReject::Zero;
    cfg.velocity_limits = Some(urdf.runaway_velocity_limits());
    assert_eq!(
        cfg.velocity_limits.as_deref().unwrap()[0],
        6.0,
        "twice the URDF's 3 rad/s"
    );
    let mut ctl = DynController::new(&arm, &cfg).unwrap();
    let zero = [0.0; 6];
    let mut tau = [1.0; 6];
    // Within the limits: used.
    let s = ctl
        .step(
            &zero, &[1.0; 6], 1e-3, None, &[0.3; 6], &zero, &zero, &mut tau,
        )
        .unwrap();
    assert!(s.is_ok(), "{s}");
    // A velocity past twice the URDF's limit on joint 5: the loop stops pushing and brakes
    // (the default `on_runaway`) with the default gains capped at 10 /s of the inertia,
    // `D = min(K, 10 M_ii(0)) = K / 4`, whatever the reject policy.
    let mut qd = [0.0; 6];
    qd[4] = 6.5;
    let s = ctl
        .step(&zero, &qd, 1e-3, None, &zero, &zero, &zero, &mut tau)
        .unwrap();
    assert_eq!(
        s,
        Status::Runaway {
            signal: Signal::Velocity,
            joint: 4,
            value: 6.5,
            limit: 6.0,
        }
    );
    let d: Vec<f64> = ctl
        .gains()
        .iter()
        .map(|k| k / defaults::BANDWIDTH * defaults::BRAKE_BANDWIDTH)
        .collect();
    // Within rounding of D (`<=` fails on NaN).
    let same = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs())
    };
    let mut braking = [0.0; 6];
    braking[4] = -d[4] * 6.5;
    assert!(
        same(&tau, &braking),
        "the runaway torque brakes joint 5 alone: {tau:?}"
    );
    assert_eq!(
        s.describe(&urdf.joint_names).to_string(),
        "runaway: |qd| of joint `joint_5` is 6.500, past its runaway limit 6.000"
    );
    // Latched: a tick back within the limits (and one past another limit) still stops, with
    // the first runaway's status, until a reset.
    let mut q_d = [0.0; 6];
    q_d[1] = 1.6;
    for (reference, velocity) in [(zero, [0.0; 6]), (q_d, [0.1; 6])] {
        let later = ctl
            .step(
                &zero, &velocity, 1e-3, None, &reference, &zero, &zero, &mut tau,
            )
            .unwrap();
        assert_eq!(later, s);
        let brake: Vec<f64> = (0..6).map(|i| -d[i] * velocity[i]).collect();
        assert!(same(&tau, &brake), "{tau:?} {brake:?}");
    }
    ctl.reset();
    let s = ctl
        .step(&zero, &zero, 1e-3, None, &q_d, &zero, &zero, &mut tau)
        .unwrap();
    assert_eq!(
        s,
        Status::Runaway {
            signal: Signal::TrackingError,
            joint: 1,
            value: 1.6,
            limit: std::f64::consts::FRAC_PI_2,
        }
    );
    assert_eq!(tau, [0.0; 6], "a blocked arm is not pushed");
    assert_eq!(s.code(), "runaway");
    // Infinity switches a limit off.
    cfg.error_limits = Some(vec![f64::INFINITY; 6]);
    let mut ctl = DynController::new(&arm, &cfg).unwrap();
    assert!(ctl
        .step(&zero, &zero, 1e-3, None, &q_d, &zero, &zero, &mut tau)
        .unwrap()
        .is_ok());
    // A loop that diverges is caught within a bounded number of ticks: gains at nine tenths of
    // what a 1 ms period holds, run (a stalled loop) at 20 ms.
    let n = 6;
    let (mut m, mut c, mut g, mut inv) = (vec![0.0; 36], vec![0.0; 36], vec![0.0; 6], vec![0.0; 6]);
    arm.dynamics(&zero, &zero, &zero, &mut m, &mut c, &mut g, &mut inv)
        .unwrap();
    let mut cfg = Config::new(Kind::Mude, n, 1e-3);
    cfg.gains = Some((0..n).map(|i| 0.9 * m[i * n + i] / 1e-3).collect());
    let mut ctl = DynController::new(&arm, &cfg).unwrap();
    let target = [0.2, -0.2, 0.2, -0.2, 0.2, -0.2];
    let mut q = nalgebra::DVector::<f64>::zeros(6);
    let mut qd = nalgebra::DVector::<f64>::zeros(6);
    let mut caught = None;
    for tick in 0..500 {
        let s = ctl
            .step(
                q.as_slice(),
                qd.as_slice(),
                2e-2,
                None,
                &target,
                &zero,
                &zero,
                &mut tau,
            )
            .unwrap();
        if matches!(s, Status::Runaway { .. }) {
            caught = Some(tick);
            break;
        }
        let u = DVector::from_column_slice(&tau);
        for _ in 0..40 {
            let a = acceleration(&arm, &q, &qd, &u);
            qd += a * 5e-4;
            q += &qd * 5e-4;
        }
        assert!(
            q.iter().all(|x| x.abs() < 10.0),
            "tick {tick}: ran away without a status: {q}"
        );
    }
    assert!(caught.is_some(), "the unstable loop was never flagged");
}
