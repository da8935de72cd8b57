//! The collision detector through the C ABI: the same contacts as core's detector on the same
//! samples, NULL and bad parameters refused with messages. (That its step allocates nothing is
//! tests/alloc_free.rs's, with the counting allocator.)

use std::ptr::{null, null_mut};

use usde_core::detect::{Band, Detector};
use usde_core::Vector;
use usde_ffi::*;

mod common;
use common::last_error;

/// Three joints: contacts come and go on joints 2 and 3, with a NaN once.
fn sample(i: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let t = i as f64 * 1e-3;
    let bump = if (t * 2.0).sin() > 0.8 { 4.0 } else { 0.2 };
    let mut r = [0.3 * (5.0 * t).sin(), bump * (3.0 * t).cos(), 0.5 * bump];
    if i == 4321 {
        r[2] = f64::NAN;
    }
    (r, [(t).cos(), 0.5, -0.2], [3.0, -1.0, 0.5])
}

#[test]
fn the_abi_finds_the_contacts_core_finds() {
    let (base, velocity, torque) = ([1.0, 1.5, 0.8], [0.2, 0.2, 0.1], [0.05, 0.0, 0.1]);
    let mut det = null_mut();
    let code = unsafe {
        usde_detector_new(
            3,
            base.as_ptr(),
            velocity.as_ptr(),
            torque.as_ptr(),
            3e-3,
            0.6,
            &mut det,
        )
    };
    assert_eq!(code, usde_result::Ok, "{}", last_error());
    let v = |x: [f64; 3]| Vector::<3>::from(x);
    let core = Detector::new(
        Band {
            base: v(base),
            velocity: v(velocity),
            torque: v(torque),
        },
        3e-3,
        0.6,
    )
    .unwrap();
    let mut state = core.init_state();
    let mut theirs = Vec::new();
    let ticks = 20_000;
    let mut ours = Vec::with_capacity(ticks);
    for i in 0..ticks {
        let (r, qd, tau) = sample(i);
        let mut out = std::mem::MaybeUninit::<usde_detection>::uninit();
        let code = unsafe {
            usde_detector_step(
                det,
                i as f64 * 1e-3,
                r.as_ptr(),
                qd.as_ptr(),
                tau.as_ptr(),
                out.as_mut_ptr(),
            )
        };
        assert_eq!(code, usde_result::Ok);
        let out = unsafe { out.assume_init() };
        if out.ended == 1 {
            ours.push(out.contact);
        }
    }
    for i in 0..ticks {
        let (r, qd, tau) = sample(i);
        theirs.extend(
            core.step(&mut state, i as f64 * 1e-3, &v(r), &v(qd), &v(tau))
                .ended,
        );
    }
    let mut last = std::mem::MaybeUninit::<usde_contact>::uninit();
    let mut ended = 7u32;
    assert_eq!(
        unsafe { usde_detector_finish(det, last.as_mut_ptr(), &mut ended) },
        usde_result::Ok
    );
    if ended == 1 {
        ours.push(unsafe { last.assume_init() });
    }
    theirs.extend(core.finish(&mut state));
    assert!(theirs.len() > 3, "{}", theirs.len());
    assert_eq!(ours.len(), theirs.len());
    for (a, b) in ours.iter().zip(&theirs) {
        assert_eq!(
            (a.onset, a.detected, a.end, a.link as usize),
            (b.onset, b.detected, b.end, b.link)
        );
        for j in 0..3 {
            assert_eq!(a.joints >> j & 1 == 1, b.joints[j]);
            assert!(a.peak[j].to_bits() == b.peak[j].to_bits());
            assert!(a.external[j].to_bits() == b.external[j].to_bits());
        }
        assert!(a.peak[3..].iter().all(|x| *x == 0.0));
    }
    unsafe { usde_detector_free(det) };
    unsafe { usde_detector_free(null_mut()) };
}

#[test]
fn null_pointers_and_bad_parameters_are_refused_with_messages() {
    let base = [1.0, 1.0];
    let mut det = null_mut();
    let new = |base: *const f64, min_duration: f64, release: f64, out: *mut *mut usde_detector| unsafe {
        usde_detector_new(2, base, null(), null(), min_duration, release, out)
    };
    assert_eq!(new(null(), 0.0, 0.5, &mut det), usde_result::NullPointer);
    assert!(last_error().contains("`base` is NULL"));
    assert_eq!(
        new(base.as_ptr(), 0.0, 0.5, null_mut()),
        usde_result::NullPointer
    );
    assert_eq!(
        new(base.as_ptr(), -1.0, 0.5, &mut det),
        usde_result::InvalidArgument
    );
    assert!(last_error().contains("`min_duration`"), "{}", last_error());
    assert_eq!(
        new(base.as_ptr(), 0.0, 0.0, &mut det),
        usde_result::InvalidArgument
    );
    assert!(
        last_error().contains("`release` must be in (0, 1]"),
        "{}",
        last_error()
    );
    let zero = [1.0, 0.0];
    assert_eq!(
        new(zero.as_ptr(), 0.0, 0.5, &mut det),
        usde_result::InvalidArgument
    );
    assert!(last_error().contains("`band.base`"), "{}", last_error());
    let code = unsafe { usde_detector_new(0, base.as_ptr(), null(), null(), 0.0, 0.5, &mut det) };
    assert_eq!(code, usde_result::DimensionMismatch);
    assert_eq!(new(base.as_ptr(), 0.0, 0.5, &mut det), usde_result::Ok);
    let mut out = std::mem::MaybeUninit::<usde_detection>::uninit();
    let step = |r: *const f64, out: *mut usde_detection| unsafe {
        usde_detector_step(det, 0.0, r, null(), null(), out)
    };
    assert_eq!(step(null(), out.as_mut_ptr()), usde_result::NullPointer);
    assert!(last_error().contains("`r` is NULL"));
    assert_eq!(step(base.as_ptr(), null_mut()), usde_result::NullPointer);
    // NULL qd and tau are zeros: a residual of 2 at rest exceeds a base of 1 at once.
    let r = [2.0, 0.0];
    assert_eq!(step(r.as_ptr(), out.as_mut_ptr()), usde_result::Ok);
    let out = unsafe { out.assume_init() };
    assert_eq!((out.in_contact, out.started, out.ended), (1, 1, 0));
    let code =
        unsafe { usde_detector_step(null_mut(), 0.0, r.as_ptr(), null(), null(), null_mut()) };
    assert_eq!(code, usde_result::NullPointer);
    unsafe { usde_detector_free(det) };
}
