//! Robot models: `M(q)`, `C(q, q')`, `G(q)`, `M'(q, q')`, and from them `F` and `H` of eq. (2).
//!
//! **Model and Data**, in Pinocchio's sense. A model is the constant physical description; no
//! algorithm changes it, so one model is shared by many loops and threads (`Send + Sync`). A
//! [`Data`] is one loop's workspace: [`RobotModel::update`] fills it once per tick from
//! `(q, q')` with the kinematics and with the [`Terms`] the estimator and the controller declare
//! they need ([`Needs`]); both then read it, and neither recomputes kinematics. The controllers'
//! model terms come from the same pass: [`RobotModel::passivity_torque`] (`M a + C v + G`,
//! controller (23)) and [`RobotModel::inertia_torque`] (`M a + M' u`, controller (15)), which a
//! chain computes in `O(n)` by RNEA-like recursions without forming a matrix.
//!
//! The matrices stay available ([`RobotModel::mass_matrix`], [`RobotModel::coriolis_matrix`],
//! ...) for users and tests. A model of your own needs only those four matrix functions, a
//! `type Kinematics = ()` and [`RobotModel::data`]: the tick-level functions have default
//! implementations built from the matrices.

mod chain;
mod scara;
pub mod spatial;

pub use chain::{
    Chain, ChainError, ChainKinematics, JointFriction, JointKind, Link, PointJacobian, Regressors,
    BODY_PARAMETERS, COULOMB_VELOCITY,
};
pub use scara::{CoriolisForm, Scara, ScaraKinematics, ScaraParams};

use crate::{Matrix, Real, Vector};

/// Which `Terms` a tick must compute, declared by each estimator and controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Needs {
    /// `F = M q'` (eq. 2).
    pub momentum: bool,
    /// `H = -M' q' + C q' + G` (eq. 2).
    pub h: bool,
    /// `beta = G - C^T q'` (De Luca's momentum observer).
    pub beta: bool,
    /// `M`.
    pub mass: bool,
    /// `M'`.
    pub mass_dot: bool,
    /// The bias `C q' + G`.
    pub bias: bool,
}

impl Needs {
    /// Nothing beyond the kinematics.
    pub const NONE: Needs = Needs {
        momentum: false,
        h: false,
        beta: false,
        mass: false,
        mass_dot: false,
        bias: false,
    };
    /// Everything.
    pub const ALL: Needs = Needs {
        momentum: true,
        h: true,
        beta: true,
        mass: true,
        mass_dot: true,
        bias: true,
    };

    /// What either needs.
    pub const fn or(self, o: Needs) -> Needs {
        Needs {
            momentum: self.momentum || o.momentum,
            h: self.h || o.h,
            beta: self.beta || o.beta,
            mass: self.mass || o.mass,
            mass_dot: self.mass_dot || o.mass_dot,
            bias: self.bias || o.bias,
        }
    }
}

/// The model terms of one tick, at the state `(q, q')` of the last [`RobotModel::update`]. A
/// term not asked for in that update keeps its old value (zero in a new [`Data`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms<const N: usize, T = f64> {
    /// Joint positions `q` of this tick.
    pub q: Vector<N, T>,
    /// Joint velocities `q'` of this tick.
    pub qd: Vector<N, T>,
    /// `F = M q'`, eq. (2).
    pub momentum: Vector<N, T>,
    /// `H = -M' q' + C q' + G`, eq. (2).
    pub h: Vector<N, T>,
    /// `beta = G - C^T q'`; equal to `H` for the Christoffel `C` (Property 1).
    pub beta: Vector<N, T>,
    /// `M(q)`.
    pub mass: Matrix<N, T>,
    /// `M'(q, q')`.
    pub mass_dot: Matrix<N, T>,
    /// `C(q, q') q' + G(q)`.
    pub bias: Vector<N, T>,
}

