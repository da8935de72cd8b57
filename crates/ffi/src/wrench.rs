//! The tool wrench over the C ABI: a point resolved once from a link's name
//! (`usde_arm_point`), then per tick the wrench there from the estimator's external torque
//! (`usde_arm_wrench`, no allocation), laid out as ros2_control's force/torque sensor
//! interfaces are: force x, y, z then torque x, y, z, with the frame's name.

use std::ffi::{c_char, CStr};

use usde_core::guiding::Admittance;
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
        let (frame, point) = (core_frame(frame), core_point(at));
        let w = arm
            .arm
            .wrench(q, &point, tau, &Damping::default(), frame, &t)?;
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(usde_wrench::from(&w)) };
        Ok(())
    })
}

/// The Jacobian of `at` at `q` (dof values) into `j` (6 x dof, row-major: the point's linear
/// velocity then the link's angular velocity, in the root frame; a force `f` and moment `m` there
/// make the joint torque `J^T [f; m]`). No allocation.
///
/// # Safety
/// `arm` is NULL or live; `at` is NULL or valid; `q` is NULL or points to dof doubles; `j` is
/// NULL or has room for 6 dof doubles.
#[no_mangle]
pub unsafe extern "C" fn usde_arm_jacobian(
    arm: *const usde_arm,
    at: *const usde_point,
    q: *const f64,
    j: *mut f64,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        let at = unsafe { at.as_ref() }.ok_or_else(|| null("at"))?;
        if j.is_null() {
            return Err(null("j"));
        }
        let n = arm.arm.dof();
        let q = unsafe { required(q, n, "q")? };
        // SAFETY: j has room for 6 n values.
        let j = unsafe { std::slice::from_raw_parts_mut(j, 6 * n) };
        arm.arm.point_jacobian(q, &core_point(at), j)?;
        Ok(())
    })
}

impl From<&usde_core::wrench::Wrench> for usde_wrench {
    fn from(w: &usde_core::wrench::Wrench) -> Self {
        Self {
            force: w.force.into(),
            torque: w.torque.into(),
            singular_values: w.singular_values,
            damped: i32::from(w.damped),
        }
    }
}

fn core_point(at: &usde_point) -> usde_core::dynamic::Point {
    usde_core::dynamic::Point {
        body: at.body,
        offset: at.offset,
        axes: at.axes,
    }
}

fn core_frame(frame: usde_frame) -> Frame {
    match frame {
        usde_frame::World => Frame::World,
        usde_frame::Link => Frame::Link,
    }
}

/// From the next tick on, the controller estimates the wrench at `at` of `arm` (the arm it was
/// built from) in `frame`: after each tick whose sample was used, from its `q` and residual,
/// each tick's eigenproblem started from the last one's (no allocation). Replaces an earlier
/// one and its tare. Read it with `usde_controller_wrench`.
///
/// # Safety
/// `controller` and `arm` are NULL or live; `at` is NULL or valid.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_wrench_at(
    controller: *mut usde_controller,
    arm: *const usde_arm,
    at: *const usde_point,
    frame: usde_frame,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let ctl = unsafe { controller.as_mut() }.ok_or_else(|| null("controller"))?;
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        let at = unsafe { at.as_ref() }.ok_or_else(|| null("at"))?;
        let sensor = usde_core::dynamic::DynWrench::new(
            &arm.arm,
            core_point(at),
            Damping::default(),
            core_frame(frame),
        )?;
        ctl.inner.set_wrench(Some(sensor))?;
        Ok(())
    })
}

/// The controller's last wrench (`usde_controller_wrench_at`), less its tare, into `*out`;
/// `USDE_RESULT_INVALID_ARGUMENT` (and `*out` untouched) before `usde_controller_wrench_at` or
/// its first good tick. No allocation.
///
/// # Safety
/// `controller` is NULL or live; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_wrench(
    controller: *const usde_controller,
    out: *mut usde_wrench,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let ctl = unsafe { controller.as_ref() }.ok_or_else(|| null("controller"))?;
        if out.is_null() {
            return Err(null("out"));
        }
        let sensor = ctl
            .inner
            .wrench()
            .ok_or_else(|| invalid("no wrench: call usde_controller_wrench_at first".into()))?;
        let w = sensor.last().ok_or_else(|| {
            invalid("no wrench yet: step the controller on a good sample first".into())
        })?;
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(usde_wrench::from(w)) };
        Ok(())
    })
}

/// Zeroes the controller's wrench at its last tick (as a force/torque sensor is zeroed at a
/// pose): that wrench is subtracted from every later one. `USDE_RESULT_INVALID_ARGUMENT` before
/// `usde_controller_wrench_at` or its first good tick.
///
/// # Safety
/// `controller` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn usde_controller_tare_wrench(
    controller: *mut usde_controller,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let ctl = unsafe { controller.as_mut() }.ok_or_else(|| null("controller"))?;
        let sensor = ctl.inner.wrench_mut().ok_or_else(|| {
            invalid("no wrench to tare: call usde_controller_wrench_at first".into())
        })?;
        if !sensor.tare() {
            return Err(invalid(
                "no wrench to tare yet: step the controller on a good sample first".into(),
            ));
        }
        Ok(())
    })
}

