//! The URDF-style chain dynamics against mechanics: CRBA against RNEA, Christoffel symbols from
//! numerical `dM/dq`, Property 1, `M' = dM/dt`, `G = dV/dq`, the one-pass tick
//! (`F`, `H`, `beta`, and the O(n) recursions of controllers (15) and (23)) against the matrices,
//! and the SCARA closed form (26).

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use usde_core::dynamic::DynArm;
use usde_core::model::{
    Chain, JointFriction, JointKind, Link, Needs, RobotModel, Scara, ScaraParams, BODY_PARAMETERS,
};
use usde_core::{Matrix, Vector};

mod common;
use common::err;

fn random_link(rng: &mut ChaCha8Rng) -> Link {
    let mut v = |s: f64| {
        Vector3::new(
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
            rng.gen_range(-s..s),
        )
    };
    let (t, r, axis, com, a) = (v(0.5), v(3.0), v(1.0), v(0.3), v(0.4));
    let b = Matrix3::from_fn(|_, _| rng.gen_range(-0.3..0.3));
    let inertia = b * b.transpose() + Matrix3::identity() * 0.01 + a * a.transpose() * 0.1;
    Link {
        kind: if rng.gen_bool(0.7) {
            JointKind::Revolute
        } else {
            JointKind::Prismatic
        },
        origin: if rng.gen_bool(0.5) {
            Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r))
        } else {
            denavit_hartenberg_like(rng, t)
        },
        // Half of the axes along a coordinate axis (either sign), as in most URDFs.
        axis: if rng.gen_bool(0.5) {
            let mut e = Vector3::zeros();
            e[rng.gen_range(0..3)] = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
            Unit::new_unchecked(e)
        } else {
            Unit::new_normalize(axis)
        },
        mass: rng.gen_range(0.2..5.0),
        com,
        inertia,
    }
}

/// An origin as URDFs from Denavit-Hartenberg tables write them: a rotation about one coordinate
/// axis (often a quarter turn, or none) and an offset along none, one or two coordinate axes, so
/// that the chain's cheap special forms are taken.
fn denavit_hartenberg_like(rng: &mut ChaCha8Rng, t: Vector3<f64>) -> Isometry3<f64> {
    let mut axis = Vector3::zeros();
    axis[rng.gen_range(0..3)] = 1.0;
    let angle = match rng.gen_range(0..4) {
        0 => 0.0,
        1 => core::f64::consts::FRAC_PI_2,
        2 => -core::f64::consts::FRAC_PI_2,
        _ => rng.gen_range(-3.0..3.0),
    };
    let mut offset = Vector3::zeros();
    for _ in 0..rng.gen_range(0..3) {
        let c = rng.gen_range(0..3);
        offset[c] = t[c];
    }
    Isometry3::from_parts(
        Translation3::from(offset),
        UnitQuaternion::from_axis_angle(&Unit::new_unchecked(axis), angle),
    )
}

fn random_chain<const N: usize>(seed: u64) -> Chain<N> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let links = core::array::from_fn(|_| random_link(&mut rng));
    Chain::new(links, Vector3::new(0.3, -0.2, -9.81)).unwrap()
}

fn random_state<const N: usize>(rng: &mut ChaCha8Rng) -> (Vector<N>, Vector<N>) {
    (
        Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
        Vector::<N>::from_fn(|_, _| rng.gen_range(-2.0..2.0)),
    )
}

fn dm_dq<const N: usize>(c: &Chain<N>, q: &Vector<N>, k: usize) -> Matrix<N> {
    let h = 1e-6;
    let mut e = Vector::<N>::zeros();
    e[k] = h;
    (c.crba(&(q + e)) - c.crba(&(q - e))) / (2.0 * h)
}