impl<T: Real, const N: usize> Terms<N, T> {
    /// All zero.
    pub fn zeros() -> Self {
        Self {
            q: Vector::zeros(),
            qd: Vector::zeros(),
            momentum: Vector::zeros(),
            h: Vector::zeros(),
            beta: Vector::zeros(),
            mass: Matrix::zeros(),
            mass_dot: Matrix::zeros(),
            bias: Vector::zeros(),
        }
    }
}

/// One loop's workspace (Pinocchio's `Data`): the tick's [`Terms`] and the model's own
/// kinematic buffers `K`, sized at compile time, so that no algorithm allocates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Data<const N: usize, T, K> {
    /// The terms estimators and controllers read.
    pub terms: Terms<N, T>,
    /// The model's kinematics of this tick (what its tick-level functions reuse).
    pub kinematics: K,
}

impl<T: Real, const N: usize, K> Data<N, T, K> {
    /// A workspace with zero terms around the model's kinematic buffers.
    pub fn new(kinematics: K) -> Self {
        Self {
            terms: Terms::zeros(),
            kinematics,
        }
    }
}

/// A rigid-body arm `M(q) q'' + C(q, q') q' + G(q) = tau + d` (eq. 1).
///
/// `coriolis_matrix` should be the Christoffel form, for which `M' - 2C` is skew-symmetric
/// (Property 1); controller (23) relies on the matrix (through `C q_r`), not only on `C q'`.
pub trait RobotModel<const N: usize, T: Real = f64>: Send + Sync {
    /// The model's per-tick kinematic buffers (`()` for a model computed from its matrices).
    type Kinematics: Copy + core::fmt::Debug + Send + Sync;

