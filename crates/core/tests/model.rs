//! The SCARA model of eq. (26) against mechanics and against the paper's own (27).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use usde_core::model::{CoriolisForm, RobotModel, Scara, ScaraParams};
use usde_core::{Matrix, Vector};

mod common;
use common::err;

fn random_states(n: usize) -> Vec<(Vector<2>, Vector<2>, Vector<2>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .map(|_| {
            let mut v = || Vector::<2>::from_fn(|_, _| rng.gen_range(-3.0..3.0));
            (v(), v(), v())
        })
        .collect()
}

fn printed() -> Scara {
    Scara::new(ScaraParams::PAPER, CoriolisForm::Printed).unwrap()
}

/// `dM/dq_i` by central differences.
fn dm_dq(model: &Scara, q: &Vector<2>, i: usize) -> Matrix<2> {
    let h = 1e-6;
    let mut e = Vector::<2>::zeros();
    e[i] = h;
    (model.mass_matrix(&(q + e)) - model.mass_matrix(&(q - e))) / (2.0 * h)
}

#[test]
fn property_1_holds_for_the_christoffel_form() {
    let arm = Scara::paper();
    for (q, qd, x) in random_states(200) {
        let n = arm.mass_matrix_dot(&q, &qd) - 2.0 * arm.coriolis_matrix(&q, &qd);
        assert!(err(n + n.transpose()) < 1e-14, "M' - 2C not skew at {q:?}");
        assert!((x.transpose() * n * x)[0].abs() < 1e-13);
    }
}

#[test]
fn printed_form_gives_the_same_c_qdot_but_is_not_skew() {
    let (a, b) = (Scara::paper(), printed());
    let mut worst = 0.0_f64;
    for (q, qd, _) in random_states(200) {
        let (ca, cb) = (a.coriolis_matrix(&q, &qd), b.coriolis_matrix(&q, &qd));
        assert!(err(ca * qd - cb * qd) < 1e-14);
        let n = b.mass_matrix_dot(&q, &qd) - 2.0 * cb;
        worst = worst.max(err(n + n.transpose()));
    }
    assert!(
        worst > 0.1,
        "the printed C should break Property 1, worst asymmetry {worst}"
    );
}

#[test]
fn christoffel_matrix_equals_the_symbols_of_m() {
    // c_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q'_k, from numerical dM/dq.
    let arm = Scara::paper();
    for (q, qd, _) in random_states(50) {
        let d = [dm_dq(&arm, &q, 0), dm_dq(&arm, &q, 1)];
        let c = Matrix::<2>::from_fn(|i, j| {
            (0..2)
                .map(|k| 0.5 * (d[k][(i, j)] + d[j][(i, k)] - d[i][(j, k)]) * qd[k])
                .sum()
        });
        assert!(err(c - arm.coriolis_matrix(&q, &qd)) < 1e-8);
    }
}

#[test]
fn m_dot_is_the_time_derivative_of_m() {
    let arm = Scara::paper();
    for (q, qd, _) in random_states(50) {
        let h = 1e-6;
        let fd = (arm.mass_matrix(&(q + qd * h)) - arm.mass_matrix(&(q - qd * h))) / (2.0 * h);
        assert!(err(fd - arm.mass_matrix_dot(&q, &qd)) < 1e-8);
    }
}

#[test]
fn m_is_symmetric_positive_definite_and_matches_table_1() {
    let arm = Scara::paper();
    let p = ScaraParams::PAPER;
    // alpha = m1/4 + m2 + m3 + m4 etc. (pitfall 3), written out independently.
    let (alpha, beta, gamma) = (
        3.9 / 4.0 + 5.0 + 2.7 + 1.5,
        2.7 / 4.0 + 1.5,
        2.7 / 2.0 + 1.5,
    );
    for (q, _, _) in random_states(50) {
        let m = arm.mass_matrix(&q);
        let c2 = q[1].cos();
        let m11 = alpha * p.l1 * p.l1 + beta * p.l2 * p.l2 + 2.0 * gamma * p.l1 * p.l2 * c2;
        let m12 = beta * p.l2 * p.l2 + gamma * p.l1 * p.l2 * c2;
        assert!((m[(0, 0)] - m11).abs() < 1e-14 && (m[(0, 1)] - m12).abs() < 1e-14);
        assert_eq!(m[(0, 1)], m[(1, 0)]);
        assert!(m.cholesky().is_some());
    }
}