/// The one-pass tick against the matrices: `F = M q'` and `H = G - S'.h` in O(n), `beta`,
/// and the O(n) recursions of controllers (23) and (15) for random `v`, `a`, `u`.
fn check_tick<const N: usize>(
    chain: &Chain<N>,
    q: &Vector<N>,
    qd: &Vector<N>,
    rng: &mut ChaCha8Rng,
) {
    let m = chain.crba(q);
    let m_dot = chain.mass_matrix_dot(q, qd);
    let c = chain.coriolis(q, qd);
    let g = chain.gravity(q);
    let scale = m.amax().max(1.0) * (1.0 + qd.amax()).powi(2);
    let mut data = chain.data();
    chain.update(&mut data, q, qd, Needs::ALL);
    let t = &data.terms;
    assert_eq!((t.q, t.qd), (*q, *qd));
    assert!(
        err(t.momentum - m * qd) < 1e-12 * scale,
        "N = {N}: F = M q'"
    );
    assert!(
        err(t.h - ((c - m_dot) * qd + g)) < 1e-11 * scale,
        "N = {N}: H"
    );
    assert!(
        err(t.beta - (g - c.transpose() * qd)) < 1e-11 * scale,
        "N = {N}: beta"
    );
    // The tick's M sums the body inertias in the root frame, `crba` in the bodies' own frames.
    assert!(err(t.mass - m) < 1e-14 * scale, "N = {N}: the tick's M");
    assert_eq!(t.mass_dot, m_dot);
    assert!(err(t.bias - (c * qd + g)) < 1e-11 * scale, "N = {N}: bias");
    for _ in 0..3 {
        let (v, a) = random_state::<N>(rng);
        let (u, _) = random_state::<N>(rng);
        let passivity = chain.passivity_torque(&data, &v, &a);
        let s = scale * (1.0 + v.amax() + a.amax());
        assert!(
            err(passivity - (m * a + c * v + g)) < 1e-11 * s,
            "N = {N}: M a + C v + G, off by {:e}",
            err(passivity - (m * a + c * v + g))
        );
        let inertia = chain.inertia_torque(&data, &a, &u);
        let s = scale * (1.0 + u.amax() + a.amax());
        assert!(
            err(inertia - (m * a + m_dot * u)) < 1e-11 * s,
            "N = {N}: M a + M' u, off by {:e}",
            err(inertia - (m * a + m_dot * u))
        );
    }
    // Only what is asked for: a momentum-only pass leaves M untouched.
    let mut lean = chain.data();
    chain.update(
        &mut lean,
        q,
        qd,
        Needs {
            momentum: true,
            ..Needs::NONE
        },
    );
    assert_eq!(lean.terms.momentum, t.momentum);
    assert_eq!(lean.terms.mass, Matrix::<N>::zeros());
}

