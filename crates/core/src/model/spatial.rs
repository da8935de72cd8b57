//! Spatial (6D) vectors in one fixed frame, Featherstone's convention: a motion
//! `m = (omega, v_O)` (angular velocity, then the velocity of the body point at the frame origin)
//! and a force `f = (n_O, f)` (moment about the origin, then force). Power is `m . f`.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::Real;

/// `r v` for a 3x3 matrix, written out (nalgebra's generic product is slower at this size).
#[inline(always)]
pub fn mat_vec<T: Real>(r: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        r[(0, 0)] * v[0] + r[(0, 1)] * v[1] + r[(0, 2)] * v[2],
        r[(1, 0)] * v[0] + r[(1, 1)] * v[1] + r[(1, 2)] * v[2],
        r[(2, 0)] * v[0] + r[(2, 1)] * v[1] + r[(2, 2)] * v[2],
    )
}

/// `[a]x`, the cross-product matrix.
#[inline]
pub fn skew<T: Real>(a: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -a[2], a[1], a[2], z, -a[0], -a[1], a[0], z)
}

#[inline]
fn split<T: Real>(m: &Vector6<T>) -> (Vector3<T>, Vector3<T>) {
    (
        m.fixed_rows::<3>(0).into_owned(),
        m.fixed_rows::<3>(3).into_owned(),
    )
}

#[inline]
fn join<T: Real>(a: Vector3<T>, b: Vector3<T>) -> Vector6<T> {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

/// Motion cross motion, `m x n = (w x wn, w x vn + v x wn)`.
#[inline]
pub fn cross_motion<T: Real>(m: &Vector6<T>, n: &Vector6<T>) -> Vector6<T> {
    let ((w, v), (wn, vn)) = (split(m), split(n));
    join(w.cross(&wn), w.cross(&vn) + v.cross(&wn))
}

/// Motion cross force, `m x* f = (w x n + v x f, w x f)`.
#[inline]
pub fn cross_force<T: Real>(m: &Vector6<T>, f: &Vector6<T>) -> Vector6<T> {
    let ((w, v), (n, fl)) = (split(m), split(f));
    join(w.cross(&n) + v.cross(&fl), w.cross(&fl))
}

/// A spatial inertia about the frame origin, stored compactly: mass `m`, first moment
/// `h = m c` and rotational inertia about the origin `ib = ic + m [c]x [c]x^T`, that is the matrix
/// `[[ib, [h]x], [[h]x^T, m 1]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia<T = f64> {
    /// Mass \[kg\].
    pub m: T,
    /// First moment of mass `m c` [kg m].
    pub h: Vector3<T>,
    /// Rotational inertia about the origin [kg m^2].
    pub ib: Matrix3<T>,
}

impl<T: Real> SpatialInertia<T> {
    /// No body.
    #[inline]
    pub fn zero() -> Self {
        Self {
            m: T::zero(),
            h: Vector3::zeros(),
            ib: Matrix3::zeros(),
        }
    }

    /// A body of mass `m` with centre of mass `c` and rotational inertia `ic` about it.
    #[inline]
    pub fn new(m: T, c: &Vector3<T>, ic: &Matrix3<T>) -> Self {
        // ib = ic + m (|c|^2 1 - c c^T)
        let h = c * m;
        let (xx, yy, zz) = (h[0] * c[0], h[1] * c[1], h[2] * c[2]);
        let (xy, xz, yz) = (h[0] * c[1], h[0] * c[2], h[1] * c[2]);
        let ib = Matrix3::new(
            ic[(0, 0)] + yy + zz,
            ic[(0, 1)] - xy,
            ic[(0, 2)] - xz,
            ic[(1, 0)] - xy,
            ic[(1, 1)] + xx + zz,
            ic[(1, 2)] - yz,
            ic[(2, 0)] - xz,
            ic[(2, 1)] - yz,
            ic[(2, 2)] + xx + yy,
        );
        Self { m, h, ib }
    }

    /// Adds another body to this one, in place.
    #[inline]
    pub fn accumulate(&mut self, o: &Self) {
        self.m += o.m;
        self.h += o.h;
        self.ib += o.ib;
    }

    /// The union of two bodies.
    #[inline]
    pub fn add(&self, o: &Self) -> Self {
        Self {
            m: self.m + o.m,
            h: self.h + o.h,
            ib: self.ib + o.ib,
        }
    }

    /// The momentum `I v` of motion `v`: `(ib w + h x v, m v - h x w)`.
    #[inline]
    pub fn mul(&self, v: &Vector6<T>) -> Vector6<T> {
        let (w, lin) = split(v);
        join(
            mat_vec(&self.ib, &w) + self.h.cross(&lin),
            lin * self.m - self.h.cross(&w),
        )
    }

    /// The 6x6 matrix.
    #[inline]
    pub fn matrix(&self) -> Matrix6<T> {
        let hx = skew(&self.h);
        let mut out = Matrix6::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.ib);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&hx);
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx.transpose());
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * self.m));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_inertia_equals_the_6x6_form() {
        let c = Vector3::<f64>::new(0.3, -0.1, 0.2);
        let ic = Matrix3::new(0.2, 0.01, 0.0, 0.01, 0.3, 0.02, 0.0, 0.02, 0.1);
        let i = SpatialInertia::new(2.0, &c, &ic);
        let cx = skew(&c);
        let mut full = Matrix6::zeros();
        full.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(ic + cx * cx.transpose() * 2.0));
        full.fixed_view_mut::<3, 3>(0, 3).copy_from(&(cx * 2.0));
        full.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(cx.transpose() * 2.0));
        full.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 2.0));
        assert!((i.matrix() - full).amax() < 1e-15);
        let v = Vector6::new(0.1, -0.4, 0.7, 1.0, 0.2, -0.3);
        assert!((i.mul(&v) - full * v).amax() < 1e-15);
        // Power: m . (s x* f) = -(s x m) . f
        let s = Vector6::new(0.3, 0.1, -0.2, 0.5, -0.5, 0.1);
        let f = full * v;
        assert!((v.dot(&cross_force(&s, &f)) + cross_motion(&s, &v).dot(&f)).abs() < 1e-15);
    }
}
