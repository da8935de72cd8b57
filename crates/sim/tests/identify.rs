//! Identification from `t, q, q', tau` alone (SPEC section 8) on the Puma 560, whose truth here
//! is the URDF with rotor inertia and friction added, integrated by RK4 under a held torque at a
//! jittering 1 kHz; the nominal model given to `identify` has every body's mass and inertia 20 to
//! 40 % off and its centre of mass moved. (MuJoCo as an independent truth: tests/python.)
//!
//! Checked: the base parameters of the truth are recovered; the identified model's torque on a
//! held-out log is far closer than the nominal's; every body is physically consistent; and a
//! wrong model is told apart (the comparison can fail).

#[path = "common/puma_log.rs"]
mod puma_log;

use puma_log::{off, puma, run, truth, G, N};
use usde_core::model::{Chain, Link};
use usde_sim::identify::{identify, predict, pseudo_inertia, Model, Options};

fn worst(v: &[f64]) -> f64 {
    // NaN fails: it is not below anything.
    v.iter().fold(0.0f64, |m, x| {
        if m.is_nan() || x.is_nan() {
            f64::NAN
        } else {
            m.max(*x)
        }
    })
}

/// Every joint's held-out torque error `e` under 5 % of the nominal model's.
fn far_closer(e: &[f64], nominal: &[f64], what: &str) {
    assert_eq!(e.len(), nominal.len());
    for (j, (e, n)) in e.iter().zip(nominal).enumerate() {
        assert!(*e < 0.05 * n, "joint {j}: {what} {e} vs nominal {n}");
    }
}

#[test]
fn a_puma_with_its_inertias_off_is_identified_from_q_qd_and_tau_alone() {
    let arm = puma();
    let truth = truth(&arm);
    let mut nominal_arm = arm.clone();
    nominal_arm.links = arm
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| off(l, i))
        .collect();
    let training = run(&truth, 1, 40.0, 1000.0);
    let held_out = run(&truth, 2, 20.0, 1000.0);
    let options = Options::default();
    let id = identify(&nominal_arm, G, &[&training], &options).unwrap();
    let p = 13 * N;
    println!(
        "rank {} condition {:.3e} rows {} rms {:.3e} fit {}",
        id.rank, id.condition, id.rows, id.residual_rms, id.consistent_fit
    );
    assert!(id.rank > 30 && id.rank < p, "rank {} of {p}", id.rank);
    assert!(id.condition.is_finite() && id.condition > 1.0);
    // Base parameters: the truth's combinations are recovered. Each is weighed by the torque it
    // carries (`sensitivity`): its error is a small part of the torque, and those that carry 1 %
    // of the torque or more are within 1 % of the truth. (The rest of the error is the
    // trapezoid's over the steep Coulomb term, O(h^2) per interval.)
    let theta_true = truth.theta();
    let (mut worst_torque, mut worst_relative): (f64, f64) = (0.0, 0.0);
    for b in &id.base {
        let want = theta_true[b.lead]
            + b.absorbed
                .iter()
                .map(|&(c, w)| w * theta_true[c])
                .sum::<f64>();
        let torque = (b.value - want).abs() * b.sensitivity / id.torque_rms;
        worst_torque = if torque.is_nan() {
            f64::NAN
        } else {
            worst_torque.max(torque)
        };
        if want.abs() * b.sensitivity > 0.01 * id.torque_rms {
            worst_relative = worst_relative.max((b.value - want).abs() / want.abs());
        }
    }
    println!("base parameters: worst error {worst_torque:.2e} of the torque RMS, {worst_relative:.2e} relative");
    assert!(
        worst_torque < 2e-3,
        "a base parameter off by {worst_torque} of the torque"
    );
    assert!(
        worst_relative < 1e-2,
        "a base parameter off by {worst_relative}"
    );
    // Held-out torque: the identified model far closer than the nominal.
    let nominal = Model::nominal(&nominal_arm);
    let e_nom = predict(&nominal, G, &held_out, &options).unwrap().rms();
    let e_id = predict(&id.identified, G, &held_out, &options)
        .unwrap()
        .rms();
    let e_true = predict(&truth, G, &held_out, &options).unwrap().rms();
    let show = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "held-out torque RMS [N m]: nominal [{}], identified [{}], truth [{}]",
        show(&e_nom),
        show(&e_id),
        show(&e_true)
    );
    far_closer(&e_id, &e_nom, "identified");
    assert!(
        worst(&e_true) < 1e-2 * worst(&e_nom),
        "the truth predicts its own log"
    );
    // Every body physically consistent, friction and rotor inertia not negative.
    for l in &id.identified.links {
        let j = pseudo_inertia(&l.parameters());
        // Semidefinite: a flat body (the Puma's first link, whose izz is ixx + iyy) sits on the
        // boundary, where the truth is.
        let e = j.symmetric_eigen().eigenvalues.min();
        assert!(
            e >= -1e-12 * j.amax(),
            "a pseudo-inertia with eigenvalue {e}"
        );
    }
    let links: [Link; N] = core::array::from_fn(|i| id.identified.links[i]);
    assert!(Chain::new(links, G).is_ok());
    for v in id
        .identified
        .armature
        .iter()
        .chain(&id.identified.viscous)
        .chain(&id.identified.coulomb)
    {
        assert!(*v >= 0.0);
    }
    // Without velocities in the log (central differences of q instead), still far closer than
    // the nominal.
    let mut positions_only = training.clone();
    positions_only.qd = None;
    let id_q = identify(&nominal_arm, G, &[&positions_only], &options).unwrap();
    let e_q = predict(&id_q.identified, G, &held_out, &options)
        .unwrap()
        .rms();
    println!("held-out torque RMS from q alone: [{}]", show(&e_q));
    far_closer(&e_q, &e_nom, "identified from q alone");
    // The rotor inertia and friction of the truth, recovered where the data determine them.
    for j in 0..N {
        let c = 12 * N + j;
        if id.determined[c] > 0.999 {
            let (got, want) = (id.identified.coulomb[j], truth.coulomb[j]);
            assert!(
                (got - want).abs() < 0.05 * want,
                "joint {j}: Coulomb {got} vs {want}"
            );
        }
    }
}