fn check_chain<const N: usize>(seed: u64) {
    // Every other chain with rotor inertia on its joints: every identity holds with it too.
    let chain = random_chain::<N>(seed);
    let chain = if seed % 2 == 1 {
        let armature = core::array::from_fn(|i| 0.05 * (i + 1) as f64);
        let with = chain.with_armature(armature).unwrap();
        let q = Vector::<N>::from_fn(|i, _| 0.3 * i as f64 - 0.5);
        let added = with.crba(&q) - chain.crba(&q);
        assert!(err(added - Matrix::<N>::from_diagonal(&Vector::<N>::from(armature))) < 1e-14);
        with
    } else {
        chain
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
    for _ in 0..10 {
        let (q, qd) = random_state::<N>(&mut rng);
        let m = chain.crba(&q);
        let scale = m.amax().max(1.0);
        // CRBA equals RNEA column by column.
        let g = chain.rnea(&q, &Vector::zeros(), &Vector::zeros());
        for j in 0..N {
            let mut e = Vector::<N>::zeros();
            e[j] = 1.0;
            let col = chain.rnea(&q, &Vector::zeros(), &e) - g;
            assert!(
                err(col - m.column(j)) < 1e-10 * scale,
                "N = {N}, column {j}"
            );
        }
        // M symmetric positive definite.
        assert!((m - m.transpose()).amax() == 0.0 && m.cholesky().is_some());
        // C q' + G = RNEA(q, q', 0), Property 1, M' = C + C^T = dM/dt.
        let c = chain.coriolis(&q, &qd);
        assert!(err(c * qd + g - chain.rnea(&q, &qd, &Vector::zeros())) < 1e-10 * scale * 4.0);
        let m_dot = chain.mass_matrix_dot(&q, &qd);
        check_tick(&chain, &q, &qd, &mut rng);
        let h = 1e-6;
        let fd = (chain.crba(&(q + qd * h)) - chain.crba(&(q - qd * h))) / (2.0 * h);
        assert!(err(m_dot - fd) < 1e-6 * scale, "N = {N}: M' vs dM/dt");
        let n = m_dot - c * 2.0;
        assert!(err(n + n.transpose()) < 1e-10 * scale);
        // C from the Christoffel symbols of numerical dM/dq.
        let d: Vec<Matrix<N>> = (0..N).map(|k| dm_dq(&chain, &q, k)).collect();
        let christoffel = Matrix::<N>::from_fn(|i, j| {
            (0..N)
                .map(|k| 0.5 * (d[k][(i, j)] + d[j][(i, k)] - d[i][(j, k)]) * qd[k])
                .sum()
        });
        assert!(
            err(c - christoffel) < 1e-6 * scale,
            "N = {N}: C vs Christoffel"
        );
        // G = dV/dq.
        for k in 0..N {
            let mut e = Vector::<N>::zeros();
            e[k] = 1e-6;
            let dv = (chain.potential_energy(&(q + e)) - chain.potential_energy(&(q - e))) / 2e-6;
            assert!(
                (dv - g[k]).abs() < 1e-6 * g.amax().max(1.0),
                "N = {N}: G vs dV/dq"
            );
        }
        // H = -M' q' + C q' + G.
        let h_direct = (c - m_dot) * qd + g;
        assert!(err(chain.h(&q, &qd) - h_direct) < 1e-10 * scale * 4.0);
    }
}

#[test]
fn random_chains_satisfy_the_identities_of_mechanics() {
    for seed in 0..12 {
        check_chain::<1>(seed);
        check_chain::<2>(seed);
        check_chain::<3>(seed);
        check_chain::<6>(seed);
        check_chain::<7>(seed);
        check_chain::<8>(seed);
    }
}

/// A payload on the last body changes every algorithm alike, `crba` (which keeps each body's
/// inertia precomputed in its own frame) included: the scaled chain equals one built from scaled
/// links.
#[test]
fn a_scaled_last_mass_reaches_every_algorithm() {
    let chain = random_chain::<6>(3);
    let scaled = chain.with_last_mass_scaled(2.5);
    let mut links = *chain.links();
    links[5].mass *= 2.5;
    links[5].inertia *= 2.5;
    let rebuilt = Chain::new(links, chain.gravity_vector()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..5 {
        let (q, qd) = random_state::<6>(&mut rng);
        let scale = rebuilt.crba(&q).amax();
        assert!(err(scaled.crba(&q) - rebuilt.crba(&q)) < 1e-14 * scale);
        assert!(err(scaled.crba(&q) - chain.crba(&q)) > 1e-6 * scale);
        assert!(err(scaled.rnea(&q, &qd, &qd) - rebuilt.rnea(&q, &qd, &qd)) < 1e-12 * scale);
    }
}

/// The paper's SCARA as a chain of two z-axis revolute joints with point masses (m1 at l1/2 and
/// m2 at l1 on body 1; m3 at l2/2 and m4 at l2 on body 2) and a small, irrelevant inertia about
/// the in-plane axes, so that the rotational inertia is positive definite.
pub fn scara_chain(p: ScaraParams) -> Chain<2> {
    let body = |ma: f64, xa: f64, mb: f64, xb: f64| {
        let m = ma + mb;
        let xc = (ma * xa + mb * xb) / m;
        let izz = ma * (xa - xc).powi(2) + mb * (xb - xc).powi(2);
        (
            m,
            Vector3::new(xc, 0.0, 0.0),
            Matrix3::from_diagonal(&Vector3::new(1e-3, 1e-3 + izz, izz)),
        )
    };
    let (m1, c1, i1) = body(p.m1, p.l1 / 2.0, p.m2, p.l1);
    let (m2, c2, i2) = body(p.m3, p.l2 / 2.0, p.m4, p.l2);
    let z = Vector3::z_axis();
    Chain::new(
        [
            Link {
                kind: JointKind::Revolute,
                origin: Isometry3::identity(),
                axis: z,
                mass: m1,
                com: c1,
                inertia: i1,
            },
            Link {
                kind: JointKind::Revolute,
                origin: Isometry3::translation(p.l1, 0.0, 0.0),
                axis: z,
                mass: m2,
                com: c2,
                inertia: i2,
            },
        ],
        Vector3::new(0.0, 0.0, -9.81),
    )
    .unwrap()
}

#[test]
fn scara_chain_equals_the_closed_form() {
    let chain = scara_chain(ScaraParams::PAPER);
    let closed = Scara::paper();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..200 {
        let (q, qd) = random_state::<2>(&mut rng);
        assert!(err(chain.mass_matrix(&q) - closed.mass_matrix(&q)) < 1e-12);
        assert!(err(chain.coriolis_matrix(&q, &qd) - closed.coriolis_matrix(&q, &qd)) < 1e-12);
        assert!(err(chain.mass_matrix_dot(&q, &qd) - closed.mass_matrix_dot(&q, &qd)) < 1e-12);
        assert!(err(chain.gravity(&q)) < 1e-12);
        assert!(err(chain.h(&q, &qd) - closed.h(&q, &qd)) < 1e-12);
    }
}

#[test]
fn bad_links_are_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let good = random_link(&mut rng);
    let g = Vector3::new(0.0, 0.0, -9.81);
    use usde_core::model::ChainError;
    assert_eq!(
        Chain::new([good, Link { mass: -1.0, ..good }], g).unwrap_err(),
        ChainError::Mass { index: 1 }
    );
    // A massless link that keeps a rotational inertia (the classic Puma 560 link 1) is fine, and
    // so is a flat (semidefinite) inertia; a last body with nothing to move is not.
    Chain::new([Link { mass: 0.0, ..good }, good], g).unwrap();
    let rod = Link {
        inertia: Matrix3::from_diagonal(&Vector3::new(0.2, 0.2, 0.0)),
        ..good
    };
    Chain::new([good, rod], g).unwrap();
    let nothing = Link {
        mass: 0.0,
        inertia: Matrix3::zeros(),
        ..good
    };
    assert_eq!(
        Chain::new([good, nothing], g).unwrap_err(),
        ChainError::Singular { index: 1 }
    );
    // A first body with nothing in it is fine: its joint still moves the second.
    Chain::new([nothing, good], g).unwrap();
    let bad = Link {
        inertia: Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)),
        ..good
    };
    assert_eq!(
        Chain::new([bad], g).unwrap_err(),
        ChainError::Inertia { index: 0 }
    );
    let nan = Link {
        com: Vector3::new(f64::NAN, 0.0, 0.0),
        ..good
    };
    assert_eq!(
        Chain::new([nan], g).unwrap_err(),
        ChainError::NotFinite { index: 0 }
    );
    // A gravity that is not finite is no joint's fault.
    let e = Chain::new([good], Vector3::new(0.0, 0.0, f64::NAN)).unwrap_err();
    assert_eq!(e, ChainError::Gravity);
    assert_eq!(e.to_string(), "`gravity` must be 3 finite numbers [m/s^2]");
}

