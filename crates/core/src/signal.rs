//! What a controller reads each sample: the measurement `y = (q, q')` and the reference
//! `(q_d, q_d', q_d'')`.

use crate::{Real, Vector};

/// Measured joint positions `q` [rad or m] and velocities `q'` [rad/s or m/s].
/// No acceleration: none of the estimators needs one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const N: usize, T = f64> {
    /// Joint positions `q`.
    pub q: Vector<N, T>,
    /// Joint velocities `q'`.
    pub qd: Vector<N, T>,
}

impl<T: Real, const N: usize> Measurement<N, T> {
    /// A measurement from positions and velocities.
    pub fn new(q: Vector<N, T>, qd: Vector<N, T>) -> Self {
        Self { q, qd }
    }
}

/// The desired trajectory at one instant: `q_d`, `q_d'` and `q_d''`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<const N: usize, T = f64> {
    /// Desired position `q_d`.
    pub q: Vector<N, T>,
    /// Desired velocity `q_d'`.
    pub qd: Vector<N, T>,
    /// Desired acceleration `q_d''`.
    pub qdd: Vector<N, T>,
}

impl<T: Real, const N: usize> Reference<N, T> {
    /// A constant set-point (zero velocity and acceleration).
    pub fn hold(q: Vector<N, T>) -> Self {
        Self {
            q,
            qd: Vector::zeros(),
            qdd: Vector::zeros(),
        }
    }
}

impl<const N: usize> Measurement<N, f64> {
    /// The same measurement in another scalar (an `f64` plant feeding an `f32` controller).
    pub fn cast<U: Real>(&self) -> Measurement<N, U> {
        Measurement::new(self.q.map(U::of), self.qd.map(U::of))
    }
}

impl<const N: usize> Reference<N, f64> {
    /// The same reference in another scalar.
    pub fn cast<U: Real>(&self) -> Reference<N, U> {
        Reference {
            q: self.q.map(U::of),
            qd: self.qd.map(U::of),
            qdd: self.qdd.map(U::of),
        }
    }
}
