//! The paper's 2-DOF SCARA, eq. (26) with Table I, moving in the horizontal plane (`G = 0`).
//!
//! ```text
//! M = [[a l1^2 + b l2^2 + 2 g l1 l2 c2,  b l2^2 + g l1 l2 c2],
//!      [b l2^2 + g l1 l2 c2,             b l2^2            ]]
//! alpha = m1/4 + m2 + m3 + m4,  beta = m3/4 + m4,  gamma = m3/2 + m4
//! ```
//! (the paper prints `m_{1/4}` for `m1/4`, a typo). With `h = gamma l1 l2 sin q2`:
//!
//! * Christoffel `C = [[-h q2', -h (q1' + q2')], [h q1', 0]]`, for which `M' - 2C` is skew
//!   (Property 1). The default.
//! * Printed `C = [[-2 h q2', -h q2'], [h q1', 0]]`, as in (26): the same `C q'`, but `M' - 2C`
//!   is not skew (a typo in the paper). Selectable, to show the difference.

use super::{Data, Needs, RobotModel};
use crate::error::{positive, Error};
use crate::{Matrix, Real, Vector};

/// Which Coriolis matrix the SCARA returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoriolisForm {
    /// From the Christoffel symbols; `M' - 2C` is skew-symmetric (Property 1).
    #[default]
    Christoffel,
    /// The matrix printed in eq. (26): right `C q'`, wrong matrix.
    Printed,
}

/// Physical parameters of Table I.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaraParams {
    /// Length of link 1 `l1` \[m\].
    pub l1: f64,
    /// Length of link 2 `l2` \[m\].
    pub l2: f64,
    /// Mass of link 1 `m1` \[kg\].
    pub m1: f64,
    /// Mass of joint 2 `m2` \[kg\].
    pub m2: f64,
    /// Mass of link 2 `m3` \[kg\].
    pub m3: f64,
    /// Mass of the actuator `m4` \[kg\].
    pub m4: f64,
}

impl ScaraParams {
    /// Table I of the paper.
    pub const PAPER: ScaraParams = ScaraParams {
        l1: 0.25,
        l2: 0.25,
        m1: 3.9,
        m2: 5.0,
        m3: 2.7,
        m4: 1.5,
    };
}

/// The SCARA model of eq. (26), in scalar `T` (parameters are given in `f64` and rounded once).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scara<T = f64> {
    params: ScaraParams,
    /// `alpha l1^2`
    a11: T,
    /// `beta l2^2`
    b22: T,
    /// `gamma l1 l2`
    g12: T,
    coriolis: CoriolisForm,
}

/// What one SCARA tick keeps: `sin q2` and `cos q2`, from which every term follows.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ScaraKinematics<T = f64> {
    /// `sin q2`.
    pub s2: T,
    /// `cos q2`.
    pub c2: T,
}

impl<T: Real> Scara<T> {
    /// Its joints' names in files, tables and messages (those of `models/scara.urdf`).
    pub const JOINT_NAMES: [&'static str; 2] = ["joint_1", "joint_2"];

    /// A SCARA with the given parameters; every length and mass must be positive.
    ///
    /// ```
    /// use usde_core::model::{CoriolisForm, Scara, ScaraParams};
    /// let arm = Scara::<f64>::new(ScaraParams { m4: 1.8, ..ScaraParams::PAPER }, CoriolisForm::Christoffel)?;
    /// let small = Scara::<f32>::new(ScaraParams::PAPER, CoriolisForm::Christoffel)?;
    /// # Ok::<(), usde_core::error::Error>(())
    /// ```
    pub fn new(params: ScaraParams, coriolis: CoriolisForm) -> Result<Self, Error> {
        let p = params;
        positive("l1", p.l1)?;
        positive("l2", p.l2)?;
        positive("m1", p.m1)?;
        positive("m2", p.m2)?;
        positive("m3", p.m3)?;
        positive("m4", p.m4)?;
        let alpha = p.m1 / 4.0 + p.m2 + p.m3 + p.m4;
        let beta = p.m3 / 4.0 + p.m4;
        let gamma = p.m3 / 2.0 + p.m4;
        Ok(Self {
            params,
            a11: T::of(alpha * p.l1 * p.l1),
            b22: T::of(beta * p.l2 * p.l2),
            g12: T::of(gamma * p.l1 * p.l2),
            coriolis,
        })
    }

    /// Table I with the Christoffel Coriolis matrix.
    pub fn paper() -> Self {
        Self::new(ScaraParams::PAPER, CoriolisForm::Christoffel).expect("Table I is valid")
    }

    /// The parameters this model was built from.
    pub fn params(&self) -> ScaraParams {
        self.params
    }

    /// The Coriolis form in use.
    pub fn coriolis_form(&self) -> CoriolisForm {
        self.coriolis
    }

    #[inline]
    fn mass_at(&self, c2: T) -> Matrix<2, T> {
        let m12 = self.b22 + self.g12 * c2;
        let two = T::of(2.0);
        Matrix::<2, T>::new(
            self.a11 + self.b22 + two * self.g12 * c2,
            m12,
            m12,
            self.b22,
        )
    }

    #[inline]
    fn mass_dot_at(&self, s2: T, qd: &Vector<2, T>) -> Matrix<2, T> {
        let h = self.g12 * s2;
        let two = T::of(2.0);
        Matrix::<2, T>::new(-two * h * qd[1], -h * qd[1], -h * qd[1], T::zero())
    }

    #[inline]
    fn coriolis_at(&self, s2: T, qd: &Vector<2, T>) -> Matrix<2, T> {
        let h = self.g12 * s2;
        match self.coriolis {
            CoriolisForm::Christoffel => {
                Matrix::<2, T>::new(-h * qd[1], -h * (qd[0] + qd[1]), h * qd[0], T::zero())
            }
            CoriolisForm::Printed => {
                Matrix::<2, T>::new(-T::of(2.0) * h * qd[1], -h * qd[1], h * qd[0], T::zero())
            }
        }
    }
}

impl<T: Real> RobotModel<2, T> for Scara<T> {
    type Kinematics = ScaraKinematics<T>;