/// `sum_bj Y[:, bj] pi_bj` for a regressor and every body's parameters.
fn apply<const N: usize>(
    y: &[[Vector<N>; BODY_PARAMETERS]; N],
    pi: &[[f64; BODY_PARAMETERS]; N],
) -> Vector<N> {
    let mut out = Vector::<N>::zeros();
    for b in 0..N {
        for j in 0..BODY_PARAMETERS {
            out += y[b][j] * pi[b][j];
        }
    }
    out
}

/// The regressors are the dynamics, linear in the standard parameters (SPEC section 8):
/// `Y_p pi = M q'`, `Y_H pi = G - C^T q'`, `Y pi = RNEA`, and `Y = dY_p/dt + Y_H` along a motion
/// (`p' + H = tau`, no `q''` in `Y_p` or `Y_H`). A body rebuilt from its parameters is the body.
fn check_regressors<const N: usize>(seed: u64) {
    let chain = random_chain::<N>(seed);
    let pi = chain.parameters();
    let rebuilt = chain.with_parameters(&pi).unwrap();
    for (a, b) in chain.links().iter().zip(rebuilt.links()) {
        assert!((a.mass - b.mass).abs() < 1e-14 && (a.com - b.com).amax() < 1e-14);
        assert!(
            (a.inertia - b.inertia).amax() < 1e-13,
            "N = {N}: I_c from I_o"
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 200);
    for _ in 0..5 {
        let (q, qd) = random_state::<N>(&mut rng);
        let qdd = Vector::<N>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
        let y = chain.regressors(&q, &qd, Some(&qdd));
        let scale = chain.crba(&q).amax().max(1.0) * (1.0 + qd.amax()).powi(2);
        let m = chain.crba(&q);
        assert!(
            err(apply(&y.momentum, &pi) - m * qd) < 1e-12 * scale,
            "N = {N}: Y_p"
        );
        let beta = chain.gravity(&q) - chain.coriolis(&q, &qd).transpose() * qd;
        assert!(
            err(apply(&y.bias, &pi) - beta) < 1e-11 * scale,
            "N = {N}: Y_H"
        );
        let tau = chain.rnea(&q, &qd, &qdd);
        assert!(
            err(apply(&y.torque, &pi) - tau) < 1e-11 * scale * 4.0,
            "N = {N}: Y"
        );
        // Without q'', no torque regressor.
        let none = chain.regressors(&q, &qd, None);
        assert!(none.torque.iter().flatten().all(|c| c.amax() == 0.0));
        assert_eq!((none.momentum, none.bias), (y.momentum, y.bias));
        // Column by column: dY_p/dt + Y_H = Y on q(t) = q + q' t + q'' t^2 / 2.
        let h = 1e-5;
        let at =
            |t: f64| chain.regressors(&(q + qd * t + qdd * (0.5 * t * t)), &(qd + qdd * t), None);
        let (after, before) = (at(h), at(-h));
        for b in 0..N {
            for j in 0..BODY_PARAMETERS {
                let rate = (after.momentum[b][j] - before.momentum[b][j]) / (2.0 * h);
                let col = rate + y.bias[b][j];
                assert!(
                    err(col - y.torque[b][j]) < 1e-6 * scale,
                    "N = {N}: column ({b}, {j}): dY_p/dt + Y_H against Y"
                );
            }
        }
        // Beyond its body, a parameter moves no joint.
        for b in 0..N {
            for i in b + 1..N {
                assert!(y.torque[b].iter().all(|c| c[i] == 0.0));
            }
        }
    }
}

#[test]
fn the_regressors_are_linear_in_the_standard_parameters() {
    for seed in 0..8 {
        check_regressors::<1>(seed);
        check_regressors::<2>(seed);
        check_regressors::<3>(seed);
        check_regressors::<6>(seed);
        check_regressors::<7>(seed);
    }
}

/// The run-time arm's body regressors are the chain's, laid out joint by joint in rows of any
/// stride (`row . pi = M q'` and `G - C^T q'`), and its momentum is `M q'`; the SCARA's lumped
/// model has none, and wrong lengths are refused.
fn check_dyn_regressors<const N: usize>(seed: u64) {
    let chain = random_chain::<N>(seed);
    let arm = DynArm::chain(chain.links(), [0.3, -0.2, -9.81]).unwrap();
    let pi = chain.parameters();
    let stride = BODY_PARAMETERS * N + 3;
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 300);
    let (q, qd) = random_state::<N>(&mut rng);
    let (mut yp, mut yh) = (vec![7.0; N * stride], vec![7.0; N * stride]);
    arm.body_regressors(q.as_slice(), qd.as_slice(), stride, &mut yp, &mut yh)
        .unwrap();
    let m = chain.crba(&q);
    let beta = chain.gravity(&q) - chain.coriolis(&q, &qd).transpose() * qd;
    let scale = m.amax().max(1.0) * (1.0 + qd.amax()).powi(2);
    let dot = |y: &[f64], j: usize| -> f64 {
        (0..N)
            .flat_map(|b| (0..BODY_PARAMETERS).map(move |k| (b, k)))
            .map(|(b, k)| y[j * stride + b * BODY_PARAMETERS + k] * pi[b][k])
            .sum()
    };
    let mut momentum = vec![0.0; N];
    arm.momentum(q.as_slice(), qd.as_slice(), &mut momentum)
        .unwrap();
    for j in 0..N {
        let p = (m * qd)[j];
        assert!(
            (dot(&yp, j) - p).abs() < 1e-12 * scale,
            "N = {N}: Y_p row {j}"
        );
        assert!(
            (dot(&yh, j) - beta[j]).abs() < 1e-11 * scale,
            "N = {N}: Y_H row {j}"
        );
        assert!((momentum[j] - p).abs() < 1e-12 * scale, "N = {N}: M q'");
        // The padding past the bodies' columns is left as it was.
        assert!(yp[j * stride + BODY_PARAMETERS * N..(j + 1) * stride]
            .iter()
            .all(|v| *v == 7.0));
    }
    let short = &mut vec![0.0; N * stride - 1];
    assert!(arm
        .body_regressors(q.as_slice(), qd.as_slice(), stride, short, &mut yh)
        .is_err());
    assert!(arm
        .body_regressors(
            q.as_slice(),
            qd.as_slice(),
            BODY_PARAMETERS * N - 1,
            &mut yp,
            &mut yh
        )
        .is_err());
}

