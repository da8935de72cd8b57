//! Forward kinematics of a chain: the links' constant parts in the form the walk uses, the
//! joint rotations and origins, and the pass root to tip (twists, centres of mass, inertias).

use nalgebra::{Matrix3, Vector3, Vector6};

use super::super::spatial::*;
use super::*;
use crate::{Real, Vector};

/// What never changes in a link, precomputed: origin as a rotation matrix and translation, the
/// axis with its cross-product matrix and its square (Rodrigues' formula), the body inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Fixed<T> {
    /// The origin's rotation.
    pub(super) rot: OriginRotation<T>,
    /// The origin's translation, in the parent's frame.
    pub(super) trans: Offset<T>,
    pub(super) axis: Vector3<T>,
    pub(super) k: Matrix3<T>,
    pub(super) k2: Matrix3<T>,
    /// `Some((c, sign))` when the axis is `sign` times coordinate axis `c` (most URDF joints):
    /// the joint rotation then touches two columns only.
    pub(super) aligned: Option<(usize, T)>,
    /// The body's spatial inertia about its own frame's origin, in its own axes.
    pub(super) body: SpatialInertia<T>,
}

/// The translation of a joint origin, in the cheapest exact form: most URDF origins (and every
/// Denavit-Hartenberg one) move along one axis of the parent's frame, or not at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Offset<T> {
    Zero,
    /// Along coordinate axis `c`, by this distance.
    Axis(usize, T),
    General(Vector3<T>),
}

impl<T: Real> Offset<T> {
    pub(super) fn of(p: &Vector3<T>) -> Self {
        let nonzero: usize = p.iter().filter(|x| **x != T::zero()).count();
        match nonzero {
            0 => Offset::Zero,
            1 => {
                let c = (0..3).find(|&c| p[c] != T::zero()).unwrap_or(0);
                Offset::Axis(c, p[c])
            }
            _ => Offset::General(*p),
        }
    }

    /// `rot * p`.
    #[inline(always)]
    pub(super) fn rotated(&self, rot: &Matrix3<T>) -> Vector3<T> {
        match *self {
            Offset::Zero => Vector3::zeros(),
            Offset::Axis(c, d) => signed_column(rot, c, d),
            Offset::General(p) => mat_vec(rot, &p),
        }
    }
}

/// The rotation of a joint origin, in the cheapest form that is exact to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum OriginRotation<T> {
    Identity,
    /// About coordinate axis `c`, by a constant angle (URDF `rpy` with a single non-zero angle,
    /// as in every Denavit-Hartenberg chain).
    Axis {
        c: usize,
        angle: Planar<T>,
    },
    General(Matrix3<T>),
}

impl<T: Real> OriginRotation<T> {
    pub(super) fn of(r: &Matrix3<T>) -> Self {
        if *r == Matrix3::identity() {
            return OriginRotation::Identity;
        }
        let zero = T::zero();
        for c in 0..3 {
            let (u, w) = ((c + 1) % 3, (c + 2) % 3);
            let planar = r[(c, c)] == T::one()
                && [r[(c, u)], r[(c, w)], r[(u, c)], r[(w, c)]] == [zero; 4]
                && r[(w, w)] == r[(u, u)]
                && r[(u, w)] == -r[(w, u)];
            if planar {
                return OriginRotation::Axis {
                    c,
                    angle: Planar::new(r[(u, u)], r[(w, u)]),
                };
            }
        }
        OriginRotation::General(*r)
    }
}

/// `rot * R(e_c, angle)` for a rotation about coordinate axis `c`: only the two other columns
/// change (6 products per column pair instead of a 27-product matrix multiplication). Each axis
/// has its own straight-line code (the column indices are constants).
#[inline(always)]
pub(super) fn rotate_about_axis<T: Real>(rot: &mut Matrix3<T>, c: usize, cos: T, sin: T) {
    match c {
        0 => rotate_columns::<T, 1, 2>(rot, cos, sin),
        1 => rotate_columns::<T, 2, 0>(rot, cos, sin),
        _ => rotate_columns::<T, 0, 1>(rot, cos, sin),
    }
}

#[inline(always)]
pub(super) fn rotate_columns<T: Real, const U: usize, const W: usize>(
    rot: &mut Matrix3<T>,
    cos: T,
    sin: T,
) {
    for r in 0..3 {
        let (u, w) = (rot[(r, U)], rot[(r, W)]);
        rot[(r, U)] = u * cos + w * sin;
        rot[(r, W)] = w * cos - u * sin;
    }
}

/// Column `c` of `rot`, times `sign` (or any factor).
#[inline(always)]
pub(super) fn signed_column<T: Real>(rot: &Matrix3<T>, c: usize, sign: T) -> Vector3<T> {
    match c {
        0 => Vector3::new(rot[(0, 0)], rot[(1, 0)], rot[(2, 0)]) * sign,
        1 => Vector3::new(rot[(0, 1)], rot[(1, 1)], rot[(2, 1)]) * sign,
        _ => Vector3::new(rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]) * sign,
    }
}

