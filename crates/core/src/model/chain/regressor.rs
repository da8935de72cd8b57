//! The dynamics as linear functions of the bodies' inertial parameters: the regressors of the
//! momentum `p = M(q) q' = Y_p(q, q') pi`, of the paper's `H = G - C^T q' = Y_H(q, q') pi` (the
//! GMO's `beta`) and of the inverse dynamics `tau = Y(q, q', q'') pi`.
//!
//! `pi` holds ten standard parameters per body, in Pinocchio's order (`toDynamicParameters`):
//! `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`, with `c` the centre of mass
//! and `I` the rotational inertia about the body frame's origin, both in the body's axes
//! (`I = I_c + m ([c]x)^T [c]x`). A body's spatial inertia in the root frame is linear in its
//! ten parameters: `I_b = sum_j pi_bj E_bj`, with `E_bj` the root-frame spatial inertia of the
//! unit parameter `j` (rotated by `R_b`, shifted to the root's origin by `p_b`; not a physical
//! body). Every algorithm of [`super`] is linear in the `I_b`, so column `(b, j)` of a regressor
//! is that algorithm run with `E_bj` as the only body:
//!
//! * `Y_p[i, bj] = S_i . (E_bj v_b)` (from `F_i = S_i . h_i`, `h_i = sum_{b >= i} I_b v_b`);
//! * `Y_H[i, bj] = S_i . (E_bj a_0) - S_i' . (E_bj v_b)` (from `H_i = G_i - S_i' . h_i`);
//! * `Y[i, bj] = S_i . (E_bj a_b + v_b x* E_bj v_b)` (RNEA), for `i <= b` and zero beyond.
//!
//! With `Mdot = C + C^T`, `p' + H = tau` along any motion: `Y = dY_p/dt + Y_H` (tested).

use nalgebra::{Matrix3, Vector3, Vector6};

use super::super::spatial::*;
use super::*;
use crate::{Real, Vector};

/// Standard inertial parameters per body.
pub const BODY_PARAMETERS: usize = 10;

/// The three regressors at one state, one column per parameter: `momentum[b][j]` is the
/// column `Y_p[:, 10 b + j]` (a vector over the joints), and so on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Regressors<const N: usize, T = f64> {
    /// `Y_p`: `p = M q' = sum Y_p pi`.
    pub momentum: [[Vector<N, T>; BODY_PARAMETERS]; N],
    /// `Y_H`: `H = G - C^T q' = sum Y_H pi`.
    pub bias: [[Vector<N, T>; BODY_PARAMETERS]; N],
    /// `Y`: `tau = M q'' + C q' + G = sum Y pi` (zero when `q''` was not given).
    pub torque: [[Vector<N, T>; BODY_PARAMETERS]; N],
}

/// A symmetric 3x3 with a one (both ones off the diagonal) at `(a, b)`.
fn unit_symmetric<T: Real>(a: usize, b: usize) -> Matrix3<T> {
    let mut e = Matrix3::zeros();
    e[(a, b)] = T::one();
    e[(b, a)] = T::one();
    e
}

/// Where each inertia entry of Pinocchio's order sits: xx, xy, yy, xz, yz, zz.
const INERTIA_ENTRIES: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

impl<T: Real> Link<T> {
    /// The body's ten standard parameters (see the module doc).
    pub fn parameters(&self) -> [T; BODY_PARAMETERS] {
        let i = SpatialInertia::new(self.mass, &self.com, &self.inertia);
        let mut p = [T::zero(); BODY_PARAMETERS];
        p[0] = i.m;
        p[1..4].copy_from_slice(i.h.as_slice());
        for (k, &(a, b)) in INERTIA_ENTRIES.iter().enumerate() {
            p[4 + k] = i.ib[(a, b)];
        }
        p
    }

