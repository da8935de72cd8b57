//! The C ABI of usde: the real-time loop of `usde-core` for C and C++.
//!
//! A thin layer over [`usde_core::dynamic`]: it converts pointers to slices, maps errors to
//! [`usde_result`] codes and never lets a panic cross the boundary. The conventions (after
//! rustls-ffi):
//!
//! * Opaque handles with `_new` / `_free` pairs: [`usde_arm`] (the SCARA or a URDF arm) and
//!   [`usde_controller`] (one estimator + controller loop, its state, and its copy of the arm).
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

use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{OnReject, Signal, Status, Velocity};
use usde_core::dynamic::{Config, DynArm, DynController};
use usde_core::estimator::NdoScheme;

/// The outcome of every fallible call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_result {
    /// Success.
    Ok = 0,
    /// A required pointer was NULL.
    NullPointer = 1,
    /// A parameter was refused (non-positive `k`, NaN, a gain not positive definite, ...).
    InvalidArgument = 2,
    /// An array length did not match the arm's joint count.
    DimensionMismatch = 3,
    /// The URDF could not be read or used.
    Urdf = 4,
    /// A panic inside usde was caught (a bug: please report it).
    Panic = 5,
}

/// What became of a tick (`usde_status.code`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_status_code {
    /// The sample was used.
    Ok = 0,
    /// A NaN or infinite entry of `signal` at `joint`.
    NotFinite = 1,
    /// `|signal[joint]|` beyond its bound.
    OutOfBounds = 2,
    /// `dt` NaN, infinite, zero or negative.
    BadPeriod = 3,
    /// The estimate or the torque came out non-finite (the estimator was rolled back).
    NonFiniteOutput = 4,
}

/// The signal a status is about.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_signal {
    /// No signal (the status is not about one).
    None = 0,
    /// Joint positions `q`.
    Position = 1,
    /// Joint velocities `qd`.
    Velocity = 2,
    /// The applied torque reported by the drive.
    AppliedTorque = 3,
}

/// The status of one tick: on a rejected sample the torque follows the reject policy and the
/// estimator is left untouched.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct usde_status {
    /// What happened.
    pub code: usde_status_code,
    /// Which signal, for `NOT_FINITE` and `OUT_OF_BOUNDS`.
    pub signal: usde_signal,
    /// Which joint (0-based), for `NOT_FINITE` and `OUT_OF_BOUNDS`.
    pub joint: u32,
}

impl From<Status> for usde_status {
    fn from(s: Status) -> Self {
        let sig = |s: Signal| match s {
            Signal::Position => usde_signal::Position,
            Signal::Velocity => usde_signal::Velocity,
            Signal::AppliedTorque => usde_signal::AppliedTorque,
        };
        let (code, signal, joint) = match s {
            Status::Ok => (usde_status_code::Ok, usde_signal::None, 0),
            Status::NotFinite { signal, joint } => {
                (usde_status_code::NotFinite, sig(signal), joint)
            }
            Status::OutOfBounds { signal, joint } => {
                (usde_status_code::OutOfBounds, sig(signal), joint)
            }
            Status::BadPeriod => (usde_status_code::BadPeriod, usde_signal::None, 0),
            Status::NonFiniteOutput => (usde_status_code::NonFiniteOutput, usde_signal::None, 0),
        };
        usde_status {
            code,
            signal,
            joint: joint as u32,
        }
    }
}

/// The torque a rejected tick returns.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_on_reject {
    /// Hold the last command.
    Hold = 0,
    /// Zero torque.
    Zero = 1,
}

/// The NDO's sampled scheme.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_ndo_scheme {
    /// The exact update with `L` frozen over the interval (stable for every period).
    Exponential = 0,
    /// Forward Euler (stable while `h lambda_max(L) < 2`).
    ForwardEuler = 1,
}

