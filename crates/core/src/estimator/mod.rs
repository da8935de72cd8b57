//! Estimators of the unknown dynamics, behind one interface.
//!
//! | type | estimates | needs | law |
//! |---|---|---|---|
//! | [`Usde`] | `eps = d - H` | `M` | eqs. (6), (9) |
//! | [`Mude`] | `d` | `M, C, G` | eqs. (18), (20) |
//! | [`Ndo`] | `d` | `M^-1, C, G` | Chen et al., paper section V |
//! | [`Gmo`] | `d` | `M, C, G` | De Luca et al. (2003) |
//! | [`NoEstimator`] | nothing (zero) | | PD control |
//!
//! Each is its parameters (`&self`: validated once, shareable across threads); what changes
//! with time lives in its [`Estimator::State`].
//!
//! **Continuous time.** [`Estimator::estimate`] reads the state and the measurement;
//! [`Estimator::derivative`] gives the state's rate, to be integrated together with the plant.
//!
//! **Sampled.** [`Sampled`] caches the coefficients of period `Ts`, and
//! [`Sampled::step`] runs one tick: it takes the measurement `y[n]` and the torque `tau[n-1]`
//! held over the last period, and returns the estimate at `n`. The step allocates nothing.

mod gmo;
mod mude;
mod ndo;
mod usde;

pub use gmo::{Gmo, GmoState};
pub use mude::{Mude, MudeState};
pub use ndo::{Ndo, NdoScheme, NdoState};
pub use usde::{Usde, UsdeState};

use crate::error::{positive, Error};
use crate::model::RobotModel;
use crate::signal::Measurement;
use crate::Vector;

/// What an estimator's output stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// The lumped unknown dynamics `eps = d - H` of eq. (4).
    LumpedDynamics,
    /// The external disturbance `d` of eq. (1).
    Disturbance,
    /// Nothing: the estimate is identically zero.
    Nothing,
}

/// A state that a fixed-step integrator can advance: `x + h * rate`.
pub trait StateVector: Clone + core::fmt::Debug + Send + Sync {
    /// Returns `self + h * rate`.
    fn add_scaled(&self, h: f64, rate: &Self) -> Self;
    /// Whether every entry is finite.
    fn is_finite(&self) -> bool;
}

impl StateVector for () {
    fn add_scaled(&self, _h: f64, _rate: &Self) -> Self {}
    fn is_finite(&self) -> bool {
        true
    }
}

/// Implements [`StateVector`] for a struct whose fields are all nalgebra matrices or vectors.
macro_rules! state_vector {
    ($ty:ident { $($field:ident),+ }) => {
        impl<const N: usize> $crate::estimator::StateVector for $ty<N> {
            fn add_scaled(&self, h: f64, rate: &Self) -> Self {
                Self { $($field: self.$field + rate.$field * h),+ }
            }
            fn is_finite(&self) -> bool {
                true $(&& self.$field.iter().all(|x| x.is_finite()))+
            }
        }
    };
}
pub(crate) use state_vector;

/// An estimator of unknown robot dynamics, usable in continuous time and sampled.
pub trait Estimator<const N: usize>: Clone + Send + Sync {
    /// What changes every sample: filter states, observer states.
    type State: StateVector;
    /// What [`Sampled`] caches for a fixed period `Ts`.
    type Coefficients: Copy + core::fmt::Debug + Send + Sync;
    /// What the estimate stands for.
    const QUANTITY: Quantity;
    /// Short lower-case name (`usde`, `mude`, `ndo`, `gmo`, `none`).
    const NAME: &'static str;

    /// The state at `t = 0` for the first measurement (the paper's zero initial conditions).
    fn initial_state<R: RobotModel<N>>(&self, model: &R, y: &Measurement<N>) -> Self::State;

    /// Continuous time: the estimate from the state and the current measurement.
    fn estimate<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &Self::State,
        y: &Measurement<N>,
    ) -> Vector<N>;

    /// Continuous time: the rate of the state under torque `tau`.
    fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &Self::State,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> Self::State;

    /// The coefficients of the sampled form for period `ts` \[s\].
    fn coefficients(&self, ts: f64) -> Result<Self::Coefficients, Error>;

    /// Sampled: one tick from `y[n]` and the torque `tau[n-1]` held over the last period.
    fn step<R: RobotModel<N>>(
        &self,
        coefficients: &Self::Coefficients,
        model: &R,
        state: &mut Self::State,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N>;
}

/// An estimator discretized for a fixed sample period `Ts`.
#[derive(Debug, Clone, Copy)]
pub struct Sampled<E: Estimator<N>, const N: usize> {
    estimator: E,
    coefficients: E::Coefficients,
    ts: f64,
}

impl<E: Estimator<N>, const N: usize> Sampled<E, N> {
    /// Discretizes `estimator` for period `ts` \[s\]; refuses `ts <= 0`.
    pub fn new(estimator: E, ts: f64) -> Result<Self, Error> {
        let ts = positive("Ts", ts)?;
        let coefficients = estimator.coefficients(ts)?;
        Ok(Self {
            estimator,
            coefficients,
            ts,
        })
    }

    /// The sample period `Ts` \[s\].
    pub fn period(&self) -> f64 {
        self.ts
    }

    /// The continuous-time parameters.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The state before the first tick.
    pub fn initial_state<R: RobotModel<N>>(&self, model: &R, y: &Measurement<N>) -> E::State {
        self.estimator.initial_state(model, y)
    }

    /// One tick: the estimate at `n` from `y[n]` and `tau[n-1]` (zero at `n = 0`).
    pub fn step<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &mut E::State,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N> {
        self.estimator
            .step(&self.coefficients, model, state, y, tau_prev)
    }
}

/// No estimate at all (`d_hat = 0`): with [`crate::controller::MudeControl`] this is PD control.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoEstimator;

impl<const N: usize> Estimator<N> for NoEstimator {
    type State = ();
    type Coefficients = ();
    const QUANTITY: Quantity = Quantity::Nothing;
    const NAME: &'static str = "none";

    fn initial_state<R: RobotModel<N>>(&self, _model: &R, _y: &Measurement<N>) {}

    fn estimate<R: RobotModel<N>>(&self, _: &R, _: &(), _: &Measurement<N>) -> Vector<N> {
        Vector::zeros()
    }

    fn derivative<R: RobotModel<N>>(&self, _: &R, _: &(), _: &Measurement<N>, _: &Vector<N>) {}

    fn coefficients(&self, _ts: f64) -> Result<(), Error> {
        Ok(())
    }

    fn step<R: RobotModel<N>>(
        &self,
        _: &(),
        _: &R,
        _: &mut (),
        _: &Measurement<N>,
        _: &Vector<N>,
    ) -> Vector<N> {
        Vector::zeros()
    }
}
