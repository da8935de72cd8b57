//! What stepping several runs in lockstep would gain (issue 21): four paper-exp-sine SCARA plants
//! (friction (28)-(30), the 3.33 Hz disturbance, RK4 at Ts/10 for 8,000 ticks of 800 Hz, each
//! under its own PD torque held over the tick), stepped one after the other, and the same four
//! stepped together with their Cholesky solves struct-of-arrays
//! ([`usde_sim::plant::cholesky_solve_lanes`]). The two give the same bits (checked before
//! timing); only the order of independent work differs.
//!
//!     cargo bench -p usde-sim --bench lockstep

use criterion::{criterion_group, criterion_main, Criterion};
use usde_core::model::{RobotModel, Scara};
use usde_core::Vector;
use usde_sim::disturbance::{Additive, Friction, FrictionSign};
use usde_sim::plant::{cholesky_solve, cholesky_solve_lanes, AdditiveCache, Plant};

const LANES: usize = 4;
const TS: f64 = 1.25e-3;
const SUBSTEPS: usize = 10;
const TICKS: usize = 8000;

type V = Vector<2>;

fn plant() -> Plant<Scara<f64>, 2> {
    Plant {
        model: Scara::paper(),
        friction: Some(Friction {
            ell: 0.1,
            zeta: V::new(0.541, 0.876),
            psi: V::new(0.0676, 0.088),
            sign: FrictionSign::Paper,
        }),
        additive: vec![Additive::Sine {
            amplitude: V::new(0.5, 0.5),
            frequency: 3.33,
        }],
        torque_limits: None,
    }
}

/// The PD torque of lane `k` at a tick (gains differ by lane, as a sweep's `k` would).
fn torque(k: usize, t: f64, q: &V, qd: &V) -> V {
    let gain = 20.0 + 5.0 * k as f64;
    V::from_fn(|i, _| gain * (t.sin() - q[i]) - 2.0 * qd[i])
}

/// `q''` of one plant, as `Plant::acceleration` computes it.
fn accel(p: &Plant<Scara<f64>, 2>, c: &AdditiveCache<2>, t: f64, q: &V, qd: &V, tau: &V) -> V {
    let (m, bias) = p.model.mass_and_bias(q, qd);
    let rhs = (tau + p.disturbance_cached(c, t, qd, tau)) - bias;
    cholesky_solve(&m, &rhs).unwrap_or_else(|| V::repeat(f64::NAN))
}

/// One plant after the other.
fn sequential(p: &Plant<Scara<f64>, 2>) -> [(V, V); LANES] {
    let h = TS / SUBSTEPS as f64;
    std::array::from_fn(|k| {
        let cache = AdditiveCache::new();
        let (mut q, mut qd) = (V::zeros(), V::zeros());
        for n in 0..TICKS {
            let t = n as f64 * TS;
            let tau = torque(k, t, &q, &qd);
            for s in 0..SUBSTEPS {
                let t = t + s as f64 * h;
                let a1 = accel(p, &cache, t, &q, &qd, &tau);
                let (q2, qd2) = (q + qd * (h / 2.0), qd + a1 * (h / 2.0));
                let a2 = accel(p, &cache, t + h / 2.0, &q2, &qd2, &tau);
                let (q3, qd3) = (q + qd2 * (h / 2.0), qd + a2 * (h / 2.0));
                let a3 = accel(p, &cache, t + h / 2.0, &q3, &qd3, &tau);
                let (q4, qd4) = (q + qd3 * h, qd + a3 * h);
                let a4 = accel(p, &cache, t + h, &q4, &qd4, &tau);
                q = q + qd * (h / 6.0) + qd2 * (h / 3.0) + qd3 * (h / 3.0) + qd4 * (h / 6.0);
                qd = qd + a1 * (h / 6.0) + a2 * (h / 3.0) + a3 * (h / 3.0) + a4 * (h / 6.0);
            }
        }
        (q, qd)
    })
}

