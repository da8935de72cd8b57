//! Whole simulated runs: paper-sim (20 s continuous, RK4 at 1e-4 s: 200 000 steps) with the
//! USDE, and paper-exp-sine (10 s sampled at 800 Hz, 10 plant sub-steps) with the USDE.
//!
//! `cargo bench -p usde-sim --bench run`

use criterion::{criterion_group, criterion_main, Criterion};
use usde_sim::{Kind, Scenario};

fn runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("run");
    group.sample_size(10);
    for (name, text) in [
        (
            "paper-sim",
            include_str!("../../../scenarios/paper-sim.toml"),
        ),
        (
            "paper-exp-sine",
            include_str!("../../../scenarios/paper-exp-sine.toml"),
        ),
    ] {
        let s = Scenario::from_toml(name, text).unwrap();
        group.bench_function(format!("{name}/usde"), |b| {
            b.iter(|| s.run(Kind::Usde, &|_| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, runs);
criterion_main!(benches);