/// Everything a controller is built from. Arrays have the arm's joint count; a NULL array
/// takes its default. Fill it with [`usde_controller_config_default`], then change fields. The
/// enumerations are held as integers (`uint32_t`) and checked when the controller is built: a
/// value that is none of the enumeration's is `USDE_RESULT_INVALID_ARGUMENT`, naming the field.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct usde_controller_config {
    /// The estimator and controller: a `usde_estimator` value (`USDE_ESTIMATOR_*`).
    pub estimator: u32,
    /// Filter constant `k` [s] (USDE, MUDE; the GMO's `K_O = I/k`). Default 0.02.
    pub k: f64,
    /// `K1` or `K2`, diagonal (`dof` entries); NULL: 5 on every joint.
    pub gains: *const f64,
    /// `eta`, diagonal (`dof` entries); NULL: 1 on every joint.
    pub eta: *const f64,
    /// The NDO's `sigma` [1/s]. Default 50.
    pub sigma: f64,
    /// The NDO's sampled scheme: a `usde_ndo_scheme` value. Default exponential.
    pub ndo_scheme: u32,
    /// Nominal period [s] (the first tick's interval). Default 1e-3.
    pub period: f64,
    /// Per-joint torque limits (`dof` entries); NULL: none.
    pub torque_limits: *const f64,
    /// Per-joint bounds on `|q|` (`dof` entries); NULL: none.
    pub q_bounds: *const f64,
    /// Per-joint bounds on `|qd|` (`dof` entries); NULL: none.
    pub qd_bounds: *const f64,
    /// The torque a rejected tick returns: a `usde_on_reject` value. Default hold.
    pub on_reject: u32,
    /// 0: use the measured `qd`; > 0: differentiate positions through a low-pass of this time
    /// constant [s] (the measured `qd` is then ignored). Default 0.
    pub velocity_filter: f64,
}

/// An arm: the paper's SCARA or a serial arm from a URDF. Opaque.
pub struct usde_arm {
    arm: DynArm,
    /// Its joints' names, root to tip (for messages).
    names: Vec<String>,
}

/// One estimator + controller loop with its state. Opaque.
pub struct usde_controller {
    inner: DynController,
    /// The arm's joints' names, root to tip (for messages).
    names: Vec<String>,
    /// The status of the last tick.
    last: Status,
}

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// A failure: its code and one-line message.
struct Failure(usde_result, String);

impl From<usde_core::error::Error> for Failure {
    fn from(e: usde_core::error::Error) -> Self {
        let code = match e {
            usde_core::error::Error::DimensionMismatch { .. } => usde_result::DimensionMismatch,
            _ => usde_result::InvalidArgument,
        };
        // The feedback gain `K` is the config's `gains` field: name it as C spells it.
        Failure(code, e.renamed("K", "gains").to_string())
    }
}

fn invalid(message: String) -> Failure {
    Failure(usde_result::InvalidArgument, message)
}

/// The kind of a `usde_estimator` value, or an error naming `field`.
fn kind(field: &str, code: u32) -> Result<Kind, Failure> {
    Kind::try_from(code).map_err(|e| {
        let codes: Vec<String> = Kind::ALL
            .iter()
            .map(|k| format!("{} ({})", k.code(), k.name()))
            .collect();
        invalid(format!("`{field}` = {code}: {e}: {}", codes.join(", ")))
    })
}

impl TryFrom<u32> for usde_on_reject {
    /// The value that is none of the enumeration's.
    type Error = u32;
    fn try_from(v: u32) -> Result<Self, u32> {
        match v {
            0 => Ok(usde_on_reject::Hold),
            1 => Ok(usde_on_reject::Zero),
            _ => Err(v),
        }
    }
}

impl TryFrom<u32> for usde_ndo_scheme {
    /// The value that is none of the enumeration's.
    type Error = u32;
    fn try_from(v: u32) -> Result<Self, u32> {
        match v {
            0 => Ok(usde_ndo_scheme::Exponential),
            1 => Ok(usde_ndo_scheme::ForwardEuler),
            _ => Err(v),
        }
    }
}

