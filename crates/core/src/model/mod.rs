//! Robot models: `M(q)`, `C(q, q')`, `G(q)`, `M'(q, q')`, and from them `F` and `H` of eq. (2).
//!
//! A model is the constant physical description; it is never changed by an estimator or
//! controller, so one model can be shared by many runs and threads (`Send + Sync`).

mod chain;
mod scara;
pub mod spatial;

pub use chain::{Chain, ChainError, JointKind, Link};
pub use scara::{CoriolisForm, Scara, ScaraParams};

use crate::{Matrix, Vector};

/// A rigid-body arm `M(q) q'' + C(q, q') q' + G(q) = tau + d` (eq. 1).
///
/// `coriolis_matrix` should be the Christoffel form, for which `M' - 2C` is skew-symmetric
/// (Property 1); controller (23) and the GMO rely on the matrix, not only on `C q'`.
pub trait RobotModel<const N: usize>: Send + Sync {
    /// Inertia matrix `M(q)`, symmetric positive definite.
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N>;
    /// Time derivative `M'(q, q') = sum_i (dM/dq_i) q'_i`.
    fn mass_matrix_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N>;
    /// Coriolis and centripetal matrix `C(q, q')`.
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N>;
    /// Gravity torque `G(q)`.
    fn gravity(&self, q: &Vector<N>) -> Vector<N>;

    /// `C(q, q') q' + G(q)`, the bias torque of a forward-dynamics step. Models may compute it
    /// faster than the matrix product (a chain does it by RNEA).
    fn bias(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.coriolis_matrix(q, qd) * qd + self.gravity(q)
    }

    /// `M(q)` and the bias `C q' + G` together (what a simulator needs at every stage).
    fn mass_and_bias(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        (self.mass_matrix(q), self.bias(q, qd))
    }

    /// `M(q)` and `M'(q, q')` together (what controller (15) needs every sample).
    fn mass_and_mass_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Matrix<N>) {
        (self.mass_matrix(q), self.mass_matrix_dot(q, qd))
    }

    /// `F = M(q) q'` of eq. (2): the generalized momentum.
    fn momentum(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.mass_matrix(q) * qd
    }

    /// `H = -M'(q, q') q' + C(q, q') q' + G(q)` of eq. (2).
    fn h(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        (self.coriolis_matrix(q, qd) - self.mass_matrix_dot(q, qd)) * qd + self.gravity(q)
    }
}

impl<const N: usize, R: RobotModel<N> + ?Sized> RobotModel<N> for &R {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        (**self).mass_matrix(q)
    }
    fn mass_matrix_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        (**self).mass_matrix_dot(q, qd)
    }
    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        (**self).coriolis_matrix(q, qd)
    }
    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        (**self).gravity(q)
    }
    fn momentum(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        (**self).momentum(q, qd)
    }
    fn bias(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        (**self).bias(q, qd)
    }
    fn mass_and_bias(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        (**self).mass_and_bias(q, qd)
    }
    fn mass_and_mass_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Matrix<N>) {
        (**self).mass_and_mass_dot(q, qd)
    }
    fn h(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        (**self).h(q, qd)
    }
}
