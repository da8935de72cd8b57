//! The tool wrench from the external joint torque (`usde_core::wrench`) on real arms from their
//! URDFs: the point Jacobian against finite differences of the forward kinematics, any wrench
//! recovered exactly away from a singularity (6 and 7 joints), the directions a 4-joint arm
//! cannot feel reported and left out, the damping bounded near a singularity, the frames and
//! the tare. (Against Pinocchio's frame Jacobian: tests/python/test_wrench.py.)

use nalgebra::{Vector3, Vector6};
use usde_core::model::Chain;
use usde_core::wrench::{Damping, Frame, Wrench};
use usde_core::Vector;
use usde_urdf::{Selection, UrdfArm};

mod common;
use common::far;

fn arm(name: &str) -> UrdfArm {
    let path = format!("{}/../../models/{name}.urdf", env!("CARGO_MANIFEST_DIR"));
    UrdfArm::from_file_with(std::path::Path::new(&path), &Selection::default()).unwrap()
}

fn chain<const N: usize>(name: &str) -> Chain<N> {
    arm(name).chain::<N>(Vector3::new(0.0, 0.0, -9.81)).unwrap()
}

/// The wrench of `tau` at `jac`, in the world's axes, with the default damping and no tare.
fn world<const N: usize>(
    jac: &usde_core::model::PointJacobian<N>,
    tau: &Vector<N>,
) -> Option<Wrench> {
    Wrench::of(
        jac,
        tau,
        &Damping::default(),
        Frame::World,
        &Vector6::zeros(),
    )
}

fn pose<const N: usize>(seed: f64) -> Vector<N> {
    Vector::<N>::from_fn(|i, _| 0.3 + seed * (0.7 * i as f64).sin())
}

#[test]
fn the_point_jacobian_is_the_derivative_of_the_point_and_the_body_rotation() {
    fn check<const N: usize>(name: &str) {
        let c = chain::<N>(name);
        let q = pose::<N>(0.8);
        let offset = Vector3::new(0.02, -0.03, 0.107);
        for body in [N - 1, N / 2] {
            let jac = c.point_jacobian(&q, body, &offset);
            let h = 1e-6;
            for i in 0..N {
                let mut up = q;
                let mut down = q;
                up[i] += h;
                down[i] -= h;
                let (a, b) = (
                    c.point_jacobian(&up, body, &offset),
                    c.point_jacobian(&down, body, &offset),
                );
                let velocity = (a.point - b.point) / (2.0 * h);
                // R' R^T = [w]x
                let w = (a.rotation - b.rotation) / (2.0 * h) * jac.rotation.transpose();
                let omega = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
                let column: Vec<f64> = jac.j.column(i).iter().copied().collect();
                let want: Vec<f64> = velocity.iter().chain(omega.iter()).copied().collect();
                assert!(
                    far(&column, &want) < 1e-7,
                    "{name} body {body} joint {i}: {column:?} {want:?}"
                );
                if i > body {
                    assert!(column.iter().all(|x| *x == 0.0));
                }
            }
        }
    }
    check::<7>("panda-like");
    check::<6>("puma560");
    check::<2>("scara");
}

#[test]
fn any_wrench_is_recovered_exactly_away_from_a_singularity() {
    fn check<const N: usize>(name: &str) {
        let c = chain::<N>(name);
        for seed in [0.5, 0.9, -0.6] {
            let q = pose::<N>(seed);
            let jac = c.point_jacobian(&q, N - 1, &Vector3::new(0.0, 0.0, 0.1));
            let truth = Vector6::new(12.0, -7.5, 30.0, 0.8, -1.1, 0.4);
            let tau = jac.j.transpose() * truth;
            let w = world(&jac, &tau).unwrap();
            assert!(!w.damped, "{name} at {seed}: {:?}", w.singular_values);
            assert!(
                far(w.as_vector().as_slice(), truth.as_slice()) < 1e-9,
                "{name}: {:?}",
                w.as_vector()
            );
            assert!(w.singular_values.windows(2).all(|s| s[0] >= s[1]));
            // The link frame is the world's rotated into the body's axes.
            let l = Wrench::of(
                &jac,
                &tau,
                &Damping::default(),
                Frame::Link,
                &Vector6::zeros(),
            )
            .unwrap();
            let rt = jac.rotation.transpose();
            assert!(
                (l.force - rt * w.force).amax() < 1e-9 && (l.torque - rt * w.torque).amax() < 1e-9
            );
            // A tare is subtracted in the frame it is given in.
            let tare = Vector6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3);
            let t = Wrench::of(&jac, &tau, &Damping::default(), Frame::Link, &tare).unwrap();
            assert!(far(t.as_vector().as_slice(), (l.as_vector() - tare).as_slice()) < 1e-12);
        }
    }
    check::<7>("panda-like");
    check::<6>("puma560");
}

