//! What stepping runs in lockstep gains (issue 21): four paper-exp-sine grid points (k = 0.3,
//! 0.005, 0.05, 0.5, as a sweep of `gains.k` has them), each controller's four runs one after
//! the other (`Scenario::run`) and together (`Scenario::lockstep`, what `usde sweep` does). The
//! two give the same traces to the last bit (checked before timing; `tests/lockstep.rs` checks
//! every column).
//!
//!     cargo bench -p usde-sim --bench lockstep

use criterion::{criterion_group, criterion_main, Criterion};
use usde_sim::{Kind, Scenario};

fn bench(c: &mut Criterion) {
    let text = include_str!("../../../scenarios/paper-exp-sine.toml");
    let points: Vec<Scenario> = ["0.3", "0.005", "0.05", "0.5"]
        .iter()
        .map(|k| {
            let text = text.replacen("\nk = 0.3", &format!("\nk = {k}"), 1);
            Scenario::from_toml("paper-exp-sine", &text).unwrap()
        })
        .collect();
    let refs: Vec<&Scenario> = points.iter().collect();
    let mut group = c.benchmark_group("four paper-exp-sine runs");
    group.sample_size(10);
    for kind in [Kind::Usde, Kind::Ndo] {
        let together = Scenario::lockstep(&refs, kind, &|_| {}).expect("they share ticks");
        for (s, t) in points.iter().zip(&together) {
            let alone = s.run(kind, &|_| {}).unwrap();
            assert_eq!(t.trace.q, alone.trace.q, "the same bits");
        }
        let name = kind.name();
        group.bench_function(format!("{name}/one after the other"), |b| {
            b.iter(|| {
                points
                    .iter()
                    .map(|s| s.run(kind, &|_| {}))
                    .collect::<Vec<_>>()
            })
        });
        group.bench_function(format!("{name}/in lockstep"), |b| {
            b.iter(|| Scenario::lockstep(&refs, kind, &|_| {}))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
