//! The identification's cost (issue 19: a 6-joint, 60 s log at 500 Hz in at most 1 s on one
//! core): the Puma 560 with its inertias off, identified from 30,000 samples (the regressor,
//! its filter, the normal equations, the eigen-decomposition, the base parameters and the
//! consistent fit where the least squares is not physical).
//!
//!     cargo bench -p usde-sim --bench identify

use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/common/puma_log.rs"]
mod puma_log;

use puma_log::{off, puma, run, truth, G};
use usde_sim::identify::{identify, Options};

fn bench(c: &mut Criterion) {
    let arm = puma();
    let truth = truth(&arm);
    let mut nominal = arm.clone();
    nominal.links = arm
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| off(l, i))
        .collect();
    let log = run(&truth, 1, 60.0, 500.0);
    let options = Options::default();
    let mut group = c.benchmark_group("identify");
    group.sample_size(10);
    group.bench_function("puma560 60 s at 500 Hz", |b| {
        b.iter(|| identify(&nominal, G, &[&log], &options).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