    /// Inertia matrix `M(q)`, symmetric positive definite.
    fn mass_matrix(&self, q: &Vector<N, T>) -> Matrix<N, T>;
    /// Time derivative `M'(q, q') = sum_i (dM/dq_i) q'_i`.
    fn mass_matrix_dot(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T>;
    /// Coriolis and centripetal matrix `C(q, q')`.
    fn coriolis_matrix(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T>;
    /// Gravity torque `G(q)`.
    fn gravity(&self, q: &Vector<N, T>) -> Vector<N, T>;

    /// A new workspace for one loop.
    fn data(&self) -> Data<N, T, Self::Kinematics>;

    /// The one dynamics pass of a tick: kinematics at `(q, q')` and the terms in `needs`.
    /// The default computes the terms from the matrix functions.
    fn update(
        &self,
        data: &mut Data<N, T, Self::Kinematics>,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        needs: Needs,
    ) {
        let t = &mut data.terms;
        t.q = *q;
        t.qd = *qd;
        let mass = needs.mass || needs.momentum;
        let mass_dot = needs.mass_dot || needs.h;
        let coriolis = needs.h || needs.beta || needs.bias;
        if mass {
            t.mass = self.mass_matrix(q);
            t.momentum = t.mass * qd;
        }
        if mass_dot {
            t.mass_dot = self.mass_matrix_dot(q, qd);
        }
        if coriolis {
            let c = self.coriolis_matrix(q, qd);
            let g = self.gravity(q);
            t.bias = c * qd + g;
            if needs.beta {
                t.beta = g - c.transpose() * qd;
            }
            if needs.h {
                t.h = t.bias - t.mass_dot * qd;
            }
        }
    }

    /// `M(q) a + C(q, q') v + G(q)` at the state of the last update: the model part of
    /// controller (23) with `v = q_r`, `a = q_r'` (Pinocchio's passivity RNEA).
    fn passivity_torque(
        &self,
        data: &Data<N, T, Self::Kinematics>,
        v: &Vector<N, T>,
        a: &Vector<N, T>,
    ) -> Vector<N, T> {
        let (q, qd) = (&data.terms.q, &data.terms.qd);
        self.mass_matrix(q) * a + self.coriolis_matrix(q, qd) * v + self.gravity(q)
    }

    /// `M(q) a + M'(q, q') u` at the state of the last update: the model part of controller
    /// (15) with `a = q_r'`, `u = q_r + S/2`.
    fn inertia_torque(
        &self,
        data: &Data<N, T, Self::Kinematics>,
        a: &Vector<N, T>,
        u: &Vector<N, T>,
    ) -> Vector<N, T> {
        let (q, qd) = (&data.terms.q, &data.terms.qd);
        self.mass_matrix(q) * a + self.mass_matrix_dot(q, qd) * u
    }

    /// The terms in `needs` at `(q, q')`, in a workspace of their own (for callers outside a
    /// loop; a loop keeps one [`Data`] and calls [`RobotModel::update`]).
    fn terms(&self, q: &Vector<N, T>, qd: &Vector<N, T>, needs: Needs) -> Terms<N, T> {
        let mut data = self.data();
        self.update(&mut data, q, qd, needs);
        data.terms
    }

    /// `C(q, q') q' + G(q)`, the bias torque of a forward-dynamics step.
    fn bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Vector<N, T> {
        self.terms(
            q,
            qd,
            Needs {
                bias: true,
                ..Needs::NONE
            },
        )
        .bias
    }

    /// `M(q)` and the bias `C q' + G` from one pass (what a simulator needs at every stage).
    fn mass_and_bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> (Matrix<N, T>, Vector<N, T>) {
        let needs = Needs {
            mass: true,
            bias: true,
            ..Needs::NONE
        };
        let t = self.terms(q, qd, needs);
        (t.mass, t.bias)
    }

    /// The model's known joint friction `f(q')`, the torque friction takes from the drive (zero
    /// unless the model has one, as [`Chain::with_friction`] gives): part of the bias, `H`,
    /// `beta` and controller (23)'s torque, so that `M q'' + C q' + G + f(q') = tau + d`.
    fn friction_torque(&self, qd: &Vector<N, T>) -> Vector<N, T> {
        let _ = qd;
        Vector::zeros()
    }

    /// `F = M(q) q'` of eq. (2): the generalized momentum.
    fn momentum(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Vector<N, T> {
        self.terms(
            q,
            qd,
            Needs {
                momentum: true,
                ..Needs::NONE
            },
        )
        .momentum
    }

    /// `H = -M'(q, q') q' + C(q, q') q' + G(q)` of eq. (2).
    fn h(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Vector<N, T> {
        self.terms(
            q,
            qd,
            Needs {
                h: true,
                ..Needs::NONE
            },
        )
        .h
    }
}

impl<T: Real, const N: usize, R: RobotModel<N, T> + ?Sized> RobotModel<N, T> for &R {
    type Kinematics = R::Kinematics;
    fn mass_matrix(&self, q: &Vector<N, T>) -> Matrix<N, T> {
        (**self).mass_matrix(q)
    }
    fn mass_matrix_dot(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        (**self).mass_matrix_dot(q, qd)
    }
    fn coriolis_matrix(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        (**self).coriolis_matrix(q, qd)
    }
    fn gravity(&self, q: &Vector<N, T>) -> Vector<N, T> {
        (**self).gravity(q)
    }
    fn data(&self) -> Data<N, T, Self::Kinematics> {
        (**self).data()
    }
    fn friction_torque(&self, qd: &Vector<N, T>) -> Vector<N, T> {
        (**self).friction_torque(qd)
    }
    fn update(
        &self,
        data: &mut Data<N, T, Self::Kinematics>,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        needs: Needs,
    ) {
        (**self).update(data, q, qd, needs)
    }
    fn passivity_torque(
        &self,
        data: &Data<N, T, Self::Kinematics>,
        v: &Vector<N, T>,
        a: &Vector<N, T>,
    ) -> Vector<N, T> {
        (**self).passivity_torque(data, v, a)
    }
    fn inertia_torque(
        &self,
        data: &Data<N, T, Self::Kinematics>,
        a: &Vector<N, T>,
        u: &Vector<N, T>,
    ) -> Vector<N, T> {
        (**self).inertia_torque(data, a, u)
    }
}