fn null(what: &str) -> Failure {
    Failure(usde_result::NullPointer, format!("`{what}` is NULL"))
}

/// Runs `f`, catching panics; records the message of a failure.
fn guard(f: impl FnOnce() -> Result<(), Failure>) -> usde_result {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => usde_result::Ok,
        Ok(Err(Failure(code, message))) => {
            set_error(message);
            code
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            set_error(format!(
                "a panic inside usde was caught (a bug: please report it): {what}"
            ));
            usde_result::Panic
        }
    }
}

/// The panic guard every call runs in, for tests of the panic path only (not in the header):
/// `f` may panic, and the result and `usde_last_error` are what a C caller would see.
#[doc(hidden)]
pub fn guarded_for_tests(f: impl FnOnce() -> Result<(), String>) -> usde_result {
    guard(|| f().map_err(invalid))
}

fn set_error(message: String) {
    LAST_ERROR.with(|e| *e.borrow_mut() = message);
}

/// `n` values at `p`, or `None` for NULL.
///
/// # Safety
/// `p` is NULL or points to `n` readable values.
unsafe fn slice<'a>(p: *const f64, n: usize) -> Option<&'a [f64]> {
    // SAFETY: the caller promises n readable values at a non-NULL p.
    (!p.is_null()).then(|| unsafe { std::slice::from_raw_parts(p, n) })
}

/// # Safety
/// As [`slice`]; a NULL `p` is an error naming `what`.
unsafe fn required<'a>(p: *const f64, n: usize, what: &str) -> Result<&'a [f64], Failure> {
    // SAFETY: forwarded.
    unsafe { slice(p, n) }.ok_or_else(|| null(what))
}

/// The default configuration of `estimator` (a `usde_estimator` value; usde's default gains,
/// no limits, measured velocity, hold on reject, a 1 ms nominal period) into `*out`. An
/// `estimator` that is no `usde_estimator` is `USDE_RESULT_INVALID_ARGUMENT`.
///
/// # Safety
/// `out` is NULL or points to a writable `usde_controller_config`.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_config_default(
    estimator: u32,
    out: *mut usde_controller_config,
) -> usde_result {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        let cfg = usde_controller_config {
            estimator: kind("estimator", estimator)?.code(),
            k: defaults::K,
            gains: std::ptr::null(),
            eta: std::ptr::null(),
            sigma: defaults::SIGMA,
            ndo_scheme: usde_ndo_scheme::Exponential as u32,
            period: defaults::PERIOD,
            torque_limits: std::ptr::null(),
            q_bounds: std::ptr::null(),
            qd_bounds: std::ptr::null(),
            on_reject: usde_on_reject::Hold as u32,
            velocity_filter: 0.0,
        };
        // SAFETY: out is non-NULL and writable (caller's promise).
        unsafe { out.write(cfg) };
        Ok(())
    })
}

/// The paper's SCARA (Table I, Christoffel Coriolis matrix, no gravity) into `*out`.
///
/// # Safety
/// `out` is NULL or points to a writable `usde_arm *`.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_new_scara(out: *mut *mut usde_arm) -> usde_result {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        let arm = Box::new(usde_arm {
            arm: DynArm::scara(),
            names: usde_core::model::Scara::<f64>::JOINT_NAMES
                .map(String::from)
                .to_vec(),
        });
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Box::into_raw(arm)) };
        Ok(())
    })
}

/// An arm from the URDF file `path` (1 to 10 moving joints), with gravity `gravity[3]` in the
/// frame of the file's root link [m/s^2] (NULL: `0, 0, -9.81`), into `*out`. `tip` is NULL or the
/// link the arm ends at (needed when the file is a tree with several ends, such as an arm with
/// fingers); every joint off the path to it is held at 0 and its links are carried. See
/// `usde_arm_new_urdf_chain` for a root and locks.
///
/// # Safety
/// `path` (and `tip` if not NULL) are NUL-terminated strings; `gravity` is NULL or points to 3
/// values; `out` is NULL or points to a writable `usde_arm *`.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_new_urdf(
    path: *const c_char,
    tip: *const c_char,
    gravity: *const f64,
    out: *mut *mut usde_arm,
) -> usde_result {
    // SAFETY: the caller's promises, passed on (no locks).
    unsafe {
        usde_arm_new_urdf_chain(
            path,
            core::ptr::null(),
            tip,
            core::ptr::null(),
            core::ptr::null(),
            0,
            false,
            gravity,
            out,
        )
    }
}

