//! `M'` and the Christoffel Coriolis matrix `C` from the closed-form `dM/dq_k`.

use nalgebra::{Matrix3, Vector6};

use super::super::spatial::*;
use super::*;
use crate::{Matrix, Real, Vector};

impl<T: Real, const N: usize> Chain<N, T> {
    /// `M` and `M'` in `O(n^2)` from kinematics with velocities: with `v_j` the twist of body
    /// `j`, `S_j' = v_j x S_j`, and the rate of each body inertia under its own motion
    /// (`m' = 0`, `h' = m (v_O + w x c)`, `ib' = [w] ic - ic [w] + m (2 c.c' 1 - c' c^T - c c'^T)`),
    /// summed into composite rates `Bc_j`: `M'_ij = S_i'.(Ic_j S_j) + S_i.(Bc_j S_j + Ic_j S_j')`
    /// for `i <= j`.
    pub(super) fn mass_and_rate_at(
        &self,
        k: &ChainKinematics<N, T>,
    ) -> (Matrix<N, T>, Matrix<N, T>) {
        let mut ic = k.body;
        let mut rate = [SpatialInertia::zero(); N];
        let two = T::of(2.0);
        for b in 0..N {
            let v = &k.v[b];
            let (w, v_o) = (
                v.fixed_rows::<3>(0).into_owned(),
                v.fixed_rows::<3>(3).into_owned(),
            );
            let (m, c) = (self.links[b].mass, k.com[b]);
            let c_dot = v_o + w.cross(&c);
            let i_c = ic[b].ib - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
            let wx = skew(&w);
            let ib_dot = wx * i_c - i_c * wx
                + (Matrix3::identity() * (two * c.dot(&c_dot))
                    - c_dot * c.transpose()
                    - c * c_dot.transpose())
                    * m;
            rate[b] = SpatialInertia {
                m: T::zero(),
                h: c_dot * m,
                ib: ib_dot,
            };
        }
        for j in (0..N.saturating_sub(1)).rev() {
            let (next, next_rate) = (ic[j + 1], rate[j + 1]);
            ic[j].accumulate(&next);
            rate[j].accumulate(&next_rate);
        }
        let mut m = Matrix::<N, T>::zeros();
        let mut m_dot = Matrix::<N, T>::zeros();
        for j in 0..N {
            let f = ic[j].mul(&k.s[j]);
            let g = rate[j].mul(&k.s[j]) + ic[j].mul(&k.s_dot[j]);
            for i in 0..=j {
                m[(i, j)] = k.s[i].dot(&f);
                m[(j, i)] = m[(i, j)];
                m_dot[(i, j)] = k.s_dot[i].dot(&f) + k.s[i].dot(&g);
                m_dot[(j, i)] = m_dot[(i, j)];
            }
            m[(j, j)] += self.armature[j];
        }
        (m, m_dot)
    }

    /// `dM/dq_k` for every `k`, from one forward-kinematics pass. With `x[k][i] = S_k x S_i` and
    /// `y[k][j] = Ic_k S_j`, and `m . (s x* f) = -(s x m) . f`:
    /// `dM_ij/dq_k = -x[k][i] . y[j][j]` for `i <= k < j`, and
    /// `-x[k][i] . y[k][j] - y[k][i] . x[k][j]` for `k >= j >= i`.
    pub(super) fn mass_matrix_gradient(&self, k: &ChainKinematics<N, T>) -> [Matrix<N, T>; N] {
        let ic = Self::composite(k);
        let mut x = [[Vector6::zeros(); N]; N];
        let mut y = [[Vector6::zeros(); N]; N];
        for kk in 0..N {
            for i in 0..=kk {
                x[kk][i] = cross_motion(&k.s[kk], &k.s[i]);
                y[kk][i] = ic[kk].mul(&k.s[i]);
            }
        }
        let mut out = [Matrix::<N, T>::zeros(); N];
        for (kk, dm) in out.iter_mut().enumerate() {
            for j in 0..N {
                for i in 0..=j.min(kk) {
                    let value = if kk < j {
                        -x[kk][i].dot(&y[j][j])
                    } else {
                        -x[kk][i].dot(&y[kk][j]) - y[kk][i].dot(&x[kk][j])
                    };
                    dm[(i, j)] = value;
                    dm[(j, i)] = value;
                }
            }
        }
        out
    }

    /// The Coriolis matrix from the Christoffel symbols (see the module doc).
    pub fn coriolis(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        let k = self.kinematics(q);
        let dm = self.mass_matrix_gradient(&k);
        let mut m_dot = Matrix::<N, T>::zeros();
        for (kk, d) in dm.iter().enumerate() {
            m_dot += d * qd[kk];
        }
        // C_ij = 1/2 (M'_ij + sum_k (dM_ik/dq_j - dM_jk/dq_i) q'_k)
        Matrix::<N, T>::from_fn(|i, j| {
            let mut c = m_dot[(i, j)];
            for kk in 0..N {
                c += (dm[j][(i, kk)] - dm[i][(j, kk)]) * qd[kk];
            }
            c * T::of(0.5)
        })
    }
}