#[test]
fn the_run_time_arm_gives_the_chain_s_body_regressors() {
    for seed in 0..4 {
        check_dyn_regressors::<1>(seed);
        check_dyn_regressors::<3>(seed);
        check_dyn_regressors::<7>(seed);
    }
    let (mut yp, mut yh) = ([0.0; 40], [0.0; 40]);
    let e = DynArm::scara()
        .body_regressors(&[0.0; 2], &[0.0; 2], 20, &mut yp, &mut yh)
        .unwrap_err();
    assert!(e.to_string().contains("lumped"), "{e}");
}

#[test]
fn a_rotor_inertia_must_be_finite_and_not_negative() {
    let chain = random_chain::<3>(1);
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        let e = chain.with_armature([0.1, bad, 0.0]).unwrap_err();
        assert_eq!(e, usde_core::model::ChainError::Armature { index: 1 });
        assert!(e.to_string().contains("joint 1: its rotor inertia"), "{e}");
    }
    let with = chain.with_armature([0.1, 0.2, 0.3]).unwrap();
    assert_eq!(with.armature(), &[0.1, 0.2, 0.3]);
    // Kept by what derives a chain, and compared.
    assert_eq!(
        with.with_gravity(Vector3::zeros()).armature(),
        &[0.1, 0.2, 0.3]
    );
    assert_eq!(with.cast::<f32>().unwrap().armature(), &[0.1f32, 0.2, 0.3]);
    assert_ne!(with, chain);
}

