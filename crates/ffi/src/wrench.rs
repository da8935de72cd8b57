//! The tool wrench over the C ABI: a point resolved once from a link's name
//! (`usde_arm_point`), then per tick the wrench there from the estimator's external torque
//! (`usde_arm_wrench`, no allocation), laid out as ros2_control's force/torque sensor
//! interfaces are: force x, y, z then torque x, y, z, with the frame's name.

use std::ffi::{c_char, CStr};

use usde_core::wrench::{Damping, Frame};

use crate::*;

/// The axes a wrench is given in.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_frame {
    /// The root (world) frame's axes.
    World = 0,
    /// The link's own axes (a sensor's frame on the flange).
    Link = 1,
}

/// Where a wrench is asked: a link of the arm and a point in its frame, resolved by
/// `usde_arm_point`. Plain data: copy it, keep it beside the controller.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct usde_point {
    /// The moving body the link belongs to (0-based, root to tip).
    pub body: usize,
    /// The point in that body's frame [m].
    pub offset: [f64; 3],
    /// The link's axes in the body's frame (row-major).
    pub axes: [f64; 9],
    /// The link's name, NUL-terminated (cut to 127 bytes): the wrench's `frame_id`.
    pub frame_id: [c_char; 128],
}

/// A wrench, as ros2_control's force/torque sensor interfaces hold one, with how well the arm
/// feels each direction there.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default)]
pub struct usde_wrench {
    /// force.x, force.y, force.z [N].
    pub force: [f64; 3],
    /// torque.x, torque.y, torque.z [N m].
    pub torque: [f64; 3],
    /// The Jacobian's singular values there, largest first [N m per unit wrench]; 0 for a
    /// direction the arm cannot feel.
    pub singular_values: [f64; 6],
    /// 1 if a direction was damped (a singular value below the damping band), else 0.
    pub damped: i32,
}

/// Resolves the point `offset` [m] (NULL: the origin) in the frame of link `link` (NULL: the
/// arm's tip) of a URDF arm into `*out`.
///
/// # Safety
/// `arm` is NULL or a live arm; `link` is NULL or a NUL-terminated string; `offset` is NULL or
/// points to 3 doubles; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_point(
    arm: *const usde_arm,
    link: *const c_char,
    offset: *const f64,
    out: *mut usde_point,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        if out.is_null() {
            return Err(null("out"));
        }
        let urdf = arm.urdf.as_ref().ok_or_else(|| {
            invalid(
                "the paper's SCARA model has no geometry: open models/scara.urdf for a wrench"
                    .into(),
            )
        })?;
        let link = if link.is_null() {
            urdf.tip.clone()
        } else {
            // SAFETY: a NUL-terminated string (caller's promise).
            unsafe { CStr::from_ptr(link) }
                .to_str()
                .map_err(|_| invalid("`link` is not UTF-8".into()))?
                .to_string()
        };
        let o = match unsafe { slice(offset, 3) } {
            None => [0.0; 3],
            Some(o) => [o[0], o[1], o[2]],
        };
        let p = urdf.point_at(Some(&link), o).map_err(invalid)?;
        let mut frame_id = [0 as c_char; 128];
        for (d, s) in frame_id.iter_mut().zip(link.bytes().take(127)) {
            *d = s as c_char;
        }
        // SAFETY: out is non-NULL and writable.
        unsafe {
            out.write(usde_point {
                body: p.body,
                offset: p.offset,
                axes: p.axes,
                frame_id,
            })
        };
        Ok(())
    })
}

/// The wrench at `at` whose joint torque is `tau_ext` (dof values: the estimator's external
/// torque, `usde_controller_residual`) at `q` (dof values), in `frame`, less `tare` (6 values,
/// force then torque in that frame; NULL: none), into `*out`: a damped least squares on the
/// Jacobian's singular directions (damping 0.01 N m from a singular value of 0.01 down). No
/// allocation, bounded time.
///
/// # Safety
/// `arm` is NULL or a live arm; `at` and `out` are NULL or valid; `q` and `tau_ext` are NULL
/// or point to dof doubles; `tare` is NULL or points to 6.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_wrench(
    arm: *const usde_arm,
    at: *const usde_point,
    q: *const f64,
    tau_ext: *const f64,
    frame: usde_frame,
    tare: *const f64,
    out: *mut usde_wrench,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        let at = unsafe { at.as_ref() }.ok_or_else(|| null("at"))?;
        if out.is_null() {
            return Err(null("out"));
        }
        let n = arm.arm.dof();
        let (q, tau) = unsafe { (required(q, n, "q")?, required(tau_ext, n, "tau_ext")?) };
        let mut t = [0.0; 6];
        if let Some(tare) = unsafe { slice(tare, 6) } {
            t.copy_from_slice(tare);
        }
        let frame = match frame {
            usde_frame::World => Frame::World,
            usde_frame::Link => Frame::Link,
        };
        let point = usde_core::dynamic::Point {
            body: at.body,
            offset: at.offset,
            axes: at.axes,
        };
        let w = arm
            .arm
            .wrench(q, &point, tau, &Damping::default(), frame, &t)?;
        let mut force = [0.0; 3];
        let mut torque = [0.0; 3];
        force.copy_from_slice(w.force.as_slice());
        torque.copy_from_slice(w.torque.as_slice());
        // SAFETY: out is non-NULL and writable.
        unsafe {
            out.write(usde_wrench {
                force,
                torque,
                singular_values: w.singular_values,
                damped: i32::from(w.damped),
            })
        };
        Ok(())
    })
}
