//! What a controller reads each sample: the measurement `y = (q, q')` and the reference
//! `(q_d, q_d', q_d'')`.

use crate::Vector;

/// Measured joint positions `q` [rad or m] and velocities `q'` [rad/s or m/s].
/// No acceleration: none of the estimators needs one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const N: usize> {
    /// Joint positions `q`.
    pub q: Vector<N>,
    /// Joint velocities `q'`.
    pub qd: Vector<N>,
}

impl<const N: usize> Measurement<N> {
    /// A measurement from positions and velocities.
    pub fn new(q: Vector<N>, qd: Vector<N>) -> Self {
        Self { q, qd }
    }
}

/// The desired trajectory at one instant: `q_d`, `q_d'` and `q_d''`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<const N: usize> {
    /// Desired position `q_d`.
    pub q: Vector<N>,
    /// Desired velocity `q_d'`.
    pub qd: Vector<N>,
    /// Desired acceleration `q_d''`.
    pub qdd: Vector<N>,
}

impl<const N: usize> Reference<N> {
    /// A constant set-point (zero velocity and acceleration).
    pub fn hold(q: Vector<N>) -> Self {
        Self {
            q,
            qd: Vector::zeros(),
            qdd: Vector::zeros(),
        }
    }
}
