//! Spatial (6D) vectors in one fixed frame, Featherstone's convention: a motion
//! `m = (omega, v_O)` (angular velocity, then the velocity of the body point at the frame origin)
//! and a force `f = (n_O, f)` (moment about the origin, then force). Power is `m . f`.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `[a]x`, the cross-product matrix.
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

fn split(m: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        m.fixed_rows::<3>(0).into_owned(),
        m.fixed_rows::<3>(3).into_owned(),
    )
}

fn join(a: Vector3<f64>, b: Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

/// Motion cross motion, `m x n = (w x wn, w x vn + v x wn)`.
pub fn cross_motion(m: &Vector6<f64>, n: &Vector6<f64>) -> Vector6<f64> {
    let ((w, v), (wn, vn)) = (split(m), split(n));
    join(w.cross(&wn), w.cross(&vn) + v.cross(&wn))
}

/// Motion cross force, `m x* f = (w x n + v x f, w x f)`.
pub fn cross_force(m: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let ((w, v), (n, fl)) = (split(m), split(f));
    join(w.cross(&n) + v.cross(&fl), w.cross(&fl))
}

/// The spatial inertia, about the frame origin, of a body of mass `m` whose centre of mass is at
/// `c` and whose rotational inertia about the centre of mass is `ic` (all in this frame):
/// `[[ic + m [c]x [c]x^T, m [c]x], [m [c]x^T, m 1]]`.
pub fn inertia(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Matrix6<f64> {
    let cx = skew(c);
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + cx * cx.transpose() * m));
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * m));
    out.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(cx.transpose() * m));
    out.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    out
}