    fn mass_matrix(&self, q: &Vector<2, T>) -> Matrix<2, T> {
        self.mass_at(q[1].cos())
    }

    fn mass_matrix_dot(&self, q: &Vector<2, T>, qd: &Vector<2, T>) -> Matrix<2, T> {
        self.mass_dot_at(q[1].sin(), qd)
    }

    fn coriolis_matrix(&self, q: &Vector<2, T>, qd: &Vector<2, T>) -> Matrix<2, T> {
        self.coriolis_at(q[1].sin(), qd)
    }

    fn gravity(&self, _q: &Vector<2, T>) -> Vector<2, T> {
        Vector::zeros()
    }

    fn data(&self) -> Data<2, T, ScaraKinematics<T>> {
        Data::new(ScaraKinematics::default())
    }

    /// What [`Scara::update`] computes for `M` and the bias, without filling a whole `Data`
    /// (the simulator's plant asks for it at every RK4 stage): the same values to the bit.
    fn mass_and_bias(&self, q: &Vector<2, T>, qd: &Vector<2, T>) -> (Matrix<2, T>, Vector<2, T>) {
        let (s2, c2) = q[1].sincos();
        (self.mass_at(c2), self.coriolis_at(s2, qd) * qd)
    }

    fn update(
        &self,
        data: &mut Data<2, T, ScaraKinematics<T>>,
        q: &Vector<2, T>,
        qd: &Vector<2, T>,
        needs: Needs,
    ) {
        let (s2, c2) = q[1].sincos();
        data.kinematics = ScaraKinematics { s2, c2 };
        let t = &mut data.terms;
        t.q = *q;
        t.qd = *qd;
        if needs.mass || needs.momentum {
            t.mass = self.mass_at(c2);
            t.momentum = t.mass * qd;
        }
        if needs.mass_dot || needs.h {
            t.mass_dot = self.mass_dot_at(s2, qd);
        }
        if needs.h || needs.beta || needs.bias {
            let c = self.coriolis_at(s2, qd);
            // G = 0: the arm moves in the horizontal plane.
            t.bias = c * qd;
            if needs.beta {
                t.beta = -(c.transpose() * qd);
            }
            if needs.h {
                t.h = t.bias - t.mass_dot * qd;
            }
        }
    }

    fn passivity_torque(
        &self,
        data: &Data<2, T, ScaraKinematics<T>>,
        v: &Vector<2, T>,
        a: &Vector<2, T>,
    ) -> Vector<2, T> {
        let k = data.kinematics;
        self.mass_at(k.c2) * a + self.coriolis_at(k.s2, &data.terms.qd) * v
    }

    fn inertia_torque(
        &self,
        data: &Data<2, T, ScaraKinematics<T>>,
        a: &Vector<2, T>,
        u: &Vector<2, T>,
    ) -> Vector<2, T> {
        let k = data.kinematics;
        self.mass_at(k.c2) * a + self.mass_dot_at(k.s2, &data.terms.qd) * u
    }
}
