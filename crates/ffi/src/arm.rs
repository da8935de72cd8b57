//! The `usde_arm` handle: the paper's SCARA or a serial arm from a URDF, and its dynamics.

use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use usde_core::dynamic::DynArm;

use crate::*;

/// An arm: the paper's SCARA or a serial arm from a URDF. Opaque.
pub struct usde_arm {
    pub(crate) arm: DynArm,
    /// Its joints' names, root to tip (for messages).
    pub(crate) names: Vec<String>,
    /// The default runaway limits on velocity (from a URDF's `<limit velocity>`), if any.
    pub(crate) velocity_limits: Option<Vec<f64>>,
    /// What loading left out or found implausible, one line each.
    pub(crate) warnings: Vec<String>,
    /// The URDF arm, whose links a wrench is asked at (`usde_arm_point`).
    pub(crate) urdf: Option<usde_urdf::UrdfArm>,
}

/// Whether an arm's model takes its URDF's `<dynamics damping friction>` as known friction.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_urdf_friction {
    /// Only from a file `usde identify` wrote (a published URDF's damping is a simulator hint,
    /// not a measurement); `usde_arm_warnings` says what was left out. The default.
    Auto = 0,
    /// From any file.
    Use = 1,
    /// Never.
    Ignore = 2,
}

impl From<usde_urdf::NamedArm> for usde_arm {
    /// The handle of an arm opened as every front end opens it.
    fn from(a: usde_urdf::NamedArm) -> Self {
        usde_arm {
            arm: a.arm,
            names: a.names,
            velocity_limits: a.velocity_limits,
            warnings: a.warnings.into_iter().chain(a.note).collect(),
            urdf: a.urdf,
        }
    }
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
        let arm = Box::new(usde_arm::from(usde_urdf::NamedArm::scara()));
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Box::into_raw(arm)) };
        Ok(())
    })
}

/// An arm from the URDF file `path` (1 to 10 moving joints), with gravity `gravity[3]` in the
/// frame of the file's root link [m/s^2] (NULL: `0, 0, -9.81`), into `*out`. `tip` is NULL or the
/// link the arm ends at (needed when the file is a tree with several ends, such as an arm with
/// fingers); every joint off the path to it is held at 0 and its links are carried. See
/// `usde_arm_new_urdf_chain` for a root, locks and the friction switch. The file's rotor inertia
/// (Drake transmissions) is in `M`; its `<dynamics damping friction>` is known friction of the
/// model (`damping q' + friction tanh(q'/0.01)`, which the MUDE, GMO, NDO and controller (23)
/// subtract) only if `usde identify` wrote the file (`USDE_URDF_FRICTION_AUTO`).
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
            usde_urdf_friction::Auto as u32,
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
/// it is accepted and `usde_arm_warnings` says so. `urdf_friction` (a `usde_urdf_friction`
/// value) says whether the file's friction is in the model.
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
    urdf_friction: u32,
    gravity: *const f64,
    out: *mut *mut usde_arm,
) -> usde_result {
    guard(|| {
        let source = match urdf_friction {
            0 => usde_urdf::UrdfFriction::Auto,
            1 => usde_urdf::UrdfFriction::Use,
            2 => usde_urdf::UrdfFriction::Ignore,
            v => {
                return Err(Failure(
                    usde_result::InvalidArgument,
                    format!(
                        "`urdf_friction` = {v}: expected 0 (USDE_URDF_FRICTION_AUTO), 1 \
                         (USDE_URDF_FRICTION_USE) or 2 (USDE_URDF_FRICTION_IGNORE)"
                    ),
                ))
            }
        };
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
        let g =
            usde_urdf::named::gravity(unsafe { slice(gravity, 3) }.unwrap_or(&[0.0, 0.0, -9.81]))
                .map_err(|e| Failure(usde_result::InvalidArgument, format!("`gravity` {e}")))?;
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
        let named = usde_urdf::NamedArm::open(Path::new(&path), &selection, strict, source, g)
            .map_err(|e| Failure(usde_result::Urdf, e.to_string()))?;
        let handle = usde_arm::from(named);
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Box::into_raw(Box::new(handle))) };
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

/// What loading the arm left out or found implausible (the file's friction left out by
/// `USDE_URDF_FRICTION_AUTO`, an implausible inertia), one line each, or "": the words of
/// Python's UserWarnings. NUL-terminated and truncated to `len` bytes into `buf`; returns the
/// full length, as `snprintf` does; 0 for a NULL `arm`.
///
/// # Safety
/// `arm` is NULL or live; `buf` is NULL or has room for `len` bytes.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_warnings(
    arm: *const usde_arm,
    buf: *mut c_char,
    len: usize,
) -> usize {
    // SAFETY: arm is NULL or live.
    let Some(arm) = (unsafe { arm.as_ref() }) else {
        return 0;
    };
    // SAFETY: the caller's promise, passed on.
    unsafe { write_text(&arm.warnings.join("\n"), buf, len) }
}