fn friction_of<const N: usize>() -> JointFriction<N> {
    JointFriction {
        viscous: core::array::from_fn(|i| 0.3 + 0.1 * i as f64),
        coulomb: core::array::from_fn(|i| 0.8 - 0.05 * i as f64),
        coulomb_velocity: 0.02,
    }
}

/// Known friction `f(q') = f_v q' + f_c tanh(q'/v_c)` is a velocity-dependent torque of the
/// model: the bias, `H`, `beta` and controller (23)'s torque gain exactly it, nothing else does.
fn check_friction<const N: usize>(seed: u64) {
    let rigid = random_chain::<N>(seed)
        .with_armature(core::array::from_fn(|i| 0.02 * i as f64))
        .unwrap();
    let friction = friction_of::<N>();
    let chain = rigid.with_friction(friction).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 7);
    for _ in 0..5 {
        let (q, qd) = random_state::<N>(&mut rng);
        // Written out here, not through `JointFriction::torque`.
        let f = Vector::<N>::from_fn(|i, _| {
            friction.viscous[i] * qd[i] + friction.coulomb[i] * (qd[i] / 0.02).tanh()
        });
        // It opposes the motion: the drive must supply it.
        assert!(f.iter().zip(qd.iter()).all(|(f, v)| f * v >= 0.0));
        let needs = Needs::ALL;
        let (mut a, mut b) = (rigid.data(), chain.data());
        rigid.update(&mut a, &q, &qd, needs);
        chain.update(&mut b, &q, &qd, needs);
        let (a, b) = (a, b);
        let scale = 1.0 + a.terms.bias.amax() + f.amax();
        for (name, rigid, with) in [
            ("h", a.terms.h, b.terms.h),
            ("beta", a.terms.beta, b.terms.beta),
            ("bias", a.terms.bias, b.terms.bias),
        ] {
            assert!(err(with - rigid - f) < 1e-12 * scale, "N = {N}: {name}");
        }
        assert_eq!(a.terms.momentum, b.terms.momentum);
        assert_eq!(a.terms.mass, b.terms.mass);
        assert_eq!(a.terms.mass_dot, b.terms.mass_dot);
        let (v, acc) = random_state::<N>(&mut rng);
        assert!(
            err(chain.passivity_torque(&b, &v, &acc) - rigid.passivity_torque(&a, &v, &acc) - f)
                < 1e-12 * scale
        );
        assert_eq!(
            chain.inertia_torque(&b, &acc, &v),
            rigid.inertia_torque(&a, &acc, &v)
        );
        // The forward-dynamics bias has it; Pinocchio's RNEA does not.
        assert!(err(chain.bias(&q, &qd) - rigid.bias(&q, &qd) - f) < 1e-12 * scale);
        assert!(
            err(chain.mass_and_bias(&q, &qd).1 - rigid.mass_and_bias(&q, &qd).1 - f)
                < 1e-12 * scale
        );
        assert_eq!(chain.rnea(&q, &qd, &acc), rigid.rnea(&q, &qd, &acc));
        assert!(err(chain.friction().torque(&qd) - f) < 1e-14 * scale);
    }
}