/// Hand guiding's admittance (`usde_core::guiding`), translation then rotation in each pair.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct usde_admittance {
    /// M_a [kg], [kg m^2].
    pub mass: [f64; 2],
    /// D_a [N s/m], [N m s/rad].
    pub damping: [f64; 2],
    /// The dead band on |f| [N] and |m| [N m].
    pub dead_band: [f64; 2],
    /// The largest tool speed [m/s], [rad/s].
    pub max_speed: [f64; 2],
    /// The inverse kinematics' damping reached at a singular value of 0.
    pub ik_lambda: f64,
    /// The singular value below which the inverse kinematics is damped.
    pub ik_epsilon: f64,
}

impl From<Admittance> for usde_admittance {
    fn from(a: Admittance) -> Self {
        Self {
            mass: a.mass,
            damping: a.damping,
            dead_band: a.dead_band,
            max_speed: a.max_speed,
            ik_lambda: a.ik_damping.lambda,
            ik_epsilon: a.ik_damping.epsilon,
        }
    }
}

impl From<&usde_admittance> for Admittance {
    fn from(a: &usde_admittance) -> Self {
        Self {
            mass: a.mass,
            damping: a.damping,
            dead_band: a.dead_band,
            max_speed: a.max_speed,
            ik_damping: Damping {
                lambda: a.ik_lambda,
                epsilon: a.ik_epsilon,
            },
        }
    }
}

/// The default admittance (5 kg, 0.1 kg m^2; 50 N s/m, 2 N m s/rad; a dead band of 3 N and
/// 0.3 N m; 0.25 m/s and 0.5 rad/s at most; the inverse kinematics damped from 0.1 down to
/// 0.05) into `*out`.
///
/// # Safety
/// `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_admittance_default(out: *mut usde_admittance) -> usde_result {
    guard(|| {
        if out.is_null() {
            return Err(null("out"));
        }
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Admittance::default().into()) };
        Ok(())
    })
}

/// Hand guiding: the admittance's joint reference for one tool. Opaque.
pub struct usde_guide {
    inner: usde_core::dynamic::DynGuide,
}

/// A guide for the tool `at` of `arm`, holding the pose `q` (dof values), with `admittance`
/// (NULL: the default), into `*out` (free it with `usde_guide_free`). The parameters are
/// checked (a non-positive mass names it).
///
/// # Safety
/// `arm` is NULL or live; `at`, `admittance` are NULL or valid; `q` is NULL or points to dof
/// doubles; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn usde_guide_new(
    arm: *const usde_arm,
    at: *const usde_point,
    admittance: *const usde_admittance,
    q: *const f64,
    out: *mut *mut usde_guide,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let arm = unsafe { arm.as_ref() }.ok_or_else(|| null("arm"))?;
        let at = unsafe { at.as_ref() }.ok_or_else(|| null("at"))?;
        if out.is_null() {
            return Err(null("out"));
        }
        let params = match unsafe { admittance.as_ref() } {
            None => Admittance::default(),
            Some(a) => Admittance::from(a),
        };
        let q = unsafe { required(q, arm.arm.dof(), "q")? };
        let inner = usde_core::dynamic::DynGuide::new(&arm.arm, core_point(at), params, q)?;
        // SAFETY: out is non-NULL and writable.
        unsafe { out.write(Box::into_raw(Box::new(usde_guide { inner }))) };
        Ok(())
    })
}

/// Frees a guide; NULL is fine.
///
/// # Safety
/// `guide` is NULL or came from `usde_guide_new` and was not freed.
#[no_mangle]
pub unsafe extern "C" fn usde_guide_free(guide: *mut usde_guide) {
    if !guide.is_null() {
        // SAFETY: from Box::into_raw, freed once (caller's promise).
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(guide) })
        }));
    }
}

/// One sample under `wrench` (the tool's, in the world's axes: `usde_controller_wrench` with
/// `USDE_FRAME_WORLD`) held over `dt` [s]: the joint reference into `q_d`, `qd_d`, `qdd_d` (dof
/// values each; any may be NULL). A wrench that is not finite stops the tool where its
/// reference is. No allocation, bounded time.
///
/// # Safety
/// `guide` is NULL or live; `wrench` is NULL or valid; each output is NULL or has room for dof.
#[no_mangle]
pub unsafe extern "C" fn usde_guide_step(
    guide: *mut usde_guide,
    wrench: *const usde_wrench,
    dt: f64,
    q_d: *mut f64,
    qd_d: *mut f64,
    qdd_d: *mut f64,
) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let g = unsafe { guide.as_mut() }.ok_or_else(|| null("guide"))?;
        let w = unsafe { wrench.as_ref() }.ok_or_else(|| null("wrench"))?;
        let six = [
            w.force[0],
            w.force[1],
            w.force[2],
            w.torque[0],
            w.torque[1],
            w.torque[2],
        ];
        g.inner.step(&six, dt)?;
        let (q, qd, qdd) = g.inner.reference();
        for (dst, src) in [(q_d, q), (qd_d, qd), (qdd_d, qdd)] {
            if !dst.is_null() {
                // SAFETY: dst has room for dof values.
                unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len()) };
            }
        }
        Ok(())
    })
}

/// Holds the pose `q` (dof values) with the tool at rest.
///
/// # Safety
/// `guide` is NULL or live; `q` is NULL or points to dof doubles.
#[no_mangle]
pub unsafe extern "C" fn usde_guide_hold(guide: *mut usde_guide, q: *const f64) -> usde_result {
    guard(|| {
        // SAFETY: the caller's promises.
        let g = unsafe { guide.as_mut() }.ok_or_else(|| null("guide"))?;
        let q = unsafe { required(q, g.inner.dof(), "q")? };
        g.inner.hold(q)?;
        Ok(())
    })
}
