//! Inverse dynamics by the recursive Newton-Euler algorithm, and gravity (RNEA at rest).

use nalgebra::{Isometry3, Vector3, Vector6};

use super::super::spatial::*;
use super::*;
use crate::{Real, Vector};

impl<T: Real, const N: usize> Chain<N, T> {
    /// The linear part of the base acceleration that stands for gravity, `a_0 = (0, -g)`.
    pub(super) fn base_acceleration(&self) -> Vector6<T> {
        let (z, g) = (T::zero(), self.gravity);
        Vector6::new(z, z, z, -g[0], -g[1], -g[2])
    }

    /// Inverse dynamics (RNEA): `tau = M q'' + C q' + G`.
    pub fn rnea(&self, q: &Vector<N, T>, qd: &Vector<N, T>, qdd: &Vector<N, T>) -> Vector<N, T> {
        let (s, body) = self.twists_and_inertias(q);
        self.rnea_from(&s, &body, qd, qdd)
    }

    pub(super) fn rnea_at(
        &self,
        k: &ChainKinematics<N, T>,
        qd: &Vector<N, T>,
        qdd: &Vector<N, T>,
    ) -> Vector<N, T> {
        self.rnea_from(&k.s, &k.body, qd, qdd)
    }

    /// RNEA from the twists and body inertias.
    pub(super) fn rnea_from(
        &self,
        s: &[Vector6<T>; N],
        body: &[SpatialInertia<T>; N],
        qd: &Vector<N, T>,
        qdd: &Vector<N, T>,
    ) -> Vector<N, T> {
        let mut v = Vector6::zeros();
        let mut a = self.base_acceleration();
        let mut f = [Vector6::zeros(); N];
        for i in 0..N {
            v += s[i] * qd[i];
            a += s[i] * qdd[i] + cross_motion(&v, &s[i]) * qd[i];
            f[i] = body[i].mul(&a) + cross_force(&v, &body[i].mul(&v));
        }
        let mut tau = Vector::<N, T>::zeros();
        let mut total = Vector6::zeros();
        for i in (0..N).rev() {
            total += f[i];
            tau[i] = s[i].dot(&total) + self.armature[i] * qdd[i];
        }
        tau
    }

    /// Potential energy `V(q) = -sum_b m_b g . c_b(q)` \[J\], zero at the root origin; `G = dV/dq`.
    pub fn potential_energy(&self, q: &Vector<N, T>) -> T {
        // Deliberately through isometries and `Link::motion`, not the fast kinematics: the test
        // `G = dV/dq` then checks one forward kinematics against another.
        let mut pose = Isometry3::identity();
        let mut v = T::zero();
        for (i, l) in self.links.iter().enumerate() {
            pose = pose * l.origin * l.motion(q[i]);
            let c = pose * nalgebra::Point3::from(l.com);
            v -= l.mass * self.gravity.dot(&c.coords);
        }
        v
    }

    /// Gravity torque `G(q) = -S_i . sum_{b >= i} (c_b x m_b g, m_b g)`: RNEA at rest, which
    /// needs only masses and centres of mass.
    pub fn gravity_torque(&self, q: &Vector<N, T>) -> Vector<N, T> {
        let mut s = [Vector6::zeros(); N];
        let mut com = [Vector3::zeros(); N];
        self.walk(q, &Self::sincos(q), |i, si, ci, _, _| {
            s[i] = *si;
            com[i] = *ci;
        });
        self.gravity_from(&s, &com)
    }

    pub(super) fn gravity_at(&self, k: &ChainKinematics<N, T>) -> Vector<N, T> {
        self.gravity_from(&k.s, &k.com)
    }

    /// `G` from the twists and centres of mass.
    pub(super) fn gravity_from(&self, s: &[Vector6<T>; N], com: &[Vector3<T>; N]) -> Vector<N, T> {
        let mut tau = Vector::<N, T>::zeros();
        let mut w = Vector6::zeros();
        for i in (0..N).rev() {
            let f = self.gravity * self.links[i].mass;
            let n = com[i].cross(&f);
            w += Vector6::new(n[0], n[1], n[2], f[0], f[1], f[2]);
            tau[i] = -s[i].dot(&w);
        }
        tau
    }
}
