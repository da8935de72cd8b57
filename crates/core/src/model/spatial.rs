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

// The 3x3 kernels of the chain's algorithms: rotating and shifting a spatial inertia.

/// `R I R^T` for a symmetric `I`, computing the six distinct entries only.
#[inline]
pub(crate) fn congruence<T: Real>(r: &Matrix3<T>, i: &Matrix3<T>) -> Matrix3<T> {
    // a = r i, row by row: a[p] = i r[p] (i symmetric).
    let row = |p: usize| mat_vec(i, &Vector3::new(r[(p, 0)], r[(p, 1)], r[(p, 2)]));
    let (a0, a1, a2) = (row(0), row(1), row(2));
    let a = Matrix3::new(
        a0[0], a0[1], a0[2], a1[0], a1[1], a1[2], a2[0], a2[1], a2[2],
    );
    let e =
        |p: usize, q: usize| a[(p, 0)] * r[(q, 0)] + a[(p, 1)] * r[(q, 1)] + a[(p, 2)] * r[(q, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A spatial inertia given in a frame's axes, in the axes of its parent frame rotated from it by
/// `R`: `R ib R^T`, `R h`.
#[inline(always)]
pub(crate) fn rotate_inertia<T: Real>(ic: &mut SpatialInertia<T>, r: &Matrix3<T>) {
    ic.ib = congruence(r, &ic.ib);
    ic.h = mat_vec(r, &ic.h);
}

/// A plane rotation's angle, with the products that rotating a symmetric matrix by it uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Planar<T> {
    pub(crate) cos: T,
    pub(crate) sin: T,
    /// `sin^2`, `cos sin`, `2 cos sin` and `cos^2 - sin^2`.
    pub(crate) ss: T,
    pub(crate) cs: T,
    pub(crate) cs2: T,
    pub(crate) c2: T,
}

impl<T: Real> Planar<T> {
    #[inline(always)]
    pub(crate) fn new(cos: T, sin: T) -> Self {
        let (ss, cs) = (sin * sin, cos * sin);
        Self {
            cos,
            sin,
            ss,
            cs,
            cs2: cs + cs,
            c2: cos * cos - ss,
        }
    }
}

/// [`rotate_inertia`] for `R` the rotation about coordinate axis `c` by `angle`: only row and
/// column `c` (a plane rotation) and the other 2x2 block change.
#[inline(always)]
pub(crate) fn rotate_inertia_about_axis<T: Real>(
    ic: &mut SpatialInertia<T>,
    c: usize,
    angle: &Planar<T>,
) {
    match c {
        0 => rotate_inertia_planar::<T, 0, 1, 2>(ic, angle),
        1 => rotate_inertia_planar::<T, 1, 2, 0>(ic, angle),
        _ => rotate_inertia_planar::<T, 2, 0, 1>(ic, angle),
    }
}

#[inline(always)]
pub(crate) fn rotate_inertia_planar<T: Real, const C: usize, const U: usize, const W: usize>(
    ic: &mut SpatialInertia<T>,
    p: &Planar<T>,
) {
    let ib = &mut ic.ib;
    let (cu, cw) = (ib[(C, U)], ib[(C, W)]);
    let (cu, cw) = (p.cos * cu - p.sin * cw, p.sin * cu + p.cos * cw);
    // [[a, b], [b, d]] -> R [[a, b], [b, d]] R^T: a - y, d + y with
    // y = a - (c^2 a - 2 c s b + s^2 d) = s^2 (a - d) + 2 c s b, and c s (a - d) + (c^2 - s^2) b.
    let (a, b, d) = (ib[(U, U)], ib[(U, W)], ib[(W, W)]);
    let diff = a - d;
    let y = diff * p.ss + b * p.cs2;
    let b = diff * p.cs + b * p.c2;
    ib[(U, U)] = a - y;
    ib[(W, W)] = d + y;
    ib[(U, W)] = b;
    ib[(W, U)] = b;
    ib[(C, U)] = cu;
    ib[(U, C)] = cu;
    ib[(C, W)] = cw;
    ib[(W, C)] = cw;
    let (hu, hw) = (ic.h[U], ic.h[W]);
    ic.h[U] = p.cos * hu - p.sin * hw;
    ic.h[W] = p.sin * hu + p.cos * hw;
}

/// A spatial inertia about a frame's origin, about the origin of a parent frame with the same
/// axes in which that origin sits at `p`: with `h' = h + m p`,
/// `ib' = ib + 2 (p.h) 1 - (h p^T + p h^T) + m (|p|^2 1 - p p^T)`
/// `= ib + p.(h + h') 1 - (h' p^T + p h^T)`.
#[inline(always)]
pub(crate) fn shift_inertia<T: Real>(ic: &mut SpatialInertia<T>, p: &Vector3<T>) {
    let h = ic.h;
    let h2 = h + p * ic.m;
    let t = p.dot(&(h + h2));
    let ib = &mut ic.ib;
    let e = |k: usize, l: usize| h2[k] * p[l] + p[k] * h[l];
    let (xy, xz, yz) = (
        ib[(0, 1)] - e(0, 1),
        ib[(0, 2)] - e(0, 2),
        ib[(1, 2)] - e(1, 2),
    );
    ib[(0, 0)] += t - e(0, 0);
    ib[(1, 1)] += t - e(1, 1);
    ib[(2, 2)] += t - e(2, 2);
    (ib[(0, 1)], ib[(1, 0)]) = (xy, xy);
    (ib[(0, 2)], ib[(2, 0)]) = (xz, xz);
    (ib[(1, 2)], ib[(2, 1)]) = (yz, yz);
    ic.h = h2;
}

/// [`shift_inertia`] for `p = d e_c`: only the two other diagonal entries and row `c` change.
#[inline(always)]
pub(crate) fn shift_inertia_along_axis<T: Real>(ic: &mut SpatialInertia<T>, c: usize, d: T) {
    match c {
        0 => shift_inertia_axis::<T, 0, 1, 2>(ic, d),
        1 => shift_inertia_axis::<T, 1, 2, 0>(ic, d),
        _ => shift_inertia_axis::<T, 2, 0, 1>(ic, d),
    }
}

#[inline(always)]
pub(crate) fn shift_inertia_axis<T: Real, const C: usize, const U: usize, const W: usize>(
    ic: &mut SpatialInertia<T>,
    d: T,
) {
    let h = ic.h;
    // (The composite mass is known early: m d and m d^2 wait for nothing.)
    let md = ic.m * d;
    let hc = h[C] + md;
    let t = (h[C] + h[C]) * d + md * d;
    ic.ib[(U, U)] += t;
    ic.ib[(W, W)] += t;
    let (cu, cw) = (ic.ib[(C, U)] - d * h[U], ic.ib[(C, W)] - d * h[W]);
    ic.ib[(C, U)] = cu;
    ic.ib[(U, C)] = cu;
    ic.ib[(C, W)] = cw;
    ic.ib[(W, C)] = cw;
    ic.h[C] = hc;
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
