//! The simulated robot: a rigid-body model and the disturbances acting on it,
//! `M q'' + C q' + G = tau + d(t, q', tau)` (eq. 1).

use usde_core::model::RobotModel;
use usde_core::Vector;

use crate::disturbance::{Additive, Friction};

/// The plant: the true model and the true disturbance.
#[derive(Debug, Clone)]
pub struct Plant<P, const N: usize> {
    /// The true rigid-body model.
    pub model: P,
    /// The friction of (28)-(30), if any.
    pub friction: Option<Friction<N>>,
    /// Additive disturbances.
    pub additive: Vec<Additive<N>>,
    /// The drive's torque limits `|tau_i| <= limit_i`, if it saturates (sampled runs).
    pub torque_limits: Option<Vector<N>>,
}

impl<P: RobotModel<N>, const N: usize> Plant<P, N> {
    /// The torque the drive applies for the command `tau`: clamped to its limits.
    pub fn applied(&self, tau: &Vector<N>) -> Vector<N> {
        match &self.torque_limits {
            Some(l) => tau.zip_map(l, |t, l| t.clamp(-l, l)),
            None => *tau,
        }
    }

    /// The total disturbance `d` at time `t`, velocity `qd`, under torque `tau`.
    pub fn disturbance(&self, t: f64, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let mut d = match &self.friction {
            Some(f) => f.torque(qd, tau),
            None => Vector::zeros(),
        };
        for a in &self.additive {
            d += a.torque(t);
        }
        d
    }

    /// `q'' = M^-1 (tau + d - C q' - G)`; NaN if `M` is not positive definite.
    pub fn acceleration(&self, q: &Vector<N>, qd: &Vector<N>, tau_plus_d: &Vector<N>) -> Vector<N> {
        let (m, bias) = self.model.mass_and_bias(q, qd);
        let rhs = tau_plus_d - bias;
        match m.cholesky() {
            Some(ch) => ch.solve(&rhs),
            None => Vector::repeat(f64::NAN),
        }
    }
}