#[test]
fn a_four_joint_arm_feels_four_directions_and_says_which() {
    let panda = arm("panda-like");
    let links: [usde_core::model::Link; 4] = core::array::from_fn(|i| panda.links[i]);
    let c = Chain::new(links, Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let q = pose::<4>(0.7);
    let jac = c.point_jacobian(&q, 3, &Vector3::new(0.0, 0.05, 0.1));
    let truth = Vector6::new(5.0, 3.0, -4.0, 0.2, 0.0, -0.3);
    let tau = jac.j.transpose() * truth;
    let w = world(&jac, &tau).unwrap();
    let s = w.singular_values;
    assert!(s[3] > 0.01 && s[4] == 0.0 && s[5] == 0.0, "{s:?}");
    // What it reports reproduces the joint torque, and has nothing along the unfelt directions.
    let back = jac.j.transpose() * w.as_vector();
    assert!(
        far(back.as_slice(), tau.as_slice()) < 1e-9,
        "{back:?} {tau:?}"
    );
    for k in [4, 5] {
        assert!(w.directions.column(k).dot(&w.as_vector()).abs() < 1e-9);
    }
}

#[test]
fn near_a_singularity_the_damping_keeps_the_estimate_bounded() {
    // The Puma's wrist singularity (q5 = 0): joints 4 and 6 align.
    let c = chain::<6>("puma560");
    let mut q = pose::<6>(0.6);
    let noise = Vector::<6>::new(0.01, -0.02, 0.015, 0.03, -0.01, 0.02);
    let mut largest = 0.0_f64;
    for q5 in [1e-1, 1e-2, 1e-4, 0.0] {
        q[4] = q5;
        let jac = c.point_jacobian(&q, 5, &Vector3::new(0.0, 0.0, 0.1));
        let w = world(&jac, &noise).unwrap();
        largest = largest.max(w.as_vector().norm());
        if q5 < 1e-3 {
            assert!(
                w.damped && w.singular_values[5] < 0.1,
                "{:?}",
                w.singular_values
            );
        }
    }
    // Torque noise of a few 0.01 N m stays a wrench of a few N, not thousands.
    assert!(largest < 5.0, "{largest}");
    // A NaN is no wrench.
    let jac = c.point_jacobian(&q, 5, &Vector3::zeros());
    let nan = Vector::<6>::from_element(f64::NAN);
    assert!(world(&jac, &nan).is_none());
}

#[test]
fn a_warm_started_estimate_along_a_motion_is_the_cold_one() {
    // 3000 samples of a 1 kHz motion through the Panda-like arm's workspace (past the
    // re-orthonormalization at 1024), each sample's directions started from the last one's.
    let c = chain::<7>("panda-like");
    let offset = Vector3::new(0.0, 0.0, 0.1);
    let mut warm = usde_core::wrench::WarmStart::default();
    let (mut worst, mut sigma): (f64, f64) = (0.0, 0.0);
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let q =
            Vector::<7>::from_fn(|i, _| 0.4 * (t * (1.0 + 0.3 * i as f64)).sin() + 0.1 * i as f64);
        let tau = Vector::<7>::from_fn(|i, _| (t + i as f64).cos());
        let jac = c.point_jacobian(&q, 6, &offset);
        let (d, f) = (Damping::default(), Vector6::zeros());
        let cold = Wrench::of(&jac, &tau, &d, Frame::Link, &f).unwrap();
        let hot = Wrench::tracked(&jac, &tau, &d, Frame::Link, &f, &mut warm).unwrap();
        let (a, b) = (cold.as_vector(), hot.as_vector());
        let scale = a.norm().max(1.0);
        worst = worst.max(far(a.as_slice(), b.as_slice()) / scale);
        // Away from a singularity the singular values are only reported: their directions are
        // converged to 1e-6, which leaves the values within about 1e-12 of the exact ones.
        sigma = sigma.max(far(&cold.singular_values, &hot.singular_values));
        let exact = nalgebra::SVD::new(jac.j, false, false).singular_values;
        sigma = sigma.max(far(exact.as_slice(), &hot.singular_values));
    }
    assert!(worst < 1e-10, "warm and cold wrenches differ by {worst:e}");
    assert!(sigma < 1e-8, "singular values off by {sigma:e}");
}
