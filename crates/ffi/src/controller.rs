//! The `usde_controller` handle: its configuration (enumerations as checked integers), the
//! real-time step and the status spelled for people.

use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use usde_core::compose::{defaults, Kind};
use usde_core::control_loop::{OnReject, RunawayTorque, Status, Velocity};
use usde_core::dynamic::{Config, DynController, FrictionCheck};
use usde_core::error::Choice;
use usde_core::estimator::NdoScheme;

use crate::*;

/// Everything a controller is built from. Arrays have the arm's joint count; a NULL array
/// takes its default. Fill it with `usde_controller_config_default`, then change fields. The
/// enumerations are held as integers (`uint32_t`) and checked when the controller is built: a
/// value that is none of the enumeration's is `USDE_RESULT_INVALID_ARGUMENT`, naming the field.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct usde_controller_config {
    /// The estimator and controller: a `usde_estimator` value (`USDE_ESTIMATOR_*`).
    pub estimator: u32,
    /// Filter constant `k` [s] (USDE, MUDE; the GMO's `K_O = I/k`). Default 0.02.
    pub k: f64,
    /// `K1` or `K2`, diagonal (`dof` entries); NULL: the default bandwidth (40 rad/s) times
    /// each `M_ii` at the zero pose. A gain the period cannot hold (`K_j / M_jj x period` above
    /// 1) is `USDE_RESULT_INVALID_ARGUMENT`, naming the joint and the largest safe value.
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
    /// Runaway limits on `|q - q_d|` per joint (`dof` entries, `INFINITY` for none); NULL:
    /// pi/2 rad (revolute), 0.5 m (prismatic). Past one, a tick gets `USDE_STATUS_CODE_RUNAWAY`.
    pub error_limits: *const f64,
    /// Runaway limits on `|qd|` per joint; NULL: twice the URDF's `<limit velocity>`, else
    /// 10 rad/s (revolute), 2 m/s (prismatic).
    pub velocity_limits: *const f64,
    /// The torque a rejected tick returns: a `usde_on_reject` value. Default hold.
    pub on_reject: u32,
    /// 0: use the measured `qd`; > 0: differentiate positions through a low-pass of this time
    /// constant [s] (the measured `qd` is then ignored). Default 0.
    pub velocity_filter: f64,
    /// The torque after a runaway: a `usde_on_runaway` value. Default damp.
    pub on_runaway: u32,
    /// A model friction too steep for the loop: a `usde_friction_check` value. Default clamp.
    pub friction_check: u32,
}

/// One estimator + controller loop with its state. Opaque.
pub struct usde_controller {
    pub(crate) inner: DynController,
    /// The arm's joints' names, root to tip (for messages).
    pub(crate) names: Vec<String>,
    /// The status of the last tick.
    pub(crate) last: Status,
}

/// The kind of a `usde_estimator` value, or an error naming `field`.
pub(crate) fn kind(field: &str, code: u32) -> Result<Kind, Failure> {
    Kind::try_from(code).map_err(|e| {
        let codes: Vec<String> = Kind::ALL
            .iter()
            .map(|k| format!("{} ({})", k.code(), k.name()))
            .collect();
        invalid(format!("`{field}` = {code}: {e}: {}", codes.join(", ")))
    })
}

/// The choice `T` of a C field `field`'s value (`usde_on_reject` and the like: core's enumerations,
/// exported by cbindgen), or an error listing the values and their C names.
fn choice<T: Choice>(field: &str, value: u32, c_name: &str) -> Result<T, Failure> {
    T::ALL
        .iter()
        .copied()
        .find(|c| c.code() == value)
        .ok_or_else(|| {
            let values: Vec<String> = T::ALL
                .iter()
                .map(|c| {
                    let name = c.name().to_uppercase().replace('-', "_");
                    format!("{} ({}_{name})", c.code(), c_name.to_uppercase())
                })
                .collect();
            invalid(format!(
                "`{field}` = {value}: expected {}",
                values.join(" or ")
            ))
        })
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
            ndo_scheme: NdoScheme::Exponential.code(),
            period: defaults::PERIOD,
            torque_limits: std::ptr::null(),
            q_bounds: std::ptr::null(),
            qd_bounds: std::ptr::null(),
            error_limits: std::ptr::null(),
            velocity_limits: std::ptr::null(),
            on_reject: OnReject::Hold.code(),
            velocity_filter: 0.0,
            on_runaway: RunawayTorque::Damp.code(),
            friction_check: FrictionCheck::Clamp.code(),
        };
        // SAFETY: out is non-NULL and writable (caller's promise).
        unsafe { out.write(cfg) };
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
            cfg.gains = slice(c.gains, n).map(<[f64]>::to_vec);
            cfg.error_limits = slice(c.error_limits, n).map(<[f64]>::to_vec);
            cfg.velocity_limits = slice(c.velocity_limits, n)
                .map(<[f64]>::to_vec)
                .or_else(|| handle.velocity_limits.clone());
            if let Some(s) = slice(c.eta, n) {
                cfg.eta = s.to_vec();
            }
            cfg.torque_limits = slice(c.torque_limits, n).map(<[f64]>::to_vec);
            cfg.q_bounds = slice(c.q_bounds, n).map(<[f64]>::to_vec);
            cfg.qd_bounds = slice(c.qd_bounds, n).map(<[f64]>::to_vec);
        }
        cfg.ndo_scheme = choice("ndo_scheme", c.ndo_scheme, "usde_ndo_scheme")?;
        cfg.on_reject = choice("on_reject", c.on_reject, "usde_on_reject")?;
        cfg.on_runaway = choice("on_runaway", c.on_runaway, "usde_on_runaway")?;
        cfg.friction_check = choice("friction_check", c.friction_check, "usde_friction_check")?;
        cfg.velocity = if c.velocity_filter == 0.0 {
            Velocity::Measured
        } else {
            Velocity::FromPosition {
                filter: c.velocity_filter,
            }
        };
        let inner = DynController::new(arm, &cfg).map_err(|e| {
            let code = Failure::from(e).0;
            Failure(
                code,
                e.renamed("K", "gains").describe(&handle.names).to_string(),
            )
        })?;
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