/// `q''` of every lane at once: each lane's mass matrix and right-hand side, then one solve.
fn accel_lanes(
    p: &Plant<Scara<f64>, 2>,
    c: &[AdditiveCache<2>; LANES],
    t: f64,
    q: &[V; LANES],
    qd: &[V; LANES],
    tau: &[V; LANES],
) -> [V; LANES] {
    let mut m = [usde_core::Matrix::<2>::zeros(); LANES];
    let mut rhs = [V::zeros(); LANES];
    for k in 0..LANES {
        let (mk, bias) = p.model.mass_and_bias(&q[k], &qd[k]);
        m[k] = mk;
        rhs[k] = (tau[k] + p.disturbance_cached(&c[k], t, &qd[k], &tau[k])) - bias;
    }
    cholesky_solve_lanes(&m, &rhs).map(|x| x.unwrap_or_else(|| V::repeat(f64::NAN)))
}

/// The lanes together.
fn lockstep(p: &Plant<Scara<f64>, 2>) -> [(V, V); LANES] {
    let h = TS / SUBSTEPS as f64;
    let caches: [AdditiveCache<2>; LANES] = std::array::from_fn(|_| AdditiveCache::new());
    let (mut q, mut qd) = ([V::zeros(); LANES], [V::zeros(); LANES]);
    let lanes = |f: &dyn Fn(usize) -> V| -> [V; LANES] { std::array::from_fn(f) };
    for n in 0..TICKS {
        let t = n as f64 * TS;
        let tau = lanes(&|k| torque(k, t, &q[k], &qd[k]));
        for s in 0..SUBSTEPS {
            let t = t + s as f64 * h;
            let a1 = accel_lanes(p, &caches, t, &q, &qd, &tau);
            let q2 = lanes(&|k| q[k] + qd[k] * (h / 2.0));
            let qd2 = lanes(&|k| qd[k] + a1[k] * (h / 2.0));
            let a2 = accel_lanes(p, &caches, t + h / 2.0, &q2, &qd2, &tau);
            let q3 = lanes(&|k| q[k] + qd2[k] * (h / 2.0));
            let qd3 = lanes(&|k| qd[k] + a2[k] * (h / 2.0));
            let a3 = accel_lanes(p, &caches, t + h / 2.0, &q3, &qd3, &tau);
            let q4 = lanes(&|k| q[k] + qd3[k] * h);
            let qd4 = lanes(&|k| qd[k] + a3[k] * h);
            let a4 = accel_lanes(p, &caches, t + h, &q4, &qd4, &tau);
            q = lanes(&|k| {
                q[k] + qd[k] * (h / 6.0)
                    + qd2[k] * (h / 3.0)
                    + qd3[k] * (h / 3.0)
                    + qd4[k] * (h / 6.0)
            });
            qd = lanes(&|k| {
                qd[k]
                    + a1[k] * (h / 6.0)
                    + a2[k] * (h / 3.0)
                    + a3[k] * (h / 3.0)
                    + a4[k] * (h / 6.0)
            });
        }
    }
    std::array::from_fn(|k| (q[k], qd[k]))
}

fn bench(c: &mut Criterion) {
    let p = plant();
    let (a, b) = (sequential(&p), lockstep(&p));
    for k in 0..LANES {
        for i in 0..2 {
            assert!(a[k].0[i].is_finite());
            assert_eq!(a[k].0[i].to_bits(), b[k].0[i].to_bits(), "lane {k}");
            assert_eq!(a[k].1[i].to_bits(), b[k].1[i].to_bits(), "lane {k}");
        }
    }
    let mut group = c.benchmark_group("four paper-exp-sine plants, 80,000 RK4 steps each");
    group.sample_size(10);
    group.bench_function("one after the other", |b| b.iter(|| sequential(&p)));
    group.bench_function("in lockstep", |b| b.iter(|| lockstep(&p)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
