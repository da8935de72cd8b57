//! Composite controllers: a PD action on `S`, a computed-torque action, and the compensation of
//! an estimate.
//!
//! With `e = q - q_d`, the sliding variable `S = e' + eta e` (eq. 14) and `q_r = q_d' - eta e`:
//!
//! * [`UsdeControl`], eq. (15): `tau = -K1 S - eps_hat + M q_r' + M' q_r + M' S / 2`. Uses only
//!   `M` and `M'` (no `C`, no `G`), through `M a + M' u` with `a = q_r'`, `u = q_r + S/2`
//!   ([`RobotModel::inertia_torque`]); pair it with the [`crate::estimator::Usde`].
//! * [`MudeControl`], eq. (23): `tau = -K2 S - d_hat + M q_r' + C q_r + G`, through
//!   [`RobotModel::passivity_torque`]. Pair it with the MUDE, the NDO or the GMO; with
//!   [`crate::estimator::NoEstimator`] it is the PD baseline.
//!
//! * [`NoControl`]: zero torque, so that an estimator runs alone in a loop (along a log, or
//!   beside a controller of the user's own, fed the torque the drive applied).
//!
//! They are static laws (no state) that read the tick's [`Data`] (the model never recomputes
//! kinematics for them). The estimate enters additively and nothing in the torque feeds back
//! into the estimate within a sample, so there is no algebraic loop.

mod tracking;

pub use tracking::{Tracking, TrackingErrors};

use crate::error::{positive_definite, Error};
use crate::model::{Data, Needs, RobotModel};
use crate::signal::Reference;
use crate::{Matrix, Real, Vector};

/// A control law `tau = f(model terms, reference, estimate)`.
pub trait Controller<const N: usize, T: Real = f64>: Clone + Send + Sync {
    /// The terms it reads from the tick (beyond the kinematics its model functions reuse).
    const NEEDS: Needs;

    /// The torque at the tick in `data` (updated for this sample), for reference `r` and the
    /// estimator's output `estimate`.
    fn torque<R: RobotModel<N, T>>(
        &self,
        model: &R,
        data: &Data<N, T, R::Kinematics>,
        r: &Reference<N, T>,
        estimate: &Vector<N, T>,
    ) -> Vector<N, T>;
}

/// The USDE-based composite controller of eq. (15). Needs only `M` and `M'`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdeControl<const N: usize, T = f64> {
    k1: Matrix<N, T>,
    tracking: Tracking<N, T>,
}

impl<T: Real, const N: usize> UsdeControl<N, T> {
    /// Gains `K1` (eq. 15) and `eta` (eq. 14), both symmetric positive definite (the paper:
    /// diagonal, `K1 = diag(5, 5)`, `eta = I`).
    ///
    /// ```
    /// use usde_core::{controller::UsdeControl, Matrix};
    /// assert!(UsdeControl::<2>::new(Matrix::identity() * 5.0, Matrix::identity()).is_ok());
    /// assert!(UsdeControl::<2>::new(-Matrix::identity(), Matrix::identity()).is_err());
    /// ```
    pub fn new(k1: Matrix<N, T>, eta: Matrix<N, T>) -> Result<Self, Error> {
        Ok(Self {
            k1: positive_definite("K1", k1)?,
            tracking: Tracking::new(eta)?,
        })
    }
}

impl<T: Real, const N: usize> Controller<N, T> for UsdeControl<N, T> {
    const NEEDS: Needs = Needs::NONE;

    fn torque<R: RobotModel<N, T>>(
        &self,
        model: &R,
        data: &Data<N, T, R::Kinematics>,
        r: &Reference<N, T>,
        eps_hat: &Vector<N, T>,
    ) -> Vector<N, T> {
        let t = self.tracking.errors(&data.terms.q, &data.terms.qd, r);
        let u = t.qr + t.s * T::of(0.5);
        -(self.k1 * t.s) - eps_hat + model.inertia_torque(data, &t.qr_dot, &u)
    }
}

/// The MUDE-based composite controller of eq. (23); also the NDO-, GMO-based and PD controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudeControl<const N: usize, T = f64> {
    k2: Matrix<N, T>,
    tracking: Tracking<N, T>,
}

impl<T: Real, const N: usize> MudeControl<N, T> {
    /// Gains `K2` (eq. 23) and `eta` (eq. 14), both symmetric positive definite.
    ///
    /// ```
    /// use usde_core::{controller::MudeControl, Matrix};
    /// assert!(MudeControl::<2>::new(Matrix::identity() * 5.0, Matrix::identity()).is_ok());
    /// ```
    pub fn new(k2: Matrix<N, T>, eta: Matrix<N, T>) -> Result<Self, Error> {
        Ok(Self {
            k2: positive_definite("K2", k2)?,
            tracking: Tracking::new(eta)?,
        })
    }
}

impl<T: Real, const N: usize> Controller<N, T> for MudeControl<N, T> {
    const NEEDS: Needs = Needs::NONE;

    fn torque<R: RobotModel<N, T>>(
        &self,
        model: &R,
        data: &Data<N, T, R::Kinematics>,
        r: &Reference<N, T>,
        d_hat: &Vector<N, T>,
    ) -> Vector<N, T> {
        let t = self.tracking.errors(&data.terms.q, &data.terms.qd, r);
        -(self.k2 * t.s) - d_hat + model.passivity_torque(data, &t.qr, &t.qr_dot)
    }
}

/// No control: zero torque. In a [`crate::control_loop::SampledLoop`] the estimator then runs
/// alone, with the loop's sample checks, its measured period and its velocity from position, and
/// must be told the torque the drive applied every tick ([`crate::control_loop::Input::with_applied`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoControl;

impl<T: Real, const N: usize> Controller<N, T> for NoControl {
    const NEEDS: Needs = Needs::NONE;

    fn torque<R: RobotModel<N, T>>(
        &self,
        _: &R,
        _: &Data<N, T, R::Kinematics>,
        _: &Reference<N, T>,
        _: &Vector<N, T>,
    ) -> Vector<N, T> {
        Vector::zeros()
    }
}