#[test]
fn f_is_m_qdot_with_the_typo_of_27_corrected() {
    // (27) prints 2 gamma l1 l2 without cos q2 in F's first row (pitfall 1): F = M q' by (2).
    let arm = Scara::paper();
    let g12 = (2.7 / 2.0 + 1.5) * 0.25 * 0.25;
    let (a11, b22) = (
        (3.9 / 4.0 + 5.0 + 2.7 + 1.5) * 0.0625,
        (2.7 / 4.0 + 1.5) * 0.0625,
    );
    let mut typo_differs = false;
    for (q, qd, _) in random_states(50) {
        let f = arm.momentum(&q, &qd);
        assert!(err(f - arm.mass_matrix(&q) * qd) < 1e-15);
        let c2 = q[1].cos();
        let f1 = (a11 + b22 + 2.0 * g12 * c2) * qd[0] + (b22 + g12 * c2) * qd[1];
        assert!((f[0] - f1).abs() < 1e-14);
        let f1_printed = (a11 + b22 + 2.0 * g12) * qd[0] + (b22 + g12 * c2) * qd[1];
        typo_differs |= (f[0] - f1_printed).abs() > 1e-3;
    }
    assert!(typo_differs);
}

#[test]
fn h_equals_27() {
    // H = [0, gamma l1 l2 s2 (q1'^2 + q1' q2')], computed independently of the model code.
    let g12 = (2.7 / 2.0 + 1.5) * 0.25 * 0.25;
    for arm in [Scara::paper(), printed()] {
        for (q, qd, _) in random_states(100) {
            let h = arm.h(&q, &qd);
            let expected =
                Vector::<2>::new(0.0, g12 * q[1].sin() * (qd[0] * qd[0] + qd[0] * qd[1]));
            assert!(err(h - expected) < 1e-14, "{h:?} vs {expected:?}");
        }
    }
}

#[test]
fn gmo_identity_h_equals_minus_ct_qdot_plus_g() {
    // By Property 1, M' = C + C^T, so H = -C^T q' + G: what makes the GMO and the MUDE agree.
    let arm = Scara::paper();
    for (q, qd, _) in random_states(100) {
        let c = arm.coriolis_matrix(&q, &qd);
        assert!(err(arm.mass_matrix_dot(&q, &qd) - c - c.transpose()) < 1e-14);
        assert!(err(arm.h(&q, &qd) - (-c.transpose() * qd + arm.gravity(&q))) < 1e-14);
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let e = Scara::<f64>::new(
        ScaraParams {
            m3: -1.0,
            ..ScaraParams::PAPER
        },
        CoriolisForm::Christoffel,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "`m3` must be positive, got -1");
    let e = Scara::<f64>::new(
        ScaraParams {
            l1: f64::NAN,
            ..ScaraParams::PAPER
        },
        CoriolisForm::Christoffel,
    )
    .unwrap_err();
    assert!(e.to_string().contains("`l1`"));
}

#[test]
fn a_tick_computes_only_what_is_asked() {
    use usde_core::model::Needs;
    let arm = Scara::paper();
    let (q, qd) = (Vector::<2>::new(0.3, 1.1), Vector::<2>::new(-0.7, 0.4));
    let mut data = arm.data();
    arm.update(
        &mut data,
        &q,
        &qd,
        Needs {
            bias: true,
            ..Needs::NONE
        },
    );
    let t = data.terms;
    assert!(err(t.bias - arm.coriolis_matrix(&q, &qd) * qd) < 1e-15);
    assert_eq!(
        (t.h, t.beta, t.momentum),
        (Vector::zeros(), Vector::zeros(), Vector::zeros())
    );
    assert_eq!((t.mass, t.mass_dot), (Matrix::zeros(), Matrix::zeros()));
    arm.update(&mut data, &q, &qd, Needs::ALL);
    let h = (arm.coriolis_matrix(&q, &qd) - arm.mass_matrix_dot(&q, &qd)) * qd;
    assert!(err(data.terms.h - h) < 1e-15 && err(data.terms.beta - h) < 1e-15);
}

#[test]
fn the_scaras_own_mass_and_bias_is_the_one_pass_terms_to_the_bit() {
    use usde_core::model::Needs;
    for model in [Scara::paper(), printed()] {
        for (q, qd, _) in random_states(200) {
            let (m, bias) = model.mass_and_bias(&q, &qd);
            let needs = Needs {
                mass: true,
                bias: true,
                ..Needs::NONE
            };
            let t = model.terms(&q, &qd, needs);
            assert_eq!(m.map(f64::to_bits), t.mass.map(f64::to_bits));
            assert_eq!(bias.map(f64::to_bits), t.bias.map(f64::to_bits));
            // And the matrices' definition: M(q) and C(q, q') q' (G = 0).
            assert!(err(m - model.mass_matrix(&q)) < 1e-14);
            assert!(err(bias - model.coriolis_matrix(&q, &qd) * qd) < 1e-14);
        }
    }
}
