//! The `usde_detector` handle: the collision detector of `usde_core::detect` per tick, on the
//! residual a controller of any kind estimates (`usde_controller_residual`).

use std::panic::{catch_unwind, AssertUnwindSafe};

use usde_core::dynamic::{DynContact, DynDetector};

use crate::*;

/// The largest joint count (the size of the arrays in `usde_contact`).
pub const USDE_MAX_DOF: usize = 10;
const _: () = assert!(USDE_MAX_DOF == usde_core::dynamic::MAX_DOF);

/// One contact. The first `dof` entries of `peak` and `external` are the joints'.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct usde_contact {
    /// First sample of the confirmed exceedance [s].
    pub onset: f64,
    /// When it was confirmed [s].
    pub detected: f64,
    /// First sample of the quiet spell that ended it (or the last sample) [s].
    pub end: f64,
    /// The last joint (0-based) that exceeded: the contact is on its link or beyond.
    pub link: u32,
    /// Bit `j` set: joint `j` exceeded its band.
    pub joints: u32,
    /// The largest `|r_j|` during the contact.
    pub peak: [f64; USDE_MAX_DOF],
    /// The residual at the largest `|r_j| / b_j`: the estimated external torque.
    pub external: [f64; USDE_MAX_DOF],
    /// That sample's time [s] (read the wrench there: `usde_arm_wrench` at its `q`).
    pub external_at: f64,
}

/// One tick's result.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct usde_detection {
    /// 1 while a contact is under way (after this tick), else 0.
    pub in_contact: u32,
    /// 1 if a contact was confirmed at this tick.
    pub started: u32,
    /// 1 if a contact ended at this tick: `contact` holds it.
    pub ended: u32,
    /// The contact that ended (when `ended` is 1).
    pub contact: usde_contact,
}

impl From<DynContact> for usde_contact {
    fn from(c: DynContact) -> Self {
        usde_contact {
            onset: c.onset,
            detected: c.detected,
            end: c.end,
            link: c.link as u32,
            joints: c.joints,
            peak: c.peak,
            external: c.external,
            external_at: c.external_at,
        }
    }
}

const NO_CONTACT: usde_contact = usde_contact {
    onset: 0.0,
    detected: 0.0,
    end: 0.0,
    link: 0,
    joints: 0,
    peak: [0.0; USDE_MAX_DOF],
    external: [0.0; USDE_MAX_DOF],
    external_at: 0.0,
};

/// A collision detector. Opaque.
pub struct usde_detector {
    inner: DynDetector,
}

/// A detector for `dof` joints: the band `base + velocity |qd| + torque |tau|` per joint
/// (`base` positive; `velocity`, `torque` NULL for zero slopes), a contact confirmed after
/// `min_duration` [s] above the band and ended after as long below `release` (in (0, 1]) times
/// it; into `*out`.
///
/// # Safety
/// `base` has `dof` values, `velocity` and `torque` are NULL or have `dof`; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn usde_detector_new(
    dof: usize,
    base: *const f64,
    velocity: *const f64,
    torque: *const f64,
    min_duration: f64,
    release: f64,
    out: *mut *mut usde_detector,
) -> usde_result {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        // SAFETY: the arrays have dof values (caller's promise).
        let (base, velocity, torque) = unsafe {
            (
                required(base, dof, "base")?,
                slice(velocity, dof),
                slice(torque, dof),
            )
        };
        let inner = DynDetector::new(base, velocity, torque, min_duration, release)?;
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Box::into_raw(Box::new(usde_detector { inner }))) };
        Ok(())
    })
}

/// Frees a detector; NULL is fine.
///
/// # Safety
/// `detector` is NULL or came from `usde_detector_new` and was not freed.
#[no_mangle]
pub unsafe extern "C" fn usde_detector_free(detector: *mut usde_detector) {
    if !detector.is_null() {
        // SAFETY: from Box::into_raw, freed once (caller's promise).
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(detector) })
        }));
    }
}

/// One tick, allocation-free: the residual `r` at time `t` [s] and the velocity `qd` and torque
/// `tau` the band is scheduled on (NULL: zeros); the result into `*out`.
///
/// # Safety
/// `detector` is live; the non-NULL arrays have `dof` values; `out` is writable.
#[no_mangle]
pub unsafe extern "C" fn usde_detector_step(
    detector: *mut usde_detector,
    t: f64,
    r: *const f64,
    qd: *const f64,
    tau: *const f64,
    out: *mut usde_detection,
) -> usde_result {
    guard(|| {
        // SAFETY: detector is NULL or live and not aliased (caller's promise).
        let d = &mut unsafe { detector.as_mut() }
            .ok_or_else(|| null("detector"))?
            .inner;
        if out.is_null() {
            return Err(null("out"));
        }
        let n = d.dof();
        const ZERO: [f64; USDE_MAX_DOF] = [0.0; USDE_MAX_DOF];
        // SAFETY: the non-NULL arrays have n values.
        let (r, qd, tau) = unsafe {
            (
                required(r, n, "r")?,
                slice(qd, n).unwrap_or(&ZERO[..n]),
                slice(tau, n).unwrap_or(&ZERO[..n]),
            )
        };
        let x = d.step(t, r, qd, tau)?;
        let result = usde_detection {
            in_contact: u32::from(x.in_contact),
            started: u32::from(x.started),
            ended: u32::from(x.ended.is_some()),
            contact: x.ended.map_or(NO_CONTACT, usde_contact::from),
        };
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(result) };
        Ok(())
    })
}

/// The contact under way at the end of a log, ended at the last sample: `*ended` is 1 and
/// `*out` holds it, or `*ended` is 0 if none was under way.
///
/// # Safety
/// `detector` is live; `out` and `ended` are writable.
#[no_mangle]
pub unsafe extern "C" fn usde_detector_finish(
    detector: *mut usde_detector,
    out: *mut usde_contact,
    ended: *mut u32,
) -> usde_result {
    guard(|| {
        // SAFETY: detector is NULL or live and not aliased.
        let d = &mut unsafe { detector.as_mut() }
            .ok_or_else(|| null("detector"))?
            .inner;
        if out.is_null() || ended.is_null() {
            return Err(null(if out.is_null() { "out" } else { "ended" }));
        }
        let c = d.finish();
        // SAFETY: both are non-NULL and writable.
        unsafe {
            ended.write(u32::from(c.is_some()));
            out.write(c.map_or(NO_CONTACT, usde_contact::from));
        }
        Ok(())
    })
}
