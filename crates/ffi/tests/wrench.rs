//! The tool wrench over the C ABI: a link resolved once into a `usde_point` (its frame's name
//! kept), then per tick the wrench whose joint torque is given; a known wrench at the Panda-like
//! arm's flange read back, in the world's and the link's axes, less a tare; bad arguments named.
//! (No allocation per tick: tests/alloc_free.rs. A held link with its own rotation, UR's
//! `tool0`, against Pinocchio: tests/python/test_wrench.py.)

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use usde_ffi::*;

mod common;
use common::{last_error, panda, rust_panda, rust_point, tip};

#[test]
fn a_known_wrench_is_read_back_in_either_frame_less_its_tare() {
    let arm = panda();
    let link = CString::new("flange").unwrap();
    let offset = [0.0, 0.02, 0.05];
    let mut at = std::mem::MaybeUninit::<usde_point>::uninit();
    assert_eq!(
        unsafe { usde_arm_point(arm, link.as_ptr(), offset.as_ptr(), at.as_mut_ptr()) },
        usde_result::Ok
    );
    let at = unsafe { at.assume_init() };
    assert_eq!(
        unsafe { CStr::from_ptr(at.frame_id.as_ptr()) }
            .to_str()
            .unwrap(),
        "flange"
    );
    assert_eq!(at.body, 6);
    // The joint torque of a known wrench, from the Rust side's Jacobian of the same point.
    let dyn_arm = rust_panda();
    let q = [0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.7];
    let mut j = [0.0; 42];
    let point = rust_point(&at);
    dyn_arm.point_jacobian(&q, &point, &mut j).unwrap();
    let push = [8.0, -5.0, 12.0, 0.3, 0.2, -0.4];
    let tau: Vec<f64> = (0..7)
        .map(|c| (0..6).map(|r| j[r * 7 + c] * push[r]).sum())
        .collect();
    let mut w = usde_wrench::default();
    let code = unsafe {
        usde_arm_wrench(
            arm,
            &at,
            q.as_ptr(),
            tau.as_ptr(),
            usde_frame::World,
            null(),
            &mut w,
        )
    };
    assert_eq!(code, usde_result::Ok, "{}", last_error());
    let got: Vec<f64> = w.force.iter().chain(&w.torque).copied().collect();
    for (g, p) in got.iter().zip(&push) {
        assert!((g - p).abs() < 1e-9, "{got:?}");
    }
    assert!(
        w.damped == 0 && w.singular_values[5] > 0.01,
        "{:?}",
        w.singular_values
    );
    // In the link's axes, less a tare there: the world's wrench rotated, then the tare taken.
    let tare = [1.0, -1.0, 0.5, 0.0, 0.1, 0.0];
    let mut l = usde_wrench::default();
    unsafe {
        usde_arm_wrench(
            arm,
            &at,
            q.as_ptr(),
            tau.as_ptr(),
            usde_frame::Link,
            tare.as_ptr(),
            &mut l,
        )
    };
    let mut plain = usde_wrench::default();
    unsafe {
        usde_arm_wrench(
            arm,
            &at,
            q.as_ptr(),
            tau.as_ptr(),
            usde_frame::Link,
            null(),
            &mut plain,
        )
    };
    for k in 0..3 {
        assert!((plain.force[k] - tare[k] - l.force[k]).abs() < 1e-12);
        assert!((plain.torque[k] - tare[k + 3] - l.torque[k]).abs() < 1e-12);
    }
    let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (norm(plain.force) - norm(w.force)).abs() < 1e-9,
        "a rotation keeps the force's size"
    );
    unsafe { usde_arm_free(arm) };
}

