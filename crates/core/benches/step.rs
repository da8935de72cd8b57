//! One sample of each estimator + controller pair on the paper's SCARA (`SampledLoop::step`,
//! 800 Hz coefficients): the cost of dropping usde into a real-time loop.
//!
//! `cargo bench -p usde-core --bench step`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use usde_core::prelude::*;

fn bench_pair<E: Estimator<2>, C: Controller<2>>(c: &mut Criterion, name: &str, e: E, ctrl: C) {
    let arm = Scara::paper();
    let lp = SampledLoop::new(e, ctrl, 1.25e-3).unwrap();
    let y0 = Measurement::new(Vector::zeros(), Vector::zeros());
    let mut state = lp.init_state(&arm, &y0);
    // Measurements precomputed, so that only the step is timed.
    let ys: Vec<Measurement<2>> = (0..1024)
        .map(|i| {
            let t = i as f64 * 1.25e-3;
            Measurement::new(
                Vector::<2>::new(t.sin(), 0.5 * t.cos()),
                Vector::<2>::new(t.cos(), -0.5 * t.sin()),
            )
        })
        .collect();
    let r = Reference::hold(Vector::<2>::new(1.0, 1.0));
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(lp.step(&arm, &mut state, black_box(&ys[i]), &r))
        })
    });
}

fn pairs(c: &mut Criterion) {
    let k = Matrix::<2>::identity() * 5.0;
    let eta = Matrix::<2>::identity();
    let mc = MudeControl::new(k, eta).unwrap();
    bench_pair(
        c,
        "step/usde+(15)",
        Usde::new(0.01).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
    );
    bench_pair(c, "step/mude+(23)", Mude::new(0.01).unwrap(), mc);
    bench_pair(c, "step/ndo+(23)", Ndo::new(50.0).unwrap(), mc);
    bench_pair(
        c,
        "step/ndo-euler+(23)",
        Ndo::new(50.0).unwrap().with_scheme(NdoScheme::ForwardEuler),
        mc,
    );
    bench_pair(
        c,
        "step/gmo+(23)",
        Gmo::<2>::with_filter_constant(0.01).unwrap(),
        mc,
    );
    bench_pair(c, "step/pd", NoEstimator, mc);
}

criterion_group!(benches, pairs);
criterion_main!(benches);