#[test]
fn known_friction_adds_to_the_bias_h_beta_and_controller_23_only() {
    for seed in 0..6 {
        check_friction::<1>(seed);
        check_friction::<2>(seed);
        check_friction::<6>(seed);
        check_friction::<7>(seed);
    }
}

#[test]
fn friction_must_be_finite_and_not_negative_and_kept_by_derived_chains() {
    let chain = random_chain::<3>(1);
    for bad in [-1e-3, f64::NAN, f64::INFINITY] {
        for field in 0..2 {
            let mut f = friction_of::<3>();
            [&mut f.viscous, &mut f.coulomb][field][2] = bad;
            let e = chain.with_friction(f).unwrap_err();
            assert_eq!(e, usde_core::model::ChainError::Friction { index: 2 });
            assert!(e.to_string().contains("joint 2: its friction"), "{e}");
        }
    }
    for v_c in [0.0, -0.01, f64::NAN] {
        let f = JointFriction {
            coulomb_velocity: v_c,
            ..friction_of::<3>()
        };
        assert!(chain.with_friction(f).is_err());
    }
    let with = chain.with_friction(friction_of()).unwrap();
    assert_eq!(with.friction(), &friction_of::<3>());
    assert_eq!(
        with.with_gravity(Vector3::zeros()).friction(),
        &friction_of::<3>()
    );
    assert_eq!(
        with.with_last_mass_scaled(1.2).friction(),
        &friction_of::<3>()
    );
    assert_eq!(
        with.with_armature([0.1; 3]).unwrap().friction(),
        &friction_of::<3>()
    );
    assert_eq!(
        with.cast::<f32>().unwrap().friction().coulomb,
        [0.8f32, 0.75, 0.7]
    );
    assert_ne!(with, chain);
    assert!(chain.friction().is_none() && !with.friction().is_none());
}
