//! Safe on a robot it has never seen (issue 31), on `tests/data/iiwa14-like.urdf`: iiwa_stack's
//! layout, with `<dynamics damping="0.5"/>` on every joint and a 1e-3 kg m^2 wrist.
//!
//! * A published file's friction is left out by default and said so; a file `usde identify`
//!   wrote keeps it.
//! * Taken anyway, a friction steeper at rest than the joint's `K` is refused (naming the joint,
//!   the slope and the largest stable one) or clamped to it; clamped, the loop that ran away in
//!   27 ms (the report, with the file's damping compensated as it was) tracks.
//! * A runaway stops pushing: every tick after it returns a torque that does no positive work
//!   (a wrist that spins up, an arm blocked while its reference ramps), until a reset.

use std::path::{Path, PathBuf};

use nalgebra::{DVector, Vector3};
use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{RunawayTorque, Signal, Status};
use usde_core::dynamic::{Config, DynArm, DynController, FrictionCheck};
use usde_core::error::Error;
use usde_urdf::{Selection, UrdfArm, UrdfFriction};

mod common;
use common::acceleration;

fn iiwa_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/iiwa14-like.urdf")
}

fn iiwa(source: UrdfFriction) -> (DynArm, UrdfArm, Option<String>) {
    let urdf = UrdfArm::open(&iiwa_path(), &Selection::default(), false).unwrap();
    let (urdf, note) = urdf.with_friction_source(source);
    let arm = urdf.dyn_arm(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    (arm, urdf, note)
}

/// The README's quick start on the arm's own rigid bodies (no friction in the plant): every
/// tick's status, and the largest tracking error over the last second.
fn quick_start(plant: &DynArm, ctl: &mut DynController) -> (Vec<Status>, f64) {
    let n = plant.dof();
    let (mut q, mut qd) = (DVector::<f64>::zeros(n), DVector::<f64>::zeros(n));
    let mut tau = vec![0.0; n];
    let (mut statuses, mut late) = (Vec::new(), 0.0_f64);
    for tick in 0..3000 {
        let t = tick as f64 * 1e-3;
        // q_d = 0.2 (1 - cos t) on every joint, and its two derivatives.
        let every = |v: f64| vec![v; n];
        let q_d = every(0.2 * (1.0 - t.cos()));
        let (qd_d, qdd_d) = (every(0.2 * t.sin()), every(0.2 * t.cos()));
        let (q_now, qd_now) = (q.as_slice(), qd.as_slice());
        let s = ctl.step(q_now, qd_now, 1e-3, None, &q_d, &qd_d, &qdd_d, &mut tau);
        let s = s.unwrap();
        if !statuses.contains(&s) {
            statuses.push(s);
        }
        if t >= 2.0 {
            late = late.max((0..n).fold(0.0_f64, |w, j| w.max((q[j] - q_d[j]).abs())));
        }
        let qdd = acceleration(plant, &q, &qd, &DVector::from_column_slice(&tau));
        qd += qdd * 1e-3;
        q += &qd * 1e-3;
        if !q.iter().all(|x| x.is_finite()) {
            return (statuses, f64::INFINITY);
        }
    }
    (statuses, late)
}

#[test]
fn a_published_files_friction_is_left_out_and_said_so() {
    let (arm, urdf, note) = iiwa(UrdfFriction::Auto);
    assert!(!urdf.identified);
    let note = note.expect("a note");
    assert!(
        note.contains("`iiwa_joint_1`") && note.contains("`iiwa_joint_7`"),
        "{note}"
    );
    assert!(note.contains("not written by `usde identify`"), "{note}");
    assert!(arm.friction_terms().viscous.iter().all(|&b| b == 0.0));
    let (used, _, note) = iiwa(UrdfFriction::Use);
    assert_eq!(note, None);
    assert_eq!(used.friction_terms().viscous, vec![0.5; 7]);
    // A file `usde identify` wrote keeps its friction by default.
    let text = std::fs::read_to_string(iiwa_path()).unwrap();
    let written = usde_urdf::write::with_dynamics(
        &text,
        &urdf,
        &usde_urdf::write::Dynamics {
            links: &urdf.links,
            damping: &[0.25; 7],
            friction: &[0.0; 7],
            rotor_inertia: &[0.0; 7],
        },
    )
    .unwrap();
    assert!(written.contains(usde_urdf::IDENTIFIED_MARK));
    let back = UrdfArm::load("identified.urdf", &written, &Selection::default()).unwrap();
    assert!(back.identified);
    let (back, note) = back.with_friction_source(UrdfFriction::Auto);
    assert_eq!(note, None);
    assert_eq!(back.damping, vec![0.25; 7]);
    // Written again, the mark is not repeated.
    let again = usde_urdf::write::with_dynamics(
        &written,
        &back,
        &usde_urdf::write::Dynamics {
            links: &back.links,
            damping: &[0.25; 7],
            friction: &[0.0; 7],
            rotor_inertia: &[0.0; 7],
        },
    )
    .unwrap();
    assert_eq!(again.matches(usde_urdf::IDENTIFIED_MARK).count(), 1);
    assert_eq!("use".parse::<UrdfFriction>(), Ok(UrdfFriction::Use));
    assert!("on".parse::<UrdfFriction>().unwrap_err().contains("`on`"));
}

#[test]
fn a_friction_too_steep_for_the_loop_is_refused_or_clamped() {
    let (arm, urdf, _) = iiwa(UrdfFriction::Use);
    let (bare, _, _) = iiwa(UrdfFriction::Ignore);
    for kind in [Kind::Pd, Kind::Ndo, Kind::Mude, Kind::Gmo] {
        let mut cfg = Config::new(kind, 7, 1e-3);
        cfg.friction_check = FrictionCheck::Refuse;
        let e = DynController::new(&arm, &cfg).unwrap_err();
        let Error::FrictionSlope {
            joint,
            slope,
            largest,
        } = e
        else {
            panic!("{e}")
        };
        assert_eq!(slope, 0.5);
        let k = DynController::new(&bare, &Config::new(kind, 7, 1e-3))
            .unwrap()
            .gains()
            .to_vec();
        assert_eq!(largest, k[joint]);
        assert!(
            k[joint] < 0.5 && k[..joint].iter().all(|&g| g >= 0.5),
            "{k:?}"
        );
        let text = e.describe(&urdf.joint_names).to_string();
        assert!(
            text.contains(&format!("friction of joint `{}`", urdf.joint_names[joint]))
                && text.contains("5.000e-1")
                && text.contains("largest stable one"),
            "{text}"
        );
        // Clamped (the default): every joint whose K is below 0.5, named; the loop holds on the
        // frictionless arm (it ran away in 27 ms unclamped). The estimators take the rest of the
        // model error on and track; PD, which has none, is left with an error of about
        // b q_d' / (K eta) (0.2 rad at b = K), bounded.
        let mut ctl = DynController::new(&arm, &Config::new(kind, 7, 1e-3)).unwrap();
        let clamps = ctl.friction_clamps().to_vec();
        let steep: Vec<usize> = (0..7).filter(|&j| k[j] < 0.5).collect();
        assert_eq!(clamps.iter().map(|c| c.joint).collect::<Vec<_>>(), steep);
        for c in &clamps {
            assert_eq!((c.slope, c.largest), (0.5, k[c.joint]));
            assert!(c.describe(&urdf.joint_names).ends_with("capped at it"));
        }
        let (statuses, late) = quick_start(&bare, &mut ctl);
        let bound = if kind == Kind::Pd { 0.5 } else { 0.05 };
        assert!(
            statuses == [Status::Ok] && late < bound,
            "{kind:?}: {statuses:?} {late}"
        );
    }
    // The cap itself: each joint's viscous friction at most its bound, the Coulomb term kept.
    let k = DynController::new(&bare, &Config::new(Kind::Mude, 7, 1e-3))
        .unwrap()
        .gains()
        .to_vec();
    let capped = arm.with_viscous_at_most(&k).unwrap().friction_terms();
    let want: Vec<f64> = k.iter().map(|&g| g.min(0.5)).collect();
    assert_eq!(capped.viscous, want);
    assert_eq!(capped.coulomb, arm.friction_terms().coulomb);
    // The USDE compensates no friction, so nothing is checked.
    let usde = DynController::new(&arm, &Config::new(Kind::Usde, 7, 1e-3)).unwrap();
    assert!(usde.friction_clamps().is_empty());
}

#[test]
fn a_runaway_stops_pushing_a_spinning_wrist() {
    // Gains at nine tenths of what 1 ms holds, run at 4 ms: the loop goes unstable, the wrist
    // spins up; once caught, every tick brakes (tau . qd <= 0 at every sample).
    let (arm, urdf, _) = iiwa(UrdfFriction::Ignore);
    let n = 7;
    let k = DynController::new(&arm, &Config::new(Kind::Mude, n, 1e-3))
        .unwrap()
        .gains()
        .to_vec();
    for on_runaway in [RunawayTorque::Damp, RunawayTorque::Zero] {
        let mut cfg = Config::new(Kind::Mude, n, 1e-3);
        cfg.gains = Some(
            k.iter()
                .map(|g| 0.9 * g / defaults::BANDWIDTH / 1e-3)
                .collect(),
        );
        cfg.velocity_limits = Some(urdf.runaway_velocity_limits());
        cfg.on_runaway = on_runaway;
        let mut ctl = DynController::new(&arm, &cfg).unwrap();
        let (mut q, mut qd) = (DVector::<f64>::zeros(n), DVector::<f64>::zeros(n));
        let mut tau = vec![0.0; n];
        let mut caught = None;
        let mut energy_out = 0.0;
        for tick in 0..500 {
            let s = ctl
                .step(
                    q.as_slice(),
                    qd.as_slice(),
                    4e-3,
                    None,
                    &[0.3; 7],
                    &[0.0; 7],
                    &[0.0; 7],
                    &mut tau,
                )
                .unwrap();
            if let Status::Runaway { value, limit, .. } = s {
                let first = *caught.get_or_insert((tick, s));
                assert_eq!(s, first.1, "latched: the first runaway's status");
                assert!(value > limit);
                let power: f64 = (0..n).map(|j| tau[j] * qd[j]).sum();
                assert!(power <= 0.0, "tick {tick}: tau . qd = {power}");
                energy_out -= power;
                let want: Vec<f64> = match on_runaway {
                    // Braking with min(K, 10 M_ii(0)) = 10 M_ii(0) here (K is 900 M_ii(0)),
                    // scaled by period / dt = 1/4 for ticks 4 ms apart.
                    RunawayTorque::Damp => (0..n)
                        .map(|j| {
                            let brake = k[j] / defaults::BANDWIDTH * defaults::BRAKE_BANDWIDTH;
                            -brake * (1e-3 / 4e-3) * qd[j]
                        })
                        .collect(),
                    RunawayTorque::Zero => vec![0.0; n],
                };
                for (got, want) in tau.iter().zip(&want) {
                    // (`<=` fails on NaN.)
                    assert!((got - want).abs() <= 1e-12 * want.abs(), "{tau:?} {want:?}");
                }
            }
            let u = DVector::from_column_slice(&tau);
            for _ in 0..40 {
                let a = acceleration(&arm, &q, &qd, &u);
                qd += a * 1e-4;
                q += &qd * 1e-4;
            }
            assert!(q.iter().all(|x| x.is_finite()), "tick {tick}: diverged");
            if caught.is_some_and(|(at, _)| tick > at + 100) {
                break; // (an explicit plant integration of a coasting arm is not the point)
            }
        }
        assert!(caught.is_some(), "{on_runaway:?}: never caught");
        if on_runaway == RunawayTorque::Damp {
            assert!(energy_out > 0.0, "the brake took energy out");
        }
    }
}

#[test]
fn a_runaway_stops_pushing_a_blocked_arm() {
    // The arm blocked at zero while its reference ramps at 1 rad/s: the error runs past pi/2 and
    // from then on the torque is zero (braking a joint that does not move pushes on nothing),
    // where holding the last command pushed on at full feedback.
    let (arm, urdf, _) = iiwa(UrdfFriction::Ignore);
    let mut ctl = DynController::new(&arm, &Config::new(Kind::Mude, 7, 1e-3)).unwrap();
    let zero = [0.0; 7];
    let mut tau = [0.0; 7];
    let mut caught = None;
    for tick in 0..2000 {
        let r = [1e-3 * tick as f64; 7];
        let s = ctl
            .step(&zero, &zero, 1e-3, None, &r, &[1.0; 7], &zero, &mut tau)
            .unwrap();
        match s {
            Status::Ok => assert!(caught.is_none(), "back to ok without a reset"),
            Status::Runaway {
                signal: Signal::TrackingError,
                joint,
                value,
                limit,
            } => {
                caught.get_or_insert(tick);
                assert_eq!(tau, zero, "tick {tick}");
                assert_eq!(limit, std::f64::consts::FRAC_PI_2);
                assert!(value > limit);
                let text = s.describe(&urdf.joint_names).to_string();
                assert!(
                    text.starts_with(&format!(
                        "runaway: |e| of joint `{}` is 1.",
                        urdf.joint_names[joint]
                    )) && text.ends_with("past its runaway limit 1.571"),
                    "{text}"
                );
            }
            other => panic!("{other}"),
        }
    }
    assert_eq!(caught, Some(1571));
    ctl.reset();
    let s = ctl
        .step(&zero, &zero, 1e-3, None, &zero, &zero, &zero, &mut tau)
        .unwrap();
    assert_eq!(s, Status::Ok);
}

/// The README's quick start with the defaults for every kind on the file as a user brings it:
/// the published damping left out, every tick ok, tracking within 0.05 rad.
#[test]
fn the_quick_start_tracks_with_the_defaults_for_every_kind() {
    let (arm, _, _) = iiwa(UrdfFriction::Auto);
    for kind in Kind::ALL {
        let mut ctl = DynController::new(&arm, &Config::new(kind, 7, 1e-3)).unwrap();
        assert!(ctl.friction_clamps().is_empty());
        let (statuses, late) = quick_start(&arm, &mut ctl);
        assert!(
            statuses == [Status::Ok] && late < 0.05,
            "{kind:?}: {statuses:?} {late}"
        );
    }
}

/// The default `K = 40 M_ii(0)` takes the drive's rotor inertia where the file has it (an
/// identified URDF's Drake transmission): the wrist of 1e-3 kg m^2 behind a 0.1 kg m^2 rotor
/// gets a hundred times the gain, and no other joint changes.
#[test]
fn the_default_gain_knows_the_rotor_inertia() {
    let text = std::fs::read_to_string(iiwa_path()).unwrap();
    let with = text
        .replace(
            "</robot>",
            "  <transmission name=\"t7\">\n    <joint name=\"iiwa_joint_7\"/>\n    <actuator name=\"m7\">\n      <drake:rotor_inertia value=\"1e-3\"/>\n      <drake:gear_ratio value=\"10\"/>\n    </actuator>\n  </transmission>\n</robot>",
        )
        .replace("<robot ", "<robot xmlns:drake=\"http://drake.mit.edu\" ");
    let gains = |text: &str| {
        let urdf = UrdfArm::load("iiwa", text, &Selection::default()).unwrap();
        let arm = urdf.dyn_arm(Vector3::new(0.0, 0.0, -9.81)).unwrap();
        DynController::new(&arm, &Config::new(Kind::Mude, 7, 1e-3))
            .unwrap()
            .gains()
            .to_vec()
    };
    let (bare, rotor) = (gains(&text), gains(&with));
    // 1e-3 x 10^2 = 0.1 kg m^2 reflected, K = 40 (M_77 + 0.1).
    let added = defaults::BANDWIDTH * 0.1;
    assert!(
        (rotor[6] - bare[6] - added).abs() < 1e-9,
        "{bare:?} {rotor:?}"
    );
    assert!(rotor[6] > 50.0 * bare[6], "{bare:?} {rotor:?}");
    assert_eq!(rotor[..6], bare[..6]);
}

/// A Coulomb friction is not checked (`FrictionCheck`'s documentation says why): taken with
/// `use` from a file on an arm that has none, its push drives the light wrist to its runaway
/// limit under PD, the MUDE and the GMO, and the runaway latch catches it (the NDO's estimate
/// takes it on and holds). Left out by the default `auto`, every kind tracks.
#[test]
fn a_coulomb_friction_the_arm_lacks_is_caught_by_the_runaway_latch() {
    let text = std::fs::read_to_string(iiwa_path()).unwrap().replace(
        "<dynamics damping=\"0.5\"/>",
        "<dynamics damping=\"0.0\" friction=\"0.8\"/>",
    );
    assert!(text.contains("friction=\"0.8\""));
    let urdf = UrdfArm::load("iiwa", &text, &Selection::default()).unwrap();
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (used, _) = urdf.clone().with_friction_source(UrdfFriction::Use);
    let (auto, _) = urdf.with_friction_source(UrdfFriction::Auto);
    let (bare, _, _) = iiwa(UrdfFriction::Ignore);
    for kind in [Kind::Pd, Kind::Ndo, Kind::Mude, Kind::Gmo] {
        let mut cfg = Config::new(kind, 7, 1e-3);
        cfg.velocity_limits = Some(vec![10.0; 7]);
        let mut ctl = DynController::new(&used.dyn_arm(g).unwrap(), &cfg).unwrap();
        let (statuses, late) = quick_start(&bare, &mut ctl);
        let caught = statuses
            .iter()
            .any(|s| matches!(s, Status::Runaway { joint: 6, .. }));
        assert_eq!(caught, kind != Kind::Ndo, "{kind:?}: {statuses:?} {late}");
        let mut ctl = DynController::new(&auto.dyn_arm(g).unwrap(), &cfg).unwrap();
        let (statuses, late) = quick_start(&bare, &mut ctl);
        assert!(
            statuses == [Status::Ok] && late < 0.05,
            "{kind:?}: {statuses:?} {late}"
        );
    }
}