#[test]
fn bad_wrench_arguments_are_named() {
    let arm = panda();
    let mut at = std::mem::MaybeUninit::<usde_point>::uninit();
    let nope = CString::new("nope").unwrap();
    assert_eq!(
        unsafe { usde_arm_point(arm, nope.as_ptr(), null(), at.as_mut_ptr()) },
        usde_result::InvalidArgument
    );
    assert!(
        last_error().contains("`nope` is no link of the arm"),
        "{}",
        last_error()
    );
    let bad = [0.0, f64::NAN, 0.0];
    assert_eq!(
        unsafe { usde_arm_point(arm, null(), bad.as_ptr(), at.as_mut_ptr()) },
        usde_result::InvalidArgument
    );
    assert!(last_error().contains("`offset` must be 3 finite numbers"));
    assert_eq!(
        unsafe { usde_arm_point(arm, null(), null(), at.as_mut_ptr()) },
        usde_result::Ok
    );
    let at = unsafe { at.assume_init() };
    assert_eq!(
        unsafe { CStr::from_ptr(at.frame_id.as_ptr()) }
            .to_str()
            .unwrap(),
        "link_7",
        "the tip by default"
    );
    let mut w = usde_wrench::default();
    let q = [0.1; 7];
    assert_eq!(
        unsafe {
            usde_arm_wrench(
                arm,
                &at,
                q.as_ptr(),
                null(),
                usde_frame::World,
                null(),
                &mut w,
            )
        },
        usde_result::NullPointer
    );
    let nan = [f64::NAN; 7];
    assert_ne!(
        unsafe {
            usde_arm_wrench(
                arm,
                &at,
                q.as_ptr(),
                nan.as_ptr(),
                usde_frame::World,
                null(),
                &mut w,
            )
        },
        usde_result::Ok
    );
    let far = usde_point { body: 9, ..at };
    assert_eq!(
        unsafe {
            usde_arm_wrench(
                arm,
                &far,
                q.as_ptr(),
                q.as_ptr(),
                usde_frame::World,
                null(),
                &mut w,
            )
        },
        usde_result::DimensionMismatch
    );
    let mut scara = null_mut();
    unsafe { usde_arm_new_scara(&mut scara) };
    let mut p = std::mem::MaybeUninit::<usde_point>::uninit();
    assert_eq!(
        unsafe { usde_arm_point(scara, null(), null(), p.as_mut_ptr()) },
        usde_result::InvalidArgument
    );
    assert!(last_error().contains("no geometry"));
    unsafe { usde_arm_free(scara) };
    unsafe { usde_arm_free(arm) };
}

#[test]
fn a_controllers_wrench_is_its_residuals_and_tares_to_zero() {
    let arm = panda();
    let mut cfg = std::mem::MaybeUninit::uninit();
    unsafe {
        usde_controller_config_default(usde_core::compose::Kind::Gmo.code(), cfg.as_mut_ptr())
    };
    let cfg = unsafe { cfg.assume_init() };
    let ctl = common::built(arm, &cfg, usde_result::Ok);
    let at = tip(arm, Some([0.0, 0.0, 0.1]));
    let mut w = usde_wrench::default();
    // Nothing to read or tare before wrench_at, and nothing before a first good tick.
    assert_eq!(
        unsafe { usde_controller_wrench(ctl, &mut w) },
        usde_result::InvalidArgument
    );
    assert!(
        last_error().contains("usde_controller_wrench_at"),
        "{}",
        last_error()
    );
    assert_eq!(
        unsafe { usde_controller_tare_wrench(ctl) },
        usde_result::InvalidArgument
    );
    assert_eq!(
        unsafe { usde_controller_wrench_at(ctl, arm, &at, usde_frame::World) },
        usde_result::Ok
    );
    assert_eq!(
        unsafe { usde_controller_wrench(ctl, &mut w) },
        usde_result::InvalidArgument
    );
    assert!(last_error().contains("good sample"), "{}", last_error());
    let q = [0.1, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0];

    let mut tau = [0.0; 7];
    let mut residual = [0.0; 7];
    for _ in 0..50 {
        let r = common::step(
            ctl,
            [Some(&q), Some(&[0.2; 7]), None],
            [Some(&q), None, None],
            &mut tau,
            None,
        );
        assert_eq!(r, usde_result::Ok);
    }
    assert_eq!(
        unsafe { usde_controller_wrench(ctl, &mut w) },
        usde_result::Ok
    );
    assert_eq!(
        unsafe { usde_controller_residual(ctl, residual.as_mut_ptr()) },
        usde_result::Ok
    );
    let mut plain = usde_wrench::default();
    let code = unsafe {
        usde_arm_wrench(
            arm,
            &at,
            q.as_ptr(),
            residual.as_ptr(),
            usde_frame::World,
            null(),
            &mut plain,
        )
    };
    assert_eq!(code, usde_result::Ok);
    let scale = plain
        .force
        .iter()
        .chain(&plain.torque)
        .fold(1.0f64, |m, x| m.max(x.abs()));
    for k in 0..3 {
        assert!((w.force[k] - plain.force[k]).abs() <= 1e-9 * scale);
        assert!((w.torque[k] - plain.torque[k]).abs() <= 1e-9 * scale);
    }
    assert!(
        plain.force.iter().any(|f| f.abs() > 1e-6),
        "the motion gave no residual"
    );
    // Tared at this tick: the wrench reads zero; the next tick reads the change since.
    assert_eq!(unsafe { usde_controller_tare_wrench(ctl) }, usde_result::Ok);
    assert_eq!(
        unsafe { usde_controller_wrench(ctl, &mut w) },
        usde_result::Ok
    );
    assert_eq!(w.force, [0.0; 3]);
    // A wrench sensor for another arm is refused by its joint count.
    let other = {
        let path = CString::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/puma560.urdf"
        ))
        .unwrap();
        let mut a = null_mut();
        assert_eq!(
            unsafe { usde_arm_new_urdf(path.as_ptr(), null(), null(), &mut a) },
            usde_result::Ok
        );
        a
    };
    let other_tip = tip(other, Some([0.0, 0.0, 0.1]));
    assert_eq!(
        unsafe { usde_controller_wrench_at(ctl, other, &other_tip, usde_frame::World) },
        usde_result::DimensionMismatch
    );
    unsafe {
        usde_controller_free(ctl);
        usde_arm_free(other);
        usde_arm_free(arm);
    }
}

