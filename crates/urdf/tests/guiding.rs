//! Hand guiding (`usde_core::guiding`) on the Panda-like arm from its URDF: the twist is the
//! admittance law's exact response, the joint reference moves the tool at that twist, the dead
//! band and the speed limit hold, a bad wrench stops the tool, bad parameters are refused, and
//! the run-time guide is the fixed-size one.

use nalgebra::{Vector3, Vector6};
use usde_core::dynamic::{DynArm, DynGuide, Point};
use usde_core::guiding::{Admittance, Guide};
use usde_core::model::Chain;
use usde_core::wrench::Damping;
use usde_core::Vector;
use usde_urdf::{Selection, UrdfArm};

mod common;
use common::far;

fn arm() -> UrdfArm {
    let path = format!(
        "{}/../../models/panda-like.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    UrdfArm::from_file_with(std::path::Path::new(&path), &Selection::default()).unwrap()
}

fn chain() -> Chain<7> {
    arm().chain::<7>(Vector3::new(0.0, 0.0, -9.81)).unwrap()
}

const HOME: [f64; 7] = [0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0];
const TOOL: [f64; 3] = [0.0, 0.0, 0.1];

/// Steps a guide under a constant wrench for `steps` samples of `dt`; returns the guide.
fn pushed(params: Admittance, wrench: Vector6<f64>, steps: usize, dt: f64) -> Guide<7> {
    let c = chain();
    let mut g = Guide::<7>::new(params, Vector::<7>::from(HOME)).unwrap();
    for _ in 0..steps {
        let jac = c.point_jacobian(&g.reference().q, 6, &Vector3::from(TOOL));
        g.step(&jac, &wrench, dt);
    }
    g
}

#[test]
fn the_twist_is_the_admittance_laws_exact_response() {
    let p = Admittance {
        max_speed: [10.0, 10.0],
        ..Admittance::default()
    };
    let f = Vector3::new(6.0, -8.0, 0.0); // 10 N
    let m = Vector3::new(0.0, 0.0, 1.3); // 1.3 N m
    let wrench = Vector6::new(f[0], f[1], f[2], m[0], m[1], m[2]);
    let (dt, steps) = (1e-3, 150);
    let g = pushed(p, wrench, steps, dt);
    let t = dt * steps as f64;
    // v(t) = band(F) / D (1 - exp(-t D / M)), band(f) = f (1 - b / |f|).
    let v = |f: Vector3<f64>, part: usize| {
        let band = f * (1.0 - p.dead_band[part] / f.norm());
        band / p.damping[part] * (1.0 - (-t * p.damping[part] / p.mass[part]).exp())
    };
    let expected = [v(f, 0).as_slice(), v(m, 1).as_slice()].concat();
    let d = far(g.twist().as_slice(), &expected);
    assert!(
        d < 1e-12,
        "twist {:?} against the law's {expected:?}",
        g.twist()
    );
}

#[test]
fn the_reference_moves_the_tool_at_the_twist() {
    let c = chain();
    let p = Admittance {
        ik_damping: Damping {
            lambda: 0.0,
            epsilon: 0.1,
        },
        ..Admittance::default()
    };
    let wrench = Vector6::new(12.0, 5.0, -9.0, 0.4, -0.5, 0.2);
    let mut g = Guide::<7>::new(p, Vector::<7>::from(HOME)).unwrap();
    let tool = Vector3::from(TOOL);
    let start = c.point_jacobian(&g.reference().q, 6, &tool).point;
    let mut travelled = Vector3::zeros();
    for _ in 0..300 {
        let jac = c.point_jacobian(&g.reference().q, 6, &tool);
        let r = *g.step(&jac, &wrench, 1e-3);
        // Undamped, J q_d' is the twist exactly (seven joints, six directions); the default
        // damps only below a singular value of 0.1, which this motion stays above.
        let tool_twist = jac.j * r.qd;
        assert!(far(tool_twist.as_slice(), g.twist().as_slice()) < 1e-10);
        travelled += g.twist().fixed_rows::<3>(0) * 1e-3;
    }
    let end = c.point_jacobian(&g.reference().q, 6, &tool).point;
    // The reference's pose carries the tool where the twist says (to the Euler step's order).
    assert!(
        (end - start - travelled).norm() < 1e-2 * travelled.norm(),
        "{end} - {start} vs {travelled}"
    );
    assert!(travelled.norm() > 0.01);
}

#[test]
fn at_a_singularity_the_joints_stay_bounded_and_away_from_it_the_default_is_exact() {
    // Pushed out along x, the Panda-like arm straightens its elbow (the smallest singular
    // value of J goes to 0 about 15 cm out): the damped inverse stops the tool there with the
    // joints' speed bounded by |v| / (2 lambda); before it, the tool moves at the twist.
    let c = chain();
    let tool = Vector3::from(TOOL);
    let p = Admittance::default();
    let mut g = Guide::<7>::new(p, Vector::<7>::from(HOME)).unwrap();
    let wrench = Vector6::new(15.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut fastest: f64 = 0.0;
    for i in 0..1500 {
        let jac = c.point_jacobian(&g.reference().q, 6, &tool);
        let r = *g.step(&jac, &wrench, 1e-3);
        fastest = fastest.max(r.qd.amax());
        if i < 300 {
            let tool_twist = jac.j * r.qd;
            assert!(
                far(tool_twist.as_slice(), g.twist().as_slice()) < 1e-9,
                "sample {i}"
            );
        }
    }
    let bound = p.max_speed[0] / (2.0 * p.ik_damping.lambda);
    assert!(fastest.is_finite() && fastest <= bound, "{fastest} rad/s");
    let jac = c.point_jacobian(&g.reference().q, 6, &tool);
    let sigma = nalgebra::SVD::new(jac.j, false, false).singular_values;
    assert!(
        sigma.min() < 0.02,
        "the push did not reach the singularity: {sigma}"
    );
}

#[test]
fn below_the_dead_band_nothing_moves_and_the_speed_is_held() {
    let p = Admittance::default();
    let g = pushed(p, Vector6::new(2.0, -2.0, 0.5, 0.1, 0.2, -0.1), 500, 1e-3);
    assert_eq!(*g.twist(), Vector6::zeros());
    assert_eq!(g.reference().q, Vector::<7>::from(HOME));
    let g = pushed(p, Vector6::new(0.0, 0.0, 500.0, 0.0, 50.0, 0.0), 2000, 1e-3);
    let (v, w) = (
        g.twist().fixed_rows::<3>(0).norm(),
        g.twist().fixed_rows::<3>(3).norm(),
    );
    assert!(
        (v - p.max_speed[0]).abs() < 1e-12 && (w - p.max_speed[1]).abs() < 1e-12,
        "{v} {w}"
    );
}

#[test]
fn a_bad_wrench_or_period_stops_the_tool_where_it_is() {
    let c = chain();
    let tool = Vector3::from(TOOL);
    let mut g = pushed(
        Admittance::default(),
        Vector6::new(20.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        200,
        1e-3,
    );
    let q = g.reference().q;
    for (wrench, dt) in [
        (Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0), 1e-3),
        (Vector6::new(20.0, 0.0, 0.0, 0.0, f64::INFINITY, 0.0), 1e-3),
        (Vector6::new(20.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0),
        (Vector6::new(20.0, 0.0, 0.0, 0.0, 0.0, 0.0), f64::NAN),
    ] {
        let jac = c.point_jacobian(&q, 6, &tool);
        let r = *g.step(&jac, &wrench, dt);
        assert_eq!(r.q, q);
        assert_eq!(r.qd, Vector::<7>::zeros());
        assert_eq!(*g.twist(), Vector6::zeros());
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let q = Vector::<7>::from(HOME);
    for (p, name) in [
        (
            Admittance {
                mass: [0.0, 0.1],
                ..Admittance::default()
            },
            "mass",
        ),
        (
            Admittance {
                damping: [50.0, -1.0],
                ..Admittance::default()
            },
            "rotational damping",
        ),
        (
            Admittance {
                max_speed: [f64::NAN, 0.5],
                ..Admittance::default()
            },
            "max_speed",
        ),
        (
            Admittance {
                dead_band: [-1.0, 0.3],
                ..Admittance::default()
            },
            "dead_band",
        ),
        (
            Admittance {
                ik_damping: Damping {
                    lambda: f64::INFINITY,
                    epsilon: 0.1,
                },
                ..Admittance::default()
            },
            "ik_damping",
        ),
        (
            Admittance {
                ik_damping: Damping {
                    lambda: 0.05,
                    epsilon: 0.0,
                },
                ..Admittance::default()
            },
            "ik_damping epsilon",
        ),
    ] {
        let e = Guide::<7>::new(p, q).unwrap_err().to_string();
        assert!(e.contains(&format!("`{name}`")), "{e}");
    }
    let mut nan = q;
    nan[2] = f64::NAN;
    assert!(Guide::<7>::new(Admittance::default(), nan).is_err());
}

#[test]
fn the_run_time_guide_is_the_fixed_size_one() {
    let u = arm();
    let dynamic = DynArm::chain(
        u.chain::<7>(Vector3::new(0.0, 0.0, -9.81)).unwrap().links(),
        [0.0, 0.0, -9.81],
    )
    .unwrap();
    let at = Point::on_body(6, TOOL);
    let mut d = DynGuide::new(&dynamic, at, Admittance::default(), &HOME).unwrap();
    let wrench = [9.0, -4.0, 7.0, 0.5, 0.0, -0.4];
    let g = pushed(Admittance::default(), Vector6::from(wrench), 400, 1e-3);
    for _ in 0..400 {
        d.step(&wrench, 1e-3).unwrap();
    }
    let (q, qd, _) = d.reference();
    assert!(far(q, g.reference().q.as_slice()) < 1e-12);
    assert!(far(qd, g.reference().qd.as_slice()) < 1e-12);
    assert!(DynGuide::new(
        &DynArm::scara(),
        Point::on_body(1, TOOL),
        Admittance::default(),
        &[0.0, 0.0]
    )
    .is_err());
    assert!(DynGuide::new(&dynamic, at, Admittance::default(), &HOME[..6]).is_err());
}
