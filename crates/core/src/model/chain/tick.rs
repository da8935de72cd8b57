//! The tick-level recursions of [`RobotModel`] for a chain: the one pass of `update`
//! (`F`, `H`, `beta` from the composite momenta) and the controllers' torques without a matrix.

use nalgebra::Vector6;

use super::super::spatial::*;
use super::super::{Data, Needs, RobotModel};
use super::*;
use crate::{Matrix, Real, Vector};

impl<T: Real, const N: usize> RobotModel<N, T> for Chain<N, T> {
    type Kinematics = ChainKinematics<N, T>;

    fn mass_matrix(&self, q: &Vector<N, T>) -> Matrix<N, T> {
        self.crba(q)
    }

    fn mass_matrix_dot(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        let mut k = self.kinematics(q);
        Self::velocities_into(&mut k, qd);
        self.mass_and_rate_at(&k).1
    }

    fn coriolis_matrix(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        self.coriolis(q, qd)
    }

    fn gravity(&self, q: &Vector<N, T>) -> Vector<N, T> {
        self.gravity_torque(q)
    }

    fn data(&self) -> Data<N, T, ChainKinematics<N, T>> {
        Data::new(ChainKinematics::zeros())
    }

    fn update(
        &self,
        data: &mut Data<N, T, ChainKinematics<N, T>>,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        needs: Needs,
    ) {
        let k = &mut data.kinematics;
        let t = &mut data.terms;
        t.q = *q;
        t.qd = *qd;
        self.kinematics_into(k, q, true);
        Self::velocities_into(k, qd);
        if needs.momentum || needs.h || needs.beta {
            let mut hc = Vector6::zeros();
            for i in (0..N).rev() {
                hc += k.body[i].mul(&k.v[i]);
                k.hc[i] = hc;
                t.momentum[i] = k.s[i].dot(&hc) + self.armature[i] * qd[i];
            }
            if needs.h || needs.beta {
                let g = self.gravity_at(k);
                for i in 0..N {
                    t.h[i] = g[i] - k.s_dot[i].dot(&k.hc[i]);
                }
                self.friction.add_to(qd, &mut t.h);
                t.beta = t.h;
            }
        }
        if needs.mass_dot {
            (t.mass, t.mass_dot) = self.mass_and_rate_at(k);
        } else if needs.mass {
            t.mass = self.crba_at(k);
        }
        if needs.bias {
            t.bias = self.rnea_at(k, qd, &Vector::zeros());
            self.friction.add_to(qd, &mut t.bias);
        }
    }

    fn passivity_torque(
        &self,
        data: &Data<N, T, ChainKinematics<N, T>>,
        v_r: &Vector<N, T>,
        a_r: &Vector<N, T>,
    ) -> Vector<N, T> {
        let k = &data.kinematics;
        let half = T::of(0.5);
        let mut vv = Vector6::zeros();
        let mut acc = self.base_acceleration();
        let mut f = [Vector6::zeros(); N];
        for i in 0..N {
            vv += k.s[i] * v_r[i];
            acc += k.s[i] * a_r[i] + k.s_dot[i] * v_r[i];
            let body = &k.body[i];
            let v = &k.v[i];
            let sym = cross_force(v, &body.mul(&vv)) - body.mul(&cross_motion(v, &vv))
                + cross_force(&vv, &body.mul(v));
            f[i] = body.mul(&acc) + sym * half;
        }
        let mut tau = Vector::<N, T>::zeros();
        let mut total = Vector6::zeros();
        for i in (0..N).rev() {
            total += f[i];
            tau[i] = k.s[i].dot(&total) + self.armature[i] * a_r[i];
        }
        self.friction.add_to(&data.terms.qd, &mut tau);
        tau
    }

    fn inertia_torque(
        &self,
        data: &Data<N, T, ChainKinematics<N, T>>,
        a: &Vector<N, T>,
        u: &Vector<N, T>,
    ) -> Vector<N, T> {
        let k = &data.kinematics;
        let mut vv = Vector6::zeros();
        let mut acc = Vector6::zeros();
        let mut f = [Vector6::zeros(); N];
        let mut m = [Vector6::zeros(); N];
        for i in 0..N {
            vv += k.s[i] * u[i];
            acc += k.s[i] * a[i] + k.s_dot[i] * u[i];
            let body = &k.body[i];
            let v = &k.v[i];
            m[i] = body.mul(&vv);
            f[i] = body.mul(&acc) + cross_force(v, &m[i]) - body.mul(&cross_motion(v, &vv));
        }
        let mut tau = Vector::<N, T>::zeros();
        let (mut total, mut hc) = (Vector6::zeros(), Vector6::zeros());
        for i in (0..N).rev() {
            total += f[i];
            hc += m[i];
            tau[i] = k.s[i].dot(&total) + k.s_dot[i].dot(&hc) + self.armature[i] * a[i];
        }
        tau
    }

    fn friction_torque(&self, qd: &Vector<N, T>) -> Vector<N, T> {
        self.friction.torque(qd)
    }

    fn bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Vector<N, T> {
        let mut b = self.rnea(q, qd, &Vector::zeros());
        self.friction.add_to(qd, &mut b);
        b
    }

    fn mass_and_bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> (Matrix<N, T>, Vector<N, T>) {
        let k = self.kinematics(q);
        let mut b = self.rnea_at(&k, qd, &Vector::zeros());
        self.friction.add_to(qd, &mut b);
        (self.crba_at(&k), b)
    }
}
