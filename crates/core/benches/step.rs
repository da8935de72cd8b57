//! One tick of each estimator + controller pair on the paper's SCARA (`SampledLoop::step`: the
//! one dynamics pass, the estimator, the controller, the checks and the clamp; 800 Hz period),
//! in `f64` and, for the USDE and the MUDE, in `f32`: the cost of dropping usde into a real-time
//! loop.
//!
//! `cargo bench -p usde-core --bench step`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use usde_core::prelude::*;
use usde_core::Real;

fn bench_pair<T: Real, E: Estimator<2, T>, C: Controller<2, T>>(
    c: &mut Criterion,
    name: &str,
    e: E,
    ctrl: C,
) {
    let arm = Scara::<T>::paper();
    let ts = T::of(1.25e-3);
    let lp = SampledLoop::new(e, ctrl, ts).unwrap();
    let mut state = lp.init_state(&arm);
    // Inputs precomputed, so that only the step is timed.
    let ys: Vec<Input<2, T>> = (0..1024)
        .map(|i| {
            let t = i as f64 * 1.25e-3;
            let v = |a: f64, b: f64| Vector::<2, T>::new(T::of(a), T::of(b));
            Input::new(v(t.sin(), 0.5 * t.cos()), v(t.cos(), -0.5 * t.sin()), ts)
        })
        .collect();
    let r = Reference::hold(Vector::<2, T>::repeat(T::one()));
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
    let k32 = Matrix::<2, f32>::identity() * 5.0;
    let eta32 = Matrix::<2, f32>::identity();
    bench_pair(
        c,
        "step-f32/usde+(15)",
        Usde::new(0.01_f32).unwrap(),
        UsdeControl::new(k32, eta32).unwrap(),
    );
    bench_pair(
        c,
        "step-f32/mude+(23)",
        Mude::new(0.01_f32).unwrap(),
        MudeControl::new(k32, eta32).unwrap(),
    );
}

criterion_group!(benches, pairs);
criterion_main!(benches);
