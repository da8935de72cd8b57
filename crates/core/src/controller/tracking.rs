//! Tracking errors of eq. (14): `e = q - q_d`, `S = e' + eta e`, `q_r = q_d' - eta e`,
//! `q_r' = q_d'' - eta e'`.

use crate::error::{positive_definite, Error};
use crate::signal::Reference;
use crate::{Matrix, Real, Vector};

/// The gain `eta` of eq. (14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking<const N: usize, T = f64> {
    eta: Matrix<N, T>,
}

/// The error signals of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingErrors<const N: usize, T = f64> {
    /// `e = q - q_d`.
    pub e: Vector<N, T>,
    /// `S = e' + eta e`.
    pub s: Vector<N, T>,
    /// `q_r = q_d' - eta e`.
    pub qr: Vector<N, T>,
    /// `q_r' = q_d'' - eta e'`.
    pub qr_dot: Vector<N, T>,
}

impl<T: Real, const N: usize> Tracking<N, T> {
    /// `eta`, symmetric positive definite (the paper: diagonal, `I`).
    pub fn new(eta: Matrix<N, T>) -> Result<Self, Error> {
        Ok(Self {
            eta: positive_definite("eta", eta)?,
        })
    }

    /// The errors at the measured `(q, q')` for reference `r`.
    pub fn errors(
        &self,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        r: &Reference<N, T>,
    ) -> TrackingErrors<N, T> {
        let e = q - r.q;
        let e_dot = qd - r.qd;
        TrackingErrors {
            e,
            s: e_dot + self.eta * e,
            qr: r.qd - self.eta * e,
            qr_dot: r.qdd - self.eta * e_dot,
        }
    }
}
