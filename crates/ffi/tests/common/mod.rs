//! What the C ABI tests share.

#![allow(dead_code)] // each test file uses some of these

use std::ptr::{null, null_mut};

use usde_ffi::{
    usde_arm, usde_arm_new_urdf, usde_arm_point, usde_controller, usde_controller_config,
    usde_controller_new, usde_controller_step, usde_last_error, usde_point, usde_result,
    usde_signal, usde_status, usde_status_code,
};

/// The thread's last error message, read as C reads it (its length first, then the text).
pub fn last_error() -> String {
    let n = unsafe { usde_last_error(null_mut(), 0) };
    let mut buf = vec![0 as std::ffi::c_char; n + 1];
    unsafe { usde_last_error(buf.as_mut_ptr(), buf.len()) };
    unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

/// A status before any tick.
pub fn no_status() -> usde_status {
    usde_status {
        code: usde_status_code::Ok,
        signal: usde_signal::None,
        joint: 0,
        value: 0.0,
        limit: 0.0,
    }
}

/// One `usde_controller_step` at `dt` = 1 ms from slices, NULL where `None`: the measured
/// `[q, qd, tau_applied]`, the reference `[q_d, qd_d, qdd_d]`, the torque out and the status.
pub fn step(
    ctl: *mut usde_controller,
    [q, qd, applied]: [Option<&[f64]>; 3],
    [q_d, qd_d, qdd_d]: [Option<&[f64]>; 3],
    tau: &mut [f64],
    status: Option<&mut usde_status>,
) -> usde_result {
    let at = |s: Option<&[f64]>| s.map_or(null(), |s| s.as_ptr());
    let status = status.map_or(null_mut(), |s| s as *mut usde_status);
    // SAFETY: every pointer is NULL or a live slice; `ctl` is the caller's live controller.
    unsafe {
        usde_controller_step(
            ctl,
            at(q),
            at(qd),
            1e-3,
            at(applied),
            at(q_d),
            at(qd_d),
            at(qdd_d),
            tau.as_mut_ptr(),
            status,
        )
    }
}

/// `usde_controller_new` of `cfg` on `arm`, asserted to return `expect`; the controller (NULL
/// when refused).
pub fn built(
    arm: *const usde_arm,
    cfg: &usde_controller_config,
    expect: usde_result,
) -> *mut usde_controller {
    let mut ctl = null_mut();
    // SAFETY: `arm` is the caller's live arm, `cfg` a live config.
    let r = unsafe { usde_controller_new(arm, cfg, &mut ctl) };
    assert_eq!(r, expect, "{}", last_error());
    ctl
}

/// The Panda-like arm of models/, opened over the C ABI.
pub fn panda() -> *mut usde_arm {
    let path = std::ffi::CString::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/panda-like.urdf"
    ))
    .unwrap();
    let mut arm = null_mut();
    assert_eq!(
        unsafe { usde_arm_new_urdf(path.as_ptr(), null(), null(), &mut arm) },
        usde_result::Ok
    );
    arm
}

/// The point `offset` (NULL: the origin) of the arm's tip, resolved over the C ABI.
pub fn tip(arm: *const usde_arm, offset: Option<[f64; 3]>) -> usde_point {
    let mut at = std::mem::MaybeUninit::<usde_point>::uninit();
    let offset = offset.as_ref().map_or(null(), |o| o.as_ptr());
    // SAFETY: `arm` is the caller's live arm; `at` is writable.
    assert_eq!(
        unsafe { usde_arm_point(arm, null(), offset, at.as_mut_ptr()) },
        usde_result::Ok
    );
    // SAFETY: written on success.
    unsafe { at.assume_init() }
}

/// The Panda-like arm of models/ on the Rust side, for comparisons.
pub fn rust_panda() -> usde_core::dynamic::DynArm {
    let path = std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/panda-like.urdf"
    ));
    usde_urdf::UrdfArm::from_file_with(path, &Default::default())
        .unwrap()
        .dyn_arm(nalgebra::Vector3::new(0.0, 0.0, -9.81))
        .unwrap()
}

/// A C point as the Rust side's.
pub fn rust_point(at: &usde_point) -> usde_core::dynamic::Point {
    usde_core::dynamic::Point {
        body: at.body,
        offset: at.offset,
        axes: at.axes,
    }
}