/// An arm from the URDF file `path`: the path from link `root` (NULL: the file's root link) to
/// link `tip` (NULL: the one end of the moving joints), the joints `lock_names[i]` held at
/// `lock_values[i]` (`n_lock` of them; every other joint off the path is held at 0, a mimic
/// joint follows its master), gravity as in `usde_arm_new_urdf`. With `strict`, an implausible
/// inertia (the triangle inequality) or a lock outside the joint's limits is refused; otherwise
/// it is accepted silently.
///
/// # Safety
/// `path`, and `root`, `tip` if not NULL, are NUL-terminated strings; `lock_names` and
/// `lock_values` point to `n_lock` NUL-terminated strings and values (or are NULL when `n_lock`
/// is 0); `gravity` is NULL or points to 3 values; `out` is NULL or points to a writable
/// `usde_arm *`.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn usde_arm_new_urdf_chain(
    path: *const c_char,
    root: *const c_char,
    tip: *const c_char,
    lock_names: *const *const c_char,
    lock_values: *const f64,
    n_lock: usize,
    strict: bool,
    gravity: *const f64,
    out: *mut *mut usde_arm,
) -> usde_result {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        if path.is_null() {
            return Err(null("path"));
        }
        let text = |what: &str, p: *const c_char| -> Result<Option<String>, Failure> {
            if p.is_null() {
                return Ok(None);
            }
            // SAFETY: p is a NUL-terminated string (caller's promise).
            let s = unsafe { CStr::from_ptr(p) }.to_str().map_err(|_| {
                Failure(
                    usde_result::InvalidArgument,
                    format!("`{what}` is not UTF-8"),
                )
            })?;
            Ok(Some(s.to_string()))
        };
        let path = text("path", path)?.unwrap_or_default();
        // SAFETY: gravity is NULL or points to 3 values.
        let g = match unsafe { slice(gravity, 3) } {
            Some(g) => [g[0], g[1], g[2]],
            None => [0.0, 0.0, -9.81],
        };
        let mut lock = Vec::with_capacity(n_lock);
        if n_lock > 0 {
            if lock_names.is_null() {
                return Err(null("lock_names"));
            }
            // SAFETY: lock_values is NULL or points to n_lock values (caller's promise).
            let values =
                unsafe { slice(lock_values, n_lock) }.ok_or_else(|| null("lock_values"))?;
            for (i, &value) in values.iter().enumerate() {
                // SAFETY: lock_names points to n_lock pointers (caller's promise).
                let name = text("lock_names", unsafe { *lock_names.add(i) })?
                    .ok_or_else(|| null("lock_names[i]"))?;
                lock.push((name, value));
            }
        }
        let selection = usde_urdf::Selection {
            root: text("root", root)?,
            tip: text("tip", tip)?,
            lock,
        };
        let mut urdf = usde_urdf::UrdfArm::from_file_with(Path::new(&path), &selection)
            .map_err(|e| Failure(usde_result::Urdf, e.to_string()))?;
        if strict {
            urdf = urdf
                .strict()
                .map_err(|e| Failure(usde_result::Urdf, e.to_string()))?;
        }
        let arm = urdf
            .dyn_arm(g.into())
            .map_err(|e| Failure(usde_result::Urdf, e.to_string()))?;
        // SAFETY: out is non-NULL and writable.
        let names = urdf.joint_names.clone();
        unsafe { out.write(Box::into_raw(Box::new(usde_arm { arm, names }))) };
        Ok(())
    })
}

