//! `usde_controller_step` allocates nothing (a counting allocator, per thread), for every
//! estimator, with bad samples and applied-torque reports mixed in; building does allocate.
//! Nor does `usde_detector_step`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ptr::{null, null_mut};

use usde_ffi::*;

mod common;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn the_c_step_allocates_nothing() {
    let arm = common::panda();
    for estimator in usde_core::compose::Kind::ALL.map(|k| k.code()) {
        let mut cfg = std::mem::MaybeUninit::uninit();
        unsafe { usde_controller_config_default(estimator, cfg.as_mut_ptr()) };
        let mut cfg = unsafe { cfg.assume_init() };
        let limits = [80.0; 7];
        cfg.torque_limits = limits.as_ptr();
        let mut ctl = null_mut();
        let built = count(|| {
            assert_eq!(
                unsafe { usde_controller_new(arm, &cfg, &mut ctl) },
                usde_result::Ok
            );
        });
        assert!(built > 0, "the counter counts");
        let (zero, q_d) = ([0.0; 7], [0.3; 7]);
        let mut tau = [0.0; 7];
        let mut status = common::no_status();
        let n = count(|| {
            for i in 0..2000 {
                let t = i as f64 * 1e-3;
                let mut q = [0.1 * t; 7];
                let qd = [0.1; 7];
                if i % 100 == 7 {
                    q[3] = f64::NAN;
                }
                let last = tau; // the torque applied since the last tick
                let applied = (i % 2 == 0).then_some(&last[..]);
                let r = common::step(
                    ctl,
                    [Some(&q), Some(&qd), applied],
                    [Some(&q_d), Some(&zero), Some(&zero)],
                    &mut tau,
                    Some(&mut status),
                );
                assert_eq!(r, usde_result::Ok);
            }
        });
        assert_eq!(n, 0, "{estimator:?}: {n} allocations in 2000 steps");
        unsafe { usde_controller_free(ctl) };
    }
    unsafe { usde_arm_free(arm) };
}

#[test]
fn the_c_detector_step_allocates_nothing() {
    let base = [1.0, 1.5, 0.8];
    let velocity = [0.2, 0.2, 0.1];
    let mut det = null_mut();
    let code = unsafe {
        usde_detector_new(
            3,
            base.as_ptr(),
            velocity.as_ptr(),
            null(),
            3e-3,
            0.6,
            &mut det,
        )
    };
    assert_eq!(code, usde_result::Ok);
    let (mut started, mut ended) = (0, 0);
    let n = count(|| {
        for i in 0..20_000 {
            let t = i as f64 * 1e-3;
            // Contacts come and go on joints 2 and 3, with a NaN once.
            let bump = if (t * 2.0).sin() > 0.8 { 4.0 } else { 0.2 };
            let r = [0.3, bump, if i == 4321 { f64::NAN } else { 0.5 * bump }];
            let qd = [t.cos(), 0.5, -0.2];
            let mut out = std::mem::MaybeUninit::<usde_detection>::uninit();
            let code = unsafe {
                usde_detector_step(det, t, r.as_ptr(), qd.as_ptr(), null(), out.as_mut_ptr())
            };
            assert_eq!(code, usde_result::Ok);
            let out = unsafe { out.assume_init() };
            started += out.started;
            ended += out.ended;
        }
    });
    assert!(started > 3 && ended > 3, "{started} {ended}");
    assert_eq!(n, 0, "usde_detector_step allocated {n} times");
    unsafe { usde_detector_free(det) };
}

#[test]
fn the_c_wrench_allocates_nothing() {
    let arm = common::panda();
    let at = common::tip(arm, None);
    let mut sink = 0.0;
    let n = count(|| {
        for i in 0..5000 {
            let t = i as f64 * 1e-3;
            let q = [t.sin(), 0.3, -0.2, -1.5, 0.1, 1.2, t.cos()];
            let tau = [0.1, -0.2, 0.3 * t, 0.0, 0.05, -0.1, 0.02];
            let mut w = usde_wrench::default();
            let code = unsafe {
                usde_arm_wrench(
                    arm,
                    &at,
                    q.as_ptr(),
                    tau.as_ptr(),
                    usde_frame::Link,
                    null(),
                    &mut w,
                )
            };
            assert_eq!(code, usde_result::Ok);
            sink += w.force[0] + w.singular_values[5];
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "usde_arm_wrench allocated {n} times");

    // A controller's tick with its wrench on, reading it, and hand guiding on it.
    let mut cfg = std::mem::MaybeUninit::uninit();
    unsafe {
        usde_controller_config_default(usde_core::compose::Kind::Gmo.code(), cfg.as_mut_ptr())
    };
    let ctl = common::built(arm, &unsafe { cfg.assume_init() }, usde_result::Ok);
    assert_eq!(
        unsafe { usde_controller_wrench_at(ctl, arm, &at, usde_frame::World) },
        usde_result::Ok
    );
    let q0 = [0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0];
    let mut guide = std::ptr::null_mut();
    assert_eq!(
        unsafe { usde_guide_new(arm, &at, null(), q0.as_ptr(), &mut guide) },
        usde_result::Ok
    );
    let (mut q_d, mut qd_d, mut qdd_d, mut tau) = (q0, [0.0; 7], [0.0; 7], [0.0; 7]);
    let n = count(|| {
        for i in 0..3000 {
            let t = i as f64 * 1e-3;
            let q: [f64; 7] = std::array::from_fn(|j| q0[j] + 0.05 * t.sin());
            let qd = [0.05 * t.cos(); 7];
            let r = common::step(
                ctl,
                [Some(&q), Some(&qd), None],
                [Some(&q_d), Some(&qd_d), Some(&qdd_d)],
                &mut tau,
                None,
            );
            assert_eq!(r, usde_result::Ok);
            let mut w = usde_wrench::default();
            assert_eq!(
                unsafe { usde_controller_wrench(ctl, &mut w) },
                usde_result::Ok
            );
            w.force[0] += 10.0 * t.sin();
            let code = unsafe {
                usde_guide_step(
                    guide,
                    &w,
                    1e-3,
                    q_d.as_mut_ptr(),
                    qd_d.as_mut_ptr(),
                    qdd_d.as_mut_ptr(),
                )
            };
            assert_eq!(code, usde_result::Ok);
        }
    });
    assert_eq!(
        n, 0,
        "a tick with the wrench and hand guiding allocated {n} times"
    );
    unsafe {
        usde_guide_free(guide);
        usde_controller_free(ctl);
        usde_arm_free(arm);
    }
}
