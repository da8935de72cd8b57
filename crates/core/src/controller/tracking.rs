//! Tracking errors of eq. (14): `e = q - q_d`, `S = e' + eta e`, `q_r = q_d' - eta e`,
//! `q_r' = q_d'' - eta e'`.

use crate::error::{positive_definite, Error};
use crate::signal::{Measurement, Reference};
use crate::{Matrix, Vector};

/// The gain `eta` of eq. (14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking<const N: usize> {
    eta: Matrix<N>,
}

/// The error signals of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingErrors<const N: usize> {
    /// `e = q - q_d`.
    pub e: Vector<N>,
    /// `S = e' + eta e`.
    pub s: Vector<N>,
    /// `q_r = q_d' - eta e`.
    pub qr: Vector<N>,
    /// `q_r' = q_d'' - eta e'`.
    pub qr_dot: Vector<N>,
}

impl<const N: usize> Tracking<N> {
    /// `eta`, symmetric positive definite (the paper: diagonal, `I`).
    pub fn new(eta: Matrix<N>) -> Result<Self, Error> {
        Ok(Self {
            eta: positive_definite("eta", eta)?,
        })
    }

    /// The errors for measurement `y` and reference `r`.
    pub fn errors(&self, y: &Measurement<N>, r: &Reference<N>) -> TrackingErrors<N> {
        let e = y.q - r.q;
        let e_dot = y.qd - r.qd;
        TrackingErrors {
            e,
            s: e_dot + self.eta * e,
            qr: r.qd - self.eta * e,
            qr_dot: r.qdd - self.eta * e_dot,
        }
    }
}