/// Frees an arm; NULL is fine.
///
/// # Safety
/// `arm` is NULL or came from a `usde_arm_new_*` call and was not freed.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_free(arm: *mut usde_arm) {
    if !arm.is_null() {
        // SAFETY: arm came from Box::into_raw and is freed once (caller's promise).
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(arm) })));
    }
}

/// The arm's number of joints into `*dof`.
///
/// # Safety
/// `arm` is NULL or a live arm; `dof` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_dof(arm: *const usde_arm, dof: *mut usize) -> usde_result {
    guard(|| {
        // SAFETY: arm is NULL or live.
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        if dof.is_null() {
            return Err(null("dof"));
        }
        // SAFETY: dof is non-NULL and writable.
        unsafe { dof.write(arm.arm.dof()) };
        Ok(())
    })
}

/// `M(q)` and the Christoffel `C(q, qd)` (row-major, `dof * dof` each), `G(q)` and the inverse
/// dynamics `M qdd + C qd + G` (`dof` each). Any output may be NULL (it is then not written).
///
/// # Safety
/// `arm` is live; `q`, `qd`, `qdd` point to `dof` values; each output is NULL or has room for
/// its entries.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_dynamics(
    arm: *const usde_arm,
    q: *const f64,
    qd: *const f64,
    qdd: *const f64,
    m: *mut f64,
    c: *mut f64,
    g: *mut f64,
    tau: *mut f64,
) -> usde_result {
    guard(|| {
        // SAFETY: arm is NULL or live.
        let arm = &unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?.arm;
        let n = arm.dof();
        // SAFETY: q, qd, qdd point to n values (caller's promise).
        let (q, qd, qdd) = unsafe {
            (
                required(q, n, "q")?,
                required(qd, n, "qd")?,
                required(qdd, n, "qdd")?,
            )
        };
        let (mut bm, mut bc, mut bg, mut bt) = (
            vec![0.0; n * n],
            vec![0.0; n * n],
            vec![0.0; n],
            vec![0.0; n],
        );
        arm.dynamics(q, qd, qdd, &mut bm, &mut bc, &mut bg, &mut bt)?;
        for (dst, src) in [(m, &bm), (c, &bc), (g, &bg), (tau, &bt)] {
            if !dst.is_null() {
                // SAFETY: dst has room for src.len() values (caller's promise).
                unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len()) };
            }
        }
        Ok(())
    })
}

/// A controller for `arm` (copied: the arm may be freed afterwards) built from `config`, into
/// `*out`. Every parameter is validated here.
///
/// # Safety
/// `arm` is live; `config` points to a config whose non-NULL arrays have `dof` values; `out` is
/// writable.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_new(
    arm: *const usde_arm,
    config: *const usde_controller_config,
    out: *mut *mut usde_controller,
) -> usde_result {
    guard(|| {
        // SAFETY: arm and config are NULL or live (caller's promise).
        let handle = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        let arm = &handle.arm;
        let c = unsafe { config.as_ref() }.ok_or_else(|| null("config"))?;
        if out.is_null() {
            return Err(null("out"));
        }
        let n = arm.dof();
        let kind = kind("estimator", c.estimator)?;
        let mut cfg = Config::new(kind, n, c.period);
        cfg.k = c.k;
        cfg.sigma = c.sigma;
        // SAFETY: every non-NULL array has n values (caller's promise).
        unsafe {
            if let Some(s) = slice(c.gains, n) {
                cfg.gains = s.to_vec();
            }
            if let Some(s) = slice(c.eta, n) {
                cfg.eta = s.to_vec();
            }
            cfg.torque_limits = slice(c.torque_limits, n).map(<[f64]>::to_vec);
            cfg.q_bounds = slice(c.q_bounds, n).map(<[f64]>::to_vec);
            cfg.qd_bounds = slice(c.qd_bounds, n).map(<[f64]>::to_vec);
        }
        let scheme = usde_ndo_scheme::try_from(c.ndo_scheme).map_err(|v| {
            invalid(format!(
                "`ndo_scheme` = {v}: expected 0 (USDE_NDO_SCHEME_EXPONENTIAL) or 1 \
                 (USDE_NDO_SCHEME_FORWARD_EULER)"
            ))
        })?;
        cfg.ndo_scheme = match scheme {
            usde_ndo_scheme::Exponential => NdoScheme::Exponential,
            usde_ndo_scheme::ForwardEuler => NdoScheme::ForwardEuler,
        };
        let on_reject = usde_on_reject::try_from(c.on_reject).map_err(|v| {
            invalid(format!(
                "`on_reject` = {v}: expected 0 (USDE_ON_REJECT_HOLD) or 1 (USDE_ON_REJECT_ZERO)"
            ))
        })?;
        cfg.on_reject = match on_reject {
            usde_on_reject::Hold => OnReject::Hold,
            usde_on_reject::Zero => OnReject::Zero,
        };
        cfg.velocity = if c.velocity_filter == 0.0 {
            Velocity::Measured
        } else {
            Velocity::FromPosition {
                filter: c.velocity_filter,
            }
        };
        let inner = DynController::new(arm, &cfg)?;
        // SAFETY: out is non-NULL and writable.
        let controller = usde_controller {
            inner,
            names: handle.names.clone(),
            last: Status::Ok,
        };
        unsafe { out.write(Box::into_raw(Box::new(controller))) };
        Ok(())
    })
}

