//! Composite controllers: a PD action on `S`, a computed-torque action, and the compensation of
//! an estimate.
//!
//! With `e = q - q_d`, the sliding variable `S = e' + eta e` (eq. 14) and `q_r = q_d' - eta e`:
//!
//! * [`UsdeControl`], eq. (15): `tau = -K1 S - eps_hat + M q_r' + M' q_r + M' S / 2`. Uses only
//!   `M` and `M'` (no `C`, no `G`); pair it with the [`crate::estimator::Usde`].
//! * [`MudeControl`], eq. (23): `tau = -K2 S - d_hat + M q_r' + C q_r + G`. Pair it with the
//!   MUDE, the NDO or the GMO; with [`crate::estimator::NoEstimator`] it is the PD baseline.
//!
//! Both are static laws (no state). The estimate enters additively and nothing in the torque
//! feeds back into the estimate within a sample, so there is no algebraic loop.

mod tracking;

pub use tracking::Tracking;

use crate::error::{positive_definite, Error};
use crate::model::RobotModel;
use crate::signal::{Measurement, Reference};
use crate::{Matrix, Vector};

/// A control law `tau = f(model, y, reference, estimate)`.
pub trait Controller<const N: usize>: Clone + Send + Sync {
    /// Short lower-case name.
    const NAME: &'static str;

    /// The torque for measurement `y`, reference `r` and the estimator's output `estimate`.
    fn torque<R: RobotModel<N>>(
        &self,
        model: &R,
        y: &Measurement<N>,
        r: &Reference<N>,
        estimate: &Vector<N>,
    ) -> Vector<N>;
}

/// The USDE-based composite controller of eq. (15). Needs only `M` and `M'`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdeControl<const N: usize> {
    k1: Matrix<N>,
    tracking: Tracking<N>,
}

impl<const N: usize> UsdeControl<N> {
    /// Gains `K1` (eq. 15) and `eta` (eq. 14), both symmetric positive definite (the paper:
    /// diagonal, `K1 = diag(5, 5)`, `eta = I`).
    ///
    /// ```
    /// use usde_core::{controller::UsdeControl, Matrix};
    /// assert!(UsdeControl::<2>::new(Matrix::identity() * 5.0, Matrix::identity()).is_ok());
    /// assert!(UsdeControl::<2>::new(-Matrix::identity(), Matrix::identity()).is_err());
    /// ```
    pub fn new(k1: Matrix<N>, eta: Matrix<N>) -> Result<Self, Error> {
        Ok(Self {
            k1: positive_definite("K1", k1)?,
            tracking: Tracking::new(eta)?,
        })
    }
}

impl<const N: usize> Controller<N> for UsdeControl<N> {
    const NAME: &'static str = "usde-control";

    fn torque<R: RobotModel<N>>(
        &self,
        model: &R,
        y: &Measurement<N>,
        r: &Reference<N>,
        eps_hat: &Vector<N>,
    ) -> Vector<N> {
        let t = self.tracking.errors(y, r);
        let (m, m_dot) = model.mass_and_mass_dot(&y.q, &y.qd);
        -self.k1 * t.s - eps_hat + m * t.qr_dot + m_dot * (t.qr + t.s * 0.5)
    }
}

/// The MUDE-based composite controller of eq. (23); also the NDO-, GMO-based and PD controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudeControl<const N: usize> {
    k2: Matrix<N>,
    tracking: Tracking<N>,
}

impl<const N: usize> MudeControl<N> {
    /// Gains `K2` (eq. 23) and `eta` (eq. 14), both symmetric positive definite.
    ///
    /// ```
    /// use usde_core::{controller::MudeControl, Matrix};
    /// assert!(MudeControl::<2>::new(Matrix::identity() * 5.0, Matrix::identity()).is_ok());
    /// ```
    pub fn new(k2: Matrix<N>, eta: Matrix<N>) -> Result<Self, Error> {
        Ok(Self {
            k2: positive_definite("K2", k2)?,
            tracking: Tracking::new(eta)?,
        })
    }
}

impl<const N: usize> Controller<N> for MudeControl<N> {
    const NAME: &'static str = "mude-control";

    fn torque<R: RobotModel<N>>(
        &self,
        model: &R,
        y: &Measurement<N>,
        r: &Reference<N>,
        d_hat: &Vector<N>,
    ) -> Vector<N> {
        let t = self.tracking.errors(y, r);
        let m = model.mass_matrix(&y.q);
        let c = model.coriolis_matrix(&y.q, &y.qd);
        -self.k2 * t.s - d_hat + m * t.qr_dot + c * t.qr + model.gravity(&y.q)
    }
}