    /// The same joint carrying the body of parameters `p`: mass `p[0]`, centre of mass
    /// `p[1..4] / p[0]` (the origin for a massless body) and the rotational inertia about it,
    /// `I - m ([c]x)^T [c]x`. Not checked here: [`Chain::new`] refuses what is not physical.
    pub fn with_parameters(&self, p: &[T; BODY_PARAMETERS]) -> Self {
        let m = p[0];
        let h = Vector3::new(p[1], p[2], p[3]);
        let c = if m > T::zero() {
            h / m
        } else {
            Vector3::zeros()
        };
        let mut io = Matrix3::zeros();
        for (k, &(a, b)) in INERTIA_ENTRIES.iter().enumerate() {
            io[(a, b)] = p[4 + k];
            io[(b, a)] = p[4 + k];
        }
        // I_c = I_o - m (|c|^2 1 - c c^T)
        let shift = (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
        Self {
            com: c,
            inertia: io - shift,
            mass: m,
            ..*self
        }
    }
}

impl<T: Real, const N: usize> Chain<N, T> {
    /// Every body's ten standard parameters, root to tip.
    pub fn parameters(&self) -> [[T; BODY_PARAMETERS]; N] {
        core::array::from_fn(|b| self.links[b].parameters())
    }

    /// The same chain with every body's parameters replaced (checked as [`Chain::new`] checks).
    pub fn with_parameters(&self, p: &[[T; BODY_PARAMETERS]; N]) -> Result<Self, ChainError> {
        let links = core::array::from_fn(|b| self.links[b].with_parameters(&p[b]));
        Chain::new(links, self.gravity)
    }

    /// The regressors at `(q, q')`, and the torque regressor at `q''` (zero if `qdd` is `None`).
    pub fn regressors(
        &self,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        qdd: Option<&Vector<N, T>>,
    ) -> Regressors<N, T> {
        let zero = [[Vector::<N, T>::zeros(); BODY_PARAMETERS]; N];
        let mut out = Regressors {
            momentum: zero,
            bias: zero,
            torque: zero,
        };
        let mut s = [Vector6::<T>::zeros(); N];
        let mut rot = [Matrix3::<T>::identity(); N];
        let mut pos = [Vector3::<T>::zeros(); N];
        self.walk(q, &Self::sincos(q), |i, si, _, r, p| {
            s[i] = *si;
            rot[i] = *r;
            pos[i] = *p;
        });
        let a0 = self.base_acceleration();
        let (mut v, mut a) = (Vector6::zeros(), a0);
        let (mut vb, mut ab, mut s_dot) = ([Vector6::zeros(); N], [a0; N], [Vector6::zeros(); N]);
        for i in 0..N {
            v += s[i] * qd[i];
            s_dot[i] = cross_motion(&v, &s[i]);
            if let Some(qdd) = qdd {
                a += s[i] * qdd[i] + s_dot[i] * qd[i];
            }
            vb[i] = v;
            ab[i] = a;
        }
        for b in 0..N {
            for j in 0..BODY_PARAMETERS {
                let e = unit_inertia(j, &rot[b], &pos[b]);
                let (ev, ea0) = (e.mul(&vb[b]), e.mul(&a0));
                let f = e.mul(&ab[b]) + cross_force(&vb[b], &ev);
                for i in 0..=b {
                    out.momentum[b][j][i] = s[i].dot(&ev);
                    out.bias[b][j][i] = s[i].dot(&ea0) - s_dot[i].dot(&ev);
                    if qdd.is_some() {
                        out.torque[b][j][i] = s[i].dot(&f);
                    }
                }
            }
        }
        out
    }
}

/// `E_bj`: the root-frame spatial inertia of parameter `j` of a body whose frame sits at `p`
/// with axes `r`, about the root's origin.
fn unit_inertia<T: Real>(j: usize, r: &Matrix3<T>, p: &Vector3<T>) -> SpatialInertia<T> {
    let mut e = SpatialInertia::zero();
    match j {
        0 => e.m = T::one(),
        1..=3 => e.h = Vector3::new(r[(0, j - 1)], r[(1, j - 1)], r[(2, j - 1)]),
        _ => {
            let (a, b) = INERTIA_ENTRIES[j - 4];
            // An off-diagonal parameter sits at (a, b) and (b, a).
            e.ib = congruence(r, &unit_symmetric(a, b));
        }
    }
    // About the root's origin: the parallel-axis shift by the body frame's position.
    shift_inertia(&mut e, p);
    e
}