/// Frees a controller; NULL is fine.
///
/// # Safety
/// `controller` is NULL or came from `usde_controller_new` and was not freed.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_free(controller: *mut usde_controller) {
    if !controller.is_null() {
        // SAFETY: from Box::into_raw, freed once (caller's promise).
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(controller) })
        }));
    }
}

/// One tick, allocation-free: the measured `q` and `qd` (`qd` is ignored, and may be NULL, when
/// the controller differentiates positions), the time `dt` [s] since the last tick, the torque
/// the drive applied over the last period (NULL: the controller's own clamped command), and the
/// reference `q_d`, `qd_d`, `qdd_d` (`qd_d` and `qdd_d` NULL: zeros, as Python's None). Writes the torque to apply into `tau` and, if `status` is
/// not NULL, what became of the sample. A rejected sample is not an error.
///
/// # Safety
/// `controller` is live; every non-NULL array has `dof` values; `tau` has room for `dof`.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_step(
    controller: *mut usde_controller,
    q: *const f64,
    qd: *const f64,
    dt: f64,
    tau_applied: *const f64,
    q_d: *const f64,
    qd_d: *const f64,
    qdd_d: *const f64,
    tau: *mut f64,
    status: *mut usde_status,
) -> usde_result {
    guard(|| {
        // SAFETY: controller is NULL or live and not aliased (caller's promise).
        let handle = unsafe { controller.as_mut() }.ok_or_else(|| null("controller"))?;
        let ctl = &mut handle.inner;
        let n = ctl.dof();
        const ZERO: [f64; usde_core::dynamic::MAX_DOF] = [0.0; usde_core::dynamic::MAX_DOF];
        // SAFETY: every non-NULL array has n values; tau has room for n (caller's promise).
        let (q, qd, applied, q_d, qd_d, qdd_d, tau) = unsafe {
            (
                required(q, n, "q")?,
                match slice(qd, n) {
                    Some(qd) => qd,
                    None if ctl.differentiates() => &ZERO[..n],
                    None => return Err(null("qd")),
                },
                slice(tau_applied, n),
                required(q_d, n, "q_d")?,
                slice(qd_d, n).unwrap_or(&ZERO[..n]),
                slice(qdd_d, n).unwrap_or(&ZERO[..n]),
                if tau.is_null() {
                    return Err(null("tau"));
                } else {
                    std::slice::from_raw_parts_mut(tau, n)
                },
            )
        };
        let s = ctl.step(q, qd, dt, applied, q_d, qd_d, qdd_d, tau)?;
        handle.last = s;
        if !status.is_null() {
            // SAFETY: status is non-NULL and writable.
            unsafe { status.write(s.into()) };
        }
        Ok(())
    })
}