impl<T: Real> Fixed<T> {
    pub(super) fn of(l: &Link<T>) -> Self {
        let axis = l.axis.into_inner();
        let k = skew(&axis);
        let rot = *l.origin.rotation.to_rotation_matrix().matrix();
        let aligned = (0..3).find_map(|c| {
            let others = (0..3).filter(|&o| o != c).all(|o| axis[o] == T::zero());
            (others && axis[c].abs() == T::one()).then_some((c, axis[c]))
        });
        Self {
            rot: OriginRotation::of(&rot),
            trans: Offset::of(&l.origin.translation.vector),
            axis,
            k,
            k2: k * k,
            aligned,
            body: SpatialInertia::new(l.mass, &l.com, &l.inertia),
        }
    }
}

impl<T: Real, const N: usize> Chain<N, T> {
    /// Forward kinematics into `k`: twists, centres of mass and (if `inertias`) body inertias.
    pub(super) fn kinematics_into(
        &self,
        k: &mut ChainKinematics<N, T>,
        q: &Vector<N, T>,
        inertias: bool,
    ) {
        self.walk(q, &Self::sincos(q), |i, s, com, rot, _| {
            k.s[i] = *s;
            k.com[i] = *com;
            if inertias {
                k.body[i] = self.body_inertia(i, com, rot);
            }
        });
    }

    /// Body `i`'s spatial inertia in the root frame, from its centre of mass and rotation there.
    #[inline(always)]
    pub(super) fn body_inertia(
        &self,
        i: usize,
        com: &Vector3<T>,
        rot: &Matrix3<T>,
    ) -> SpatialInertia<T> {
        let l = &self.links[i];
        SpatialInertia::new(l.mass, com, &congruence(rot, &l.inertia))
    }

    /// Every joint's `(sin q_i, cos q_i)`. Computed together before a walk, the calls overlap
    /// (inside the walk they wait behind its products).
    #[inline(always)]
    pub(super) fn sincos(q: &Vector<N, T>) -> [(T, T); N] {
        core::array::from_fn(|i| q[i].sincos())
    }

    /// Forward kinematics, root to tip: calls `visit(i, S_i, c_i, R_i, p_i)` with body `i`'s
    /// unit joint twist, centre of mass, rotation and origin in the root frame.
    #[inline(always)]
    pub(super) fn walk(
        &self,
        q: &Vector<N, T>,
        sincos: &[(T, T); N],
        mut visit: impl FnMut(usize, &Vector6<T>, &Vector3<T>, &Matrix3<T>, &Vector3<T>),
    ) {
        let (mut rot, mut pos) = (Matrix3::<T>::identity(), Vector3::<T>::zeros());
        for i in 0..N {
            let (l, f) = (&self.links[i], &self.fixed[i]);
            // The joint frame, then the joint's own motion.
            pos += f.trans.rotated(&rot);
            match f.rot {
                OriginRotation::Identity => {}
                OriginRotation::Axis { c, angle } => {
                    rotate_about_axis(&mut rot, c, angle.cos, angle.sin)
                }
                OriginRotation::General(r) => rot *= r,
            }
            let a = match f.aligned {
                Some((c, sign)) => signed_column(&rot, c, sign),
                None => mat_vec(&rot, &f.axis),
            };
            let s = match l.kind {
                JointKind::Revolute => {
                    let v = pos.cross(&a);
                    let (sn, cs) = sincos[i];
                    match f.aligned {
                        Some((c, sign)) => rotate_about_axis(&mut rot, c, cs, sn * sign),
                        None => rot *= Matrix3::identity() + f.k * sn + f.k2 * (T::one() - cs),
                    }
                    Vector6::new(a[0], a[1], a[2], v[0], v[1], v[2])
                }
                JointKind::Prismatic => {
                    let z = T::zero();
                    pos += a * q[i];
                    Vector6::new(z, z, z, a[0], a[1], a[2])
                }
            };
            let com = pos + mat_vec(&rot, &l.com);
            visit(i, &s, &com, &rot, &pos);
        }
    }

    pub(super) fn kinematics(&self, q: &Vector<N, T>) -> ChainKinematics<N, T> {
        let mut k = ChainKinematics::zeros();
        self.kinematics_into(&mut k, q, true);
        k
    }

    /// Body twists `v_i` and `S_i' = v_i x S_i` into `k`.
    pub(super) fn velocities_into(k: &mut ChainKinematics<N, T>, qd: &Vector<N, T>) {
        let mut v = Vector6::zeros();
        for i in 0..N {
            v += k.s[i] * qd[i];
            k.v[i] = v;
            k.s_dot[i] = cross_motion(&v, &k.s[i]);
        }
    }

    /// The unit joint twists and body inertias in the root frame, and nothing else (RNEA needs
    /// no more, and skips filling a whole [`ChainKinematics`]).
    pub(super) fn twists_and_inertias(
        &self,
        q: &Vector<N, T>,
    ) -> ([Vector6<T>; N], [SpatialInertia<T>; N]) {
        let mut s = [Vector6::zeros(); N];
        let mut body = [SpatialInertia::zero(); N];
        self.walk(q, &Self::sincos(q), |i, si, com, rot, _| {
            s[i] = *si;
            body[i] = self.body_inertia(i, com, rot);
        });
        (s, body)
    }
}
