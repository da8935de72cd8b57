//! A Puma 560 log for identification, shared by the test (crates/sim/tests/identify.rs) and the
//! benchmark (benches/identify.rs): the truth is the URDF with rotor inertia and friction added,
//! tracking a five-harmonic Fourier series by computed torque, the torque held over each
//! jittering interval and the plant integrated by RK4.

use nalgebra::Vector3;
use usde_core::model::{Chain, Link, RobotModel};
use usde_core::{Matrix, Vector};
use usde_sim::identify::Model;
use usde_sim::log::Log;
use usde_urdf::UrdfArm;

pub const N: usize = 6;
pub const G: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

pub fn puma() -> UrdfArm {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/puma560.urdf");
    UrdfArm::from_file(std::path::Path::new(path)).unwrap()
}

/// The truth: the URDF's bodies, with rotor inertia and friction of the size of each joint's
/// inertia.
pub fn truth(arm: &UrdfArm) -> Model {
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
pub fn off(l: &Link, i: usize) -> Link {
    let f = [1.3, 0.7, 1.4, 0.75, 1.2, 0.6][i];
    Link {
        mass: l.mass * f,
        com: l.com * (2.0 - f) + Vector3::new(0.01, -0.01, 0.005),
        inertia: l.inertia * f,
        ..*l
    }
}

/// A log at `rate` [Hz] (jittering by 30 %) of the truth tracking a five-harmonic Fourier series (as used for identification),
/// period 10 s, by computed torque, the torque held over each jittering interval and the plant
/// integrated by RK4 in 4 sub-steps.
pub fn run(truth: &Model, seed: u64, seconds: f64, rate: f64) -> Log {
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
        // A jittering period: +- 30 %.
        let h = (1.0 + 0.3 * ((i as f64) * 1.7).sin()) / rate;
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