/// The last good estimate (`eps_hat` for the USDE, `d_hat` for the others, zero for PD) into
/// `out` (`dof` values).
///
/// # Safety
/// `controller` is live; `out` has room for `dof` values.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_estimate(
    controller: *const usde_controller,
    out: *mut f64,
) -> usde_result {
    guard(|| {
        // SAFETY: controller is NULL or live.
        let ctl = &unsafe { controller.as_ref() }
            .ok_or_else(|| null("controller"))?
            .inner;
        if out.is_null() {
            return Err(null("out"));
        }
        // SAFETY: out has room for dof values.
        let out = unsafe { std::slice::from_raw_parts_mut(out, ctl.dof()) };
        ctl.estimate(out)?;
        Ok(())
    })
}

/// Back to the state before the first tick (the parameters stay).
///
/// # Safety
/// `controller` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_reset(controller: *mut usde_controller) -> usde_result {
    guard(|| {
        // SAFETY: controller is NULL or live.
        let handle = unsafe { controller.as_mut() }.ok_or_else(|| null("controller"))?;
        handle.inner.reset();
        handle.last = Status::Ok;
        Ok(())
    })
}

/// The controller's number of joints into `*dof`.
///
/// # Safety
/// `controller` is NULL or live; `dof` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_dof(
    controller: *const usde_controller,
    dof: *mut usize,
) -> usde_result {
    guard(|| {
        // SAFETY: controller is NULL or live.
        let ctl = unsafe { controller.as_ref() }.ok_or_else(|| null("controller"))?;
        if dof.is_null() {
            return Err(null("dof"));
        }
        // SAFETY: dof is writable.
        unsafe { dof.write(ctl.inner.dof()) };
        Ok(())
    })
}

/// `text`, NUL-terminated and truncated to `len` bytes, into `buf`; its full length.
///
/// # Safety
/// `buf` is NULL or has room for `len` bytes.
unsafe fn write_text(text: &str, buf: *mut c_char, len: usize) -> usize {
    if !buf.is_null() && len > 0 {
        let n = text.len().min(len - 1);
        // SAFETY: buf has room for len >= n + 1 bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr().cast::<c_char>(), buf, n);
            buf.add(n).write(0);
        }
    }
    text.len()
}

/// The message of this thread's last error, NUL-terminated and truncated to `len` bytes, into
/// `buf`; returns the full message length (without the NUL), as `snprintf` does. `buf` may be
/// NULL with `len` 0 to ask for the length.
///
/// # Safety
/// `buf` is NULL or has room for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn usde_last_error(buf: *mut c_char, len: usize) -> usize {
    // SAFETY: the caller's promise, passed on.
    LAST_ERROR.with(|e| unsafe { write_text(&e.borrow(), buf, len) })
}

/// The status of the controller's last tick spelled for people, with the joint named as the
/// URDF names it (``q of joint `panda_joint2` is not finite``; "ok" for a used sample): the
/// same words as Python's `Controller.status` and the CLI's `status_message` column.
/// NUL-terminated and truncated to `len` bytes into `buf`; returns the full length, as
/// `snprintf` does (`buf` NULL with `len` 0 asks for it); 0 for a NULL `controller`. Not for
/// the real-time thread (it formats a string).
///
/// # Safety
/// `controller` is NULL or live; `buf` is NULL or has room for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_status_message(
    controller: *const usde_controller,
    buf: *mut c_char,
    len: usize,
) -> usize {
    // SAFETY: controller is NULL or live.
    let Some(ctl) = (unsafe { controller.as_ref() }) else {
        return 0;
    };
    let text = ctl.last.describe(&ctl.names).to_string();
    // SAFETY: the caller's promise, passed on.
    unsafe { write_text(&text, buf, len) }
}

/// The crate version, a static NUL-terminated string.
#[no_mangle]
pub extern "C" fn usde_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
