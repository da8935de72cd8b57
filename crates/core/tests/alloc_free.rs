//! The per-sample step of every estimator and controller allocates nothing: a counting global
//! allocator (this test binary's own) sees zero allocations across thousands of ticks of each of
//! the five estimator + controller pairs, sampled and continuous.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use usde_core::prelude::*;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn measurement(n: usize) -> (Measurement<2>, Reference<2>) {
    let t = n as f64 * 1e-3;
    (
        Measurement::new(
            Vector::<2>::new(t.sin(), 0.5 * t.cos()),
            Vector::<2>::new(t.cos(), -0.5 * t.sin()),
        ),
        Reference {
            q: Vector::<2>::new(t.sin(), t.sin()),
            qd: Vector::<2>::new(t.cos(), t.cos()),
            qdd: Vector::<2>::new(-t.sin(), -t.sin()),
        },
    )
}

/// Allocations made by `f`.
fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn check<E: Estimator<2>, C: Controller<2>>(name: &str, e: E, c: C) {
    let arm = Scara::paper();
    let sampled = SampledLoop::new(e.clone(), c.clone(), 1.25e-3).unwrap();
    let continuous = ContinuousLoop::new(e, c);
    let (y0, _) = measurement(0);
    let mut state = sampled.init_state(&arm, &y0);
    let mut cstate = continuous.init_state(&arm, &y0);
    let mut sink = 0.0;
    let n = count(|| {
        for i in 0..5000 {
            let (y, r) = measurement(i);
            let out = sampled.step(&arm, &mut state, &y, &r);
            let cout = continuous.output(&arm, &cstate, &y, &r);
            let rate = continuous.derivative(&arm, &cstate, &y, &cout.tau);
            cstate = cstate.add_scaled(1e-4, &rate);
            sink += out.tau[0] + cout.estimate[1];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "{name}: {n} allocations in 5000 ticks");
}

#[test]
fn every_pair_steps_without_allocating() {
    let k = Matrix::<2>::identity() * 5.0;
    let eta = Matrix::<2>::identity();
    let mude_control = MudeControl::new(k, eta).unwrap();
    check("pd", NoEstimator, mude_control);
    check("ndo (exponential)", Ndo::new(50.0).unwrap(), mude_control);
    check(
        "ndo (forward Euler)",
        Ndo::new(50.0).unwrap().with_scheme(NdoScheme::ForwardEuler),
        mude_control,
    );
    check(
        "usde",
        Usde::new(0.01).unwrap(),
        UsdeControl::new(k, eta).unwrap(),
    );
    check("mude", Mude::new(0.01).unwrap(), mude_control);
    check(
        "gmo",
        Gmo::<2>::with_filter_constant(0.01).unwrap(),
        mude_control,
    );
    // The counter works: a Vec allocates.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
}
