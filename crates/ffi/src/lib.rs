//! The C ABI of usde: the real-time loop of `usde-core` for C and C++.
//!
//! A thin layer over [`usde_core::dynamic`]: it converts pointers to slices, maps errors to
//! [`usde_result`] codes and never lets a panic cross the boundary. The conventions (after
//! rustls-ffi):
//!
//! * Opaque handles with `_new` / `_free` pairs: [`usde_arm`] (the SCARA or a URDF arm),
//!   [`usde_controller`] (one estimator + controller loop, its state, and its copy of the arm)
//!   and [`usde_detector`] (the collision detector on a controller's residual).
//!   `_free` accepts NULL. A controller does not borrow its arm: the arm may be freed first.
//! * Every fallible call returns a [`usde_result`]; `USDE_RESULT_PANIC` means a bug in usde was
//!   caught. After an error, [`usde_last_error`] gives its one-line message (per thread).
//! * Outputs go through caller-provided pointers; arrays have the arm's joint count (`dof`).
//!   A NULL where a value is required is `USDE_RESULT_NULL_POINTER`.
//! * [`usde_controller_step`] allocates nothing and runs in bounded time. A bad sample is not an
//!   error: the call succeeds and `status` says why the sample was rejected.
//! * Handles are not thread-safe: use one controller from one thread at a time (moving it
//!   between threads is fine).

#![allow(non_camel_case_types)]
#![deny(unsafe_op_in_unsafe_fn)]

//!
//! One file per concern, as rustls-ffi keeps them: `errors.rs` (result codes, messages, the panic
//! guard), `status.rs` (a tick's status), `arm.rs`, `controller.rs` and `detector.rs` (one per
//! handle).

mod arm;
mod controller;
mod detector;
mod errors;
mod status;
mod wrench;

use std::ffi::c_char;

pub use arm::*;
pub use controller::*;
pub use detector::*;
pub use errors::*;
pub use status::*;
pub use wrench::*;

/// `n` values at `p`, or `None` for NULL.
///
/// # Safety
/// `p` is NULL or points to `n` readable values.
pub(crate) unsafe fn slice<'a>(p: *const f64, n: usize) -> Option<&'a [f64]> {
    // SAFETY: the caller promises n readable values at a non-NULL p.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`]; a NULL `p` is an error naming `what`.
pub(crate) unsafe fn required<'a>(
    p: *const f64,
    n: usize,
    what: &str,
) -> Result<&'a [f64], Failure> {
    // SAFETY: forwarded.
    unsafe { slice(p, n) }.ok_or_else(|| null(what))
}

/// The crate version, a static NUL-terminated string.
#[no_mangle]
pub extern "C" fn usde_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
