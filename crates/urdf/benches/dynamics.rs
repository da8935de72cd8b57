//! Rigid-body dynamics of the shipped URDF arms (Puma 560, 6 joints; Panda-like, 7 joints):
//! `M` (CRBA), `C` (Christoffel), `g`, RNEA, and one tick of USDE + controller (15) and of
//! MUDE + controller (23) (one dynamics pass each).
//! The same calls in Pinocchio: `bench/pinocchio/run.sh` (see BENCHMARKS.md).
//!
//! `cargo bench -p usde-urdf --bench dynamics`

use std::path::PathBuf;

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use usde_core::prelude::*;
use usde_urdf::UrdfArm;

fn bench_arm<const N: usize>(c: &mut Criterion, name: &str, file: &str) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../models")
        .join(file);
    let chain = UrdfArm::from_file(&path)
        .unwrap()
        .chain::<N>(Vector3::new(0.0, 0.0, -9.81))
        .unwrap();
    // The same fixed states as the Pinocchio bench: q_i = 0.1 i, q'_i = 0.2 - 0.05 i, q''_i = 0.3.
    let q = Vector::<N>::from_fn(|i, _| 0.1 * (i + 1) as f64);
    let qd = Vector::<N>::from_fn(|i, _| 0.2 - 0.05 * (i + 1) as f64);
    let qdd = Vector::<N>::repeat(0.3);
    c.bench_function(&format!("{name}/M (crba)"), |b| {
        b.iter(|| chain.crba(black_box(&q)))
    });
    c.bench_function(&format!("{name}/C (coriolis)"), |b| {
        b.iter(|| chain.coriolis(black_box(&q), black_box(&qd)))
    });
    c.bench_function(&format!("{name}/g (gravity)"), |b| {
        b.iter(|| chain.gravity_torque(black_box(&q)))
    });
    c.bench_function(&format!("{name}/rnea"), |b| {
        b.iter(|| chain.rnea(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    let (k, eta) = (Matrix::<N>::identity() * 5.0, Matrix::<N>::identity());
    let r = Reference::hold(Vector::<N>::repeat(0.5));
    let input = Input::new(q, qd, 1.25e-3);
    let usde = SampledLoop::new(
        Usde::new(0.02).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
        1.25e-3,
    )
    .unwrap();
    let mut state = usde.init_state(&chain);
    c.bench_function(&format!("{name}/usde+(15) step"), |b| {
        b.iter(|| usde.step(&chain, &mut state, black_box(&input), &r))
    });
    let mude = SampledLoop::new(
        Mude::new(0.02).unwrap(),
        MudeControl::new(k, eta).unwrap(),
        1.25e-3,
    )
    .unwrap();
    let mut state = mude.init_state(&chain);
    c.bench_function(&format!("{name}/mude+(23) step"), |b| {
        b.iter(|| mude.step(&chain, &mut state, black_box(&input), &r))
    });
    // The tool wrench per tick: the point's Jacobian, then the damped least squares (a 6 x 6
    // symmetric eigenproblem), along a 1 kHz motion (the poses of 2 s, cycled) so that a warm
    // start meets the change of one sample, as in a loop.
    let tool = Vector3::new(0.0, 0.0, 0.1);
    let tau = Vector::<N>::from_fn(|i, _| 0.3 - 0.1 * i as f64);
    let damping = usde_core::wrench::Damping::default();
    let tare = nalgebra::Vector6::zeros();
    let poses: Vec<Vector<N>> = (0..2000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            Vector::<N>::from_fn(|i, _| {
                0.1 * (i + 1) as f64 + 0.3 * (std::f64::consts::PI * t).sin()
            })
        })
        .collect();
    c.bench_function(&format!("{name}/point jacobian"), |b| {
        b.iter(|| chain.point_jacobian(black_box(&q), N - 1, &tool))
    });
    let world = usde_core::wrench::Frame::World;
    let mut k = 0;
    c.bench_function(
        &format!("{name}/wrench, cold start (jacobian + damped least squares)"),
        |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let jac = chain.point_jacobian(black_box(&poses[k]), N - 1, &tool);
                usde_core::wrench::Wrench::of(&jac, black_box(&tau), &damping, world, &tare)
            })
        },
    );
    let mut warm = usde_core::wrench::WarmStart::default();
    c.bench_function(
        &format!("{name}/wrench, warm start (jacobian + damped least squares)"),
        |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let jac = chain.point_jacobian(black_box(&poses[k]), N - 1, &tool);
                usde_core::wrench::Wrench::tracked(
                    &jac,
                    black_box(&tau),
                    &damping,
                    world,
                    &tare,
                    &mut warm,
                )
            })
        },
    );
}

/// A run-time controller's tick (the GMO with controller (23)) without and with its wrench
/// sensor, and hand guiding's step, along a 1 kHz motion.
fn bench_runtime(c: &mut Criterion) {
    use usde_core::compose::Kind;
    use usde_core::dynamic::{Config, DynController, DynGuide, DynWrench};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/panda-like.urdf");
    let urdf = UrdfArm::from_file(&path).unwrap();
    let arm = urdf.dyn_arm(Vector3::new(0.0, 0.0, -9.81)).unwrap();
    let tool = urdf.point_at(Some("flange"), [0.0, 0.0, 0.1]).unwrap();
    let poses: Vec<[f64; 7]> = (0..2000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            std::array::from_fn(|i| 0.1 * (i + 1) as f64 + 0.3 * (std::f64::consts::PI * t).sin())
        })
        .collect();
    let (zeros, mut tau) = ([0.0; 7], [0.0; 7]);
    for with_wrench in [false, true] {
        let mut ctl = DynController::new(&arm, &Config::new(Kind::Gmo, 7, 1e-3)).unwrap();
        if with_wrench {
            let sensor = DynWrench::new(
                &arm,
                tool,
                Default::default(),
                usde_core::wrench::Frame::World,
            )
            .unwrap();
            ctl.set_wrench(Some(sensor)).unwrap();
        }
        let name = if with_wrench {
            "panda/gmo tick + wrench (DynController)"
        } else {
            "panda/gmo tick (DynController)"
        };
        let mut k = 0;
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                let q = &poses[k];
                ctl.step(
                    black_box(q),
                    &zeros,
                    1e-3,
                    None,
                    q,
                    &zeros,
                    &zeros,
                    &mut tau,
                )
            })
        });
    }
    let mut sensor = DynWrench::new(
        &arm,
        tool,
        Default::default(),
        usde_core::wrench::Frame::World,
    )
    .unwrap();
    let residual = [0.3, -0.2, 0.1, 0.4, -0.05, 0.02, 0.01];
    let mut k = 0;
    c.bench_function("panda/wrench sensor step (DynWrench)", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            sensor
                .step(black_box(&poses[k]), &residual)
                .map(|w| w.force[0])
        })
    });
    let mut guide = DynGuide::new(&arm, tool, Default::default(), &poses[0]).unwrap();
    let mut k = 0;
    c.bench_function("panda/hand guiding step (DynGuide)", |b| {
        b.iter(|| {
            k += 1;
            let f = 10.0 * (k as f64 * 1e-3).sin();
            guide.step(black_box(&[f, 0.5 * f, -f, 0.0, 0.0, 0.0]), 1e-3)
        })
    });
}

fn arms(c: &mut Criterion) {
    bench_arm::<6>(c, "puma560", "puma560.urdf");
    bench_arm::<7>(c, "panda", "panda-like.urdf");
    bench_runtime(c);
}

criterion_group!(benches, arms);
criterion_main!(benches);