/// The last good external-torque residual into `out` (`dof` values): `d_hat` of the MUDE, GMO
/// and NDO, `eps_hat + H_f` of the USDE (its estimate plus the model's `H` through its own
/// filter), zero for PD. What `usde_detector_step` takes.
///
/// # Safety
/// `controller` is live; `out` has room for `dof` values.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_residual(
    controller: *const usde_controller,
    out: *mut f64,
) -> usde_result {
    // SAFETY: the caller's promises, passed on.
    unsafe { per_joint(controller, out, |ctl, out| Ok(ctl.residual(out)?)) }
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
    // SAFETY: the caller's promises, passed on.
    unsafe { per_joint(controller, out, |ctl, out| Ok(ctl.estimate(out)?)) }
}

/// `fill(controller, out)` with `out` as `dof` values, after the NULL checks.
///
/// # Safety
/// `controller` is NULL or live; `out` is NULL or has room for `dof` values.
unsafe fn per_joint(
    controller: *const usde_controller,
    out: *mut f64,
    fill: impl FnOnce(&DynController, &mut [f64]) -> Result<(), Failure>,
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
        fill(ctl, out)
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
    // SAFETY: the caller's promises, passed on.
    unsafe {
        text_of(controller, buf, len, |ctl| {
            ctl.last.describe(&ctl.names).to_string()
        })
    }
}

/// `text(controller)` written as [`write_text`] writes it; 0 for a NULL `controller`.
///
/// # Safety
/// `controller` is NULL or live; `buf` is NULL or has room for `len` bytes.
unsafe fn text_of(
    controller: *const usde_controller,
    buf: *mut c_char,
    len: usize,
    text: impl FnOnce(&usde_controller) -> String,
) -> usize {
    // SAFETY: controller is NULL or live.
    match unsafe { controller.as_ref() } {
        // SAFETY: the caller's promise, passed on.
        Some(ctl) => unsafe { write_text(&text(ctl), buf, len) },
        None => 0,
    }
}

/// The feedback gains `K` per joint (`K1` or `K2`: given, or derived from the arm's inertia)
/// into `out` (`dof` values).
///
/// # Safety
/// `controller` is live; `out` has room for `dof` values.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_gains(
    controller: *const usde_controller,
    out: *mut f64,
) -> usde_result {
    // SAFETY: the caller's promises, passed on.
    unsafe {
        per_joint(controller, out, |ctl, out| {
            out.copy_from_slice(ctl.gains());
            Ok(())
        })
    }
}

/// What the controller changed when it was built, one line each (a model friction scaled down
/// to what the loop holds, naming the joint, the slope and the largest stable one), or "" for
/// nothing: the same words as Python's `Controller.warnings` and the CLI's warnings.
/// NUL-terminated and truncated to `len` bytes into `buf`; returns the full length, as
/// `snprintf` does; 0 for a NULL `controller`.
///
/// # Safety
/// `controller` is NULL or live; `buf` is NULL or has room for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_warnings(
    controller: *const usde_controller,
    buf: *mut c_char,
    len: usize,
) -> usize {
    let lines = |ctl: &usde_controller| {
        let each = ctl.inner.friction_clamps().iter();
        each.map(|c| c.describe(&ctl.names))
            .collect::<Vec<_>>()
            .join("\n")
    };
    // SAFETY: the caller's promises, passed on.
    unsafe { text_of(controller, buf, len, lines) }
}