#[test]
fn a_guide_moves_the_reference_under_a_push_and_stops_on_a_nan() {
    let arm = panda();
    let at = tip(arm, Some([0.0, 0.0, 0.1]));
    let q0 = [0.0, 0.3, 0.0, -1.6, 0.0, 1.6, 0.0];
    let mut a = std::mem::MaybeUninit::<usde_admittance>::uninit();
    assert_eq!(
        unsafe { usde_admittance_default(a.as_mut_ptr()) },
        usde_result::Ok
    );
    let mut a = unsafe { a.assume_init() };
    assert_eq!(a.dead_band, [3.0, 0.3]);
    // Refused by name.
    a.mass[0] = -1.0;
    let mut g = null_mut();
    let code = unsafe { usde_guide_new(arm, &at, &a, q0.as_ptr(), &mut g) };
    assert_eq!(code, usde_result::InvalidArgument);
    assert!(last_error().contains("`mass`"), "{}", last_error());
    assert_eq!(
        unsafe { usde_guide_new(arm, &at, null(), q0.as_ptr(), &mut g) },
        usde_result::Ok
    );
    let push = usde_wrench {
        force: [10.0, 0.0, 0.0],
        ..Default::default()
    };
    let (mut q, mut qd, mut qdd) = ([0.0; 7], [0.0; 7], [0.0; 7]);
    for _ in 0..100 {
        let code = unsafe {
            usde_guide_step(
                g,
                &push,
                1e-3,
                q.as_mut_ptr(),
                qd.as_mut_ptr(),
                qdd.as_mut_ptr(),
            )
        };
        assert_eq!(code, usde_result::Ok);
    }
    // The Rust guide on the same pushes gives the same reference.
    let dyn_arm = rust_panda();
    let point = rust_point(&at);
    let mut rust =
        usde_core::dynamic::DynGuide::new(&dyn_arm, point, Default::default(), &q0).unwrap();
    for _ in 0..100 {
        rust.step(&[10.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3).unwrap();
    }
    assert_eq!(rust.reference().0, &q[..]);
    assert!(q.iter().zip(&q0).any(|(a, b)| a != b));
    let nan = usde_wrench {
        force: [f64::NAN, 0.0, 0.0],
        ..Default::default()
    };
    let held = q;
    assert_eq!(
        unsafe { usde_guide_step(g, &nan, 1e-3, q.as_mut_ptr(), qd.as_mut_ptr(), null_mut()) },
        usde_result::Ok
    );
    assert_eq!(q, held);
    assert_eq!(qd, [0.0; 7]);
    assert_eq!(unsafe { usde_guide_hold(g, q0.as_ptr()) }, usde_result::Ok);
    assert_eq!(
        unsafe { usde_guide_step(g, null(), 1e-3, null_mut(), null_mut(), null_mut()) },
        usde_result::NullPointer
    );
    unsafe {
        usde_guide_free(g);
        usde_guide_free(null_mut());
        usde_arm_free(arm);
    }
}
