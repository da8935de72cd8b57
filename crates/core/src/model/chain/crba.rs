//! The inertia matrix by the composite-rigid-body algorithm, composite inertias carried in
//! each body's own frame.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::super::spatial::*;
use super::walk::*;
use super::*;
use crate::{Matrix, Real, Vector};

impl<T: Real, const N: usize> Chain<N, T> {
    /// The mass matrix by the composite-rigid-body algorithm, `M_ij = S_i . (Ic_j S_j)` for
    /// `i <= j`, with the composite inertias summed in the bodies' own frames.
    ///
    /// `Ic_j` is carried in body `j`'s frame, where body `j`'s inertia `I_j` is a constant:
    /// `Ic_{j-1} = I_{j-1} + X_j Ic_j`, with `X_j` joint `j`'s motion and origin (tip to root).
    /// For the usual URDF joint (an axis and an origin rotation along coordinate axes, an origin
    /// offset along one) each step is two plane rotations and a one-axis shift, cheaper than
    /// turning every body inertia into the root frame (`R I R^T`). In body `j`'s frame `S_j` is
    /// the axis, so `Ic_j S_j` is a column of `Ic_j` and `M_jj` one of its entries; turned into
    /// the root frame with body `j`'s pose, `Ic_j S_j` is dotted with `S_0 .. S_{j-1}`.
    ///
    /// The forward walk (twists and poses, root to tip) and the composite inertias (tip to root,
    /// needing only the joints' sines and cosines) run in one loop, so that the processor
    /// overlaps the two chains of dependent products.
    pub fn crba(&self, q: &Vector<N, T>) -> Matrix<N, T> {
        let sincos = Self::sincos(q);
        let mut s = [Vector6::zeros(); N];
        let mut pose = [(Matrix3::zeros(), Vector3::zeros()); N];
        let mut ic = [SpatialInertia::zero(); N];
        let mut acc = match self.fixed.last() {
            Some(last) => last.body,
            None => return Matrix::zeros(),
        };
        // Two independent chains of dependent products in one loop, so that they overlap: the
        // walk root to tip, and the composite inertias tip to root (they need only the sines
        // and cosines).
        self.walk(q, &sincos, |k, sk, _, rot, pos| {
            s[k] = *sk;
            pose[k] = (*rot, *pos);
            let j = N - 1 - k;
            ic[j] = acc;
            if j > 0 {
                self.carry_to_parent_frame(j, &mut acc, sincos[j], q[j]);
                acc.accumulate(&self.fixed[j - 1].body);
            }
        });
        // Column `j` from `Ic_j S_j` turned into the root frame, tip first: the order in which
        // the composite inertias are ready.
        let mut m = Matrix::<N, T>::zeros();
        for j in (0..N).rev() {
            let (n, f, diagonal) = self.own_frame_force(j, &ic[j]);
            m[(j, j)] = diagonal + self.armature[j];
            if j == 0 {
                continue;
            }
            let (rot, pos) = &pose[j];
            let f = mat_vec(rot, &f);
            let n = mat_vec(rot, &n) + pos.cross(&f);
            let f = Vector6::new(n[0], n[1], n[2], f[0], f[1], f[2]);
            for i in 0..j {
                let v = s[i].dot(&f);
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        m
    }

    /// `Ic S_j` for body `j`'s composite inertia `ic` and joint twist, in body `j`'s frame,
    /// where the twist is `(axis, 0)` (revolute) or `(0, axis)` (prismatic): moment, force, and
    /// `M_jj = S_j . (Ic S_j)`.
    #[inline(always)]
    pub(super) fn own_frame_force(
        &self,
        j: usize,
        ic: &SpatialInertia<T>,
    ) -> (Vector3<T>, Vector3<T>, T) {
        let f = &self.fixed[j];
        let (ib, h) = (&ic.ib, &ic.h);
        match (self.links[j].kind, f.aligned) {
            (JointKind::Revolute, Some((c, sign))) => {
                // (ib e_c, e_c x h), times the sign, and ib_cc. (Built whole: a vector written
                // entry by entry at run-time indices and read back at once stalls store
                // forwarding.)
                let z = T::zero();
                let force = match c {
                    0 => Vector3::new(z, -h[2], h[1]),
                    1 => Vector3::new(h[2], z, -h[0]),
                    _ => Vector3::new(-h[1], h[0], z),
                };
                (signed_column(ib, c, sign), force * sign, ib[(c, c)])
            }
            (JointKind::Revolute, None) => {
                let n = mat_vec(ib, &f.axis);
                (n, f.axis.cross(h), f.axis.dot(&n))
            }
            (JointKind::Prismatic, _) => {
                let force = f.axis * ic.m;
                (h.cross(&f.axis), force, f.axis.dot(&force))
            }
        }
    }

    /// `ic`, given in body `j`'s frame, in body `j - 1`'s frame: through joint `j`'s motion
    /// (`(sin, cos)` of `q_j`, or the translation by `q_j`), then its origin's rotation and offset.
    #[inline(always)]
    pub(super) fn carry_to_parent_frame(
        &self,
        j: usize,
        ic: &mut SpatialInertia<T>,
        (sn, cs): (T, T),
        q: T,
    ) {
        let f = &self.fixed[j];
        match (self.links[j].kind, f.aligned) {
            (JointKind::Revolute, Some((c, sign))) => {
                rotate_inertia_about_axis(ic, c, &Planar::new(cs, sn * sign))
            }
            (JointKind::Revolute, None) => rotate_inertia(
                ic,
                &(Matrix3::identity() + f.k * sn + f.k2 * (T::one() - cs)),
            ),
            (JointKind::Prismatic, _) => shift_inertia(ic, &(f.axis * q)),
        }
        match f.rot {
            OriginRotation::Identity => {}
            OriginRotation::Axis { c, angle } => rotate_inertia_about_axis(ic, c, &angle),
            OriginRotation::General(r) => rotate_inertia(ic, &r),
        }
        match f.trans {
            Offset::Zero => {}
            Offset::Axis(c, d) => shift_inertia_along_axis(ic, c, d),
            Offset::General(p) => shift_inertia(ic, &p),
        }
    }

    /// The tick's `M` from its root-frame twists and body inertias (already there for the other
    /// terms): the CRBA's backward pass, summing `Ic_j` and filling column `j` with
    /// `S_i . (Ic_j S_j)`, `i <= j`.
    pub(super) fn crba_at(&self, k: &ChainKinematics<N, T>) -> Matrix<N, T> {
        let (s, body) = (&k.s, &k.body);
        let mut m = Matrix::<N, T>::zeros();
        let mut ic = SpatialInertia::zero();
        for j in (0..N).rev() {
            ic.accumulate(&body[j]);
            let f = ic.mul(&s[j]);
            for i in 0..=j {
                let v = s[i].dot(&f);
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
            m[(j, j)] += self.armature[j];
        }
        m
    }

    /// Composite inertias `Ic_i = sum_{b >= i} I_b`.
    pub(super) fn composite(k: &ChainKinematics<N, T>) -> [SpatialInertia<T>; N] {
        let mut ic = k.body;
        for i in (0..N.saturating_sub(1)).rev() {
            let next = ic[i + 1];
            ic[i].accumulate(&next);
        }
        ic
    }
}
