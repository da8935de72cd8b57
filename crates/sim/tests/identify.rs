//! Identification from `t, q, q', tau` alone (SPEC section 8) on the Puma 560, whose truth here
//! is the URDF with rotor inertia and friction added, integrated by RK4 under a held torque at a
//! jittering 1 kHz; the nominal model given to `identify` has every body's mass and inertia 20 to
//! 40 % off and its centre of mass moved. (MuJoCo as an independent truth: tests/python.)
//!
//! Checked: the base parameters of the truth are recovered; the identified model's torque on a
//! held-out log is far closer than the nominal's; every body is physically consistent; and a
//! wrong model is told apart (the comparison can fail).

use nalgebra::Vector3;
use usde_core::model::{Chain, Link, RobotModel};
use usde_core::{Matrix, Vector};
use usde_sim::identify::{identify, predict, pseudo_inertia, Model, Options};
use usde_sim::log::Log;
use usde_urdf::UrdfArm;

const N: usize = 6;
const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

fn puma() -> UrdfArm {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/puma560.urdf");
    UrdfArm::from_file(std::path::Path::new(path)).unwrap()
}

/// The truth: the URDF's bodies, with rotor inertia and friction of the size of each joint's
/// inertia.
fn truth(arm: &UrdfArm) -> Model {
    let chain: Chain<N> = arm.chain(G).unwrap();
    let m = chain.mass_matrix(&Vector::zeros());
    Model {
        links: arm.links.clone(),
        armature: (0..N).map(|i| 0.3 * m[(i, i)]).collect(),
        viscous: (0..N).map(|i| 2.0 * m[(i, i)]).collect(),
        coulomb: (0..N).map(|i| 1.5 * m[(i, i)] + 0.01).collect(),
    }
}

/// A body 20 to 40 % off: mass and inertia scaled, centre of mass moved.
fn off(l: &Link, i: usize) -> Link {
    let f = [1.3, 0.7, 1.4, 0.75, 1.2, 0.6][i];
    Link {
        mass: l.mass * f,
        com: l.com * (2.0 - f) + Vector3::new(0.01, -0.01, 0.005),
        inertia: l.inertia * f,
        ..*l
    }
}

/// A log of the truth tracking a five-harmonic Fourier series (as used for identification),
/// period 10 s, by computed torque, the torque held over each jittering interval and the plant
/// integrated by RK4 in 4 sub-steps.
fn run(truth: &Model, seed: u64, seconds: f64) -> Log {
    let chain: Chain<N> = {
        let links: [Link; N] = core::array::from_fn(|i| truth.links[i]);
        Chain::new(links, G).unwrap()
    };
    let w = 2.0 * std::f64::consts::PI / 10.0;
    let coef = |j: usize, l: usize, s: u64| {
        let x = ((j * 7 + l * 13) as u64 * 2654435761 + s * 97) % 1000;
        (x as f64 / 1000.0 - 0.5) * 0.9
    };
    let reference = |t: f64| {
        let (mut q, mut qd, mut qdd) = (
            Vector::<N>::zeros(),
            Vector::<N>::zeros(),
            Vector::<N>::zeros(),
        );
        for j in 0..N {
            for l in 1..=5 {
                let (a, b, lw) = (coef(j, l, seed), coef(j, l + 5, seed), l as f64 * w);
                let (s, c) = (lw * t).sin_cos();
                q[j] += (a * s - b * c) / lw;
                qd[j] += a * c + b * s;
                qdd[j] += lw * (-a * s + b * c);
            }
        }
        (q, qd, qdd)
    };
    let m0 = chain.mass_matrix(&Vector::zeros());
    let friction = |qd: &Vector<N>| {
        Vector::<N>::from_fn(|j, _| {
            truth.viscous[j] * qd[j] + truth.coulomb[j] * (qd[j] / 0.01).tanh()
        })
    };
    let accel = |q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>| {
        let mut m = chain.mass_matrix(q);
        for j in 0..N {
            m[(j, j)] += truth.armature[j];
        }
        let bias = chain.rnea(q, qd, &Vector::zeros()) + friction(qd);
        m.cholesky().unwrap().solve(&(tau - bias))
    };
    let (mut q, mut qd) = (reference(0.0).0, reference(0.0).1);
    let mut t = 0.0;
    let mut log = Log {
        t: Vec::new(),
        q: vec![Vec::new(); N],
        qd: Some(vec![Vec::new(); N]),
        tau: vec![Vec::new(); N],
        lines: Vec::new(),
        row: "line",
    };
    let mut i = 0;
    while t < seconds {
        let (qr, qdr, qddr) = reference(t);
        let mut ff = chain.rnea(&qr, &qdr, &qddr) + friction(&qdr);
        for j in 0..N {
            ff[j] += truth.armature[j] * qddr[j];
        }
        let kp = Matrix::<N>::from_diagonal(&(m0.diagonal() * 400.0));
        let kd = Matrix::<N>::from_diagonal(&(m0.diagonal() * 40.0));
        let tau = ff + kp * (qr - q) + kd * (qdr - qd);
        log.t.push(t);
        log.lines.push(i + 2);
        for j in 0..N {
            log.q[j].push(q[j]);
            log.qd.as_mut().unwrap()[j].push(qd[j]);
            log.tau[j].push(tau[j]);
        }
        // A jittering period: 1 ms +- 0.3 ms.
        let h = 1e-3 * (1.0 + 0.3 * ((i as f64) * 1.7).sin());
        let sub = h / 4.0;
        for _ in 0..4 {
            let k1 = (qd, accel(&q, &qd, &tau));
            let k2 = (
                qd + k1.1 * (sub / 2.0),
                accel(&(q + k1.0 * (sub / 2.0)), &(qd + k1.1 * (sub / 2.0)), &tau),
            );
            let k3 = (
                qd + k2.1 * (sub / 2.0),
                accel(&(q + k2.0 * (sub / 2.0)), &(qd + k2.1 * (sub / 2.0)), &tau),
            );
            let k4 = (
                qd + k3.1 * sub,
                accel(&(q + k3.0 * sub), &(qd + k3.1 * sub), &tau),
            );
            q += (k1.0 + k2.0 * 2.0 + k3.0 * 2.0 + k4.0) * (sub / 6.0);
            qd += (k1.1 + k2.1 * 2.0 + k3.1 * 2.0 + k4.1) * (sub / 6.0);
        }
        t += h;
        i += 1;
    }
    log
}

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
    let training = run(&truth, 1, 40.0);
    let held_out = run(&truth, 2, 20.0);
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
    for j in 0..N {
        assert!(
            e_id[j] < 0.05 * e_nom[j],
            "joint {j}: identified {} vs nominal {}",
            e_id[j],
            e_nom[j]
        );
    }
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
