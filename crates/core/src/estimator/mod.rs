//! Estimators of the unknown dynamics, behind one interface.
//!
//! | type | estimates | reads | law |
//! |---|---|---|---|
//! | [`Usde`] | `eps = d - H` | `F = M q'` | eqs. (6), (9) |
//! | [`Mude`] | `d` | `F`, `H` | eqs. (18), (20) |
//! | [`Ndo`] | `d` | `M` (for `M^-1`), `C q' + G` | Chen et al., paper section V |
//! | [`Gmo`] | `d` | `F`, `beta = G - C^T q'` | De Luca et al. (2003) |
//! | [`NoEstimator`] | nothing (zero) | | PD control |
//!
//! Each is its parameters (`&self`: validated once, shareable across threads). It reads the
//! model terms of the tick ([`Terms`]) that the loop's one dynamics pass filled for it (it
//! declares them in [`Estimator::NEEDS`]). The USDE, MUDE and GMO read only those terms; the
//! NDO's gain `L = sigma M^-1` is formed from the tick's `M` (a Cholesky solve), the one
//! model computation an estimator does itself.
//!
//! **Continuous time.** [`Estimator::State`] is what an integrator advances:
//! [`Estimator::estimate`] reads it, [`Estimator::derivative`] gives its rate.
//!
//! **Sampled.** [`Estimator::Memory`] is what only a sampled loop keeps (Drake keeps discrete
//! state apart from continuous state likewise). [`Estimator::step`] runs one tick from the
//! terms at `y[n]`, the length `h` of the interval since the last sample (measured, so it may
//! jitter) and the average torque `tau_bar` applied over it, and returns the estimate at `n`.
//! Each module states its realization and how exact it is for a changing `h`: the USDE is the
//! discrete Lemma 2 itself (exact), the MUDE is exact but for the bias `H_bar - H[n-1]` it
//! carries (`H` is not held between samples), the NDO's exponential scheme is exact with `L`
//! frozen over the interval, and the GMO integrates by forward Euler as industrial controllers
//! do. The step allocates nothing and runs in bounded time.
//!
//! **The residual.** [`Estimator::residual`] gives every kind's estimate of the external torque
//! (the filtered disturbance `d_f`) per tick, what detection and the wrench read: `d_hat` of the
//! MUDE, GMO and NDO as it is, and `eps_hat + H_f` of the USDE (eq. 4, `H` through the USDE's own
//! filter), which reads `H` from the tick only when a loop asks for the residual.

mod gmo;
mod mude;
mod ndo;
mod usde;

pub use gmo::{Gmo, GmoMemory, GmoState};
pub use mude::{Mude, MudeMemory, MudeState};
pub use ndo::{Ndo, NdoMemory, NdoScheme, NdoState};
pub use usde::{Usde, UsdeMemory, UsdeState};

use crate::model::{Needs, Terms};
use crate::{Real, Vector};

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
pub trait StateVector<T: Real = f64>: Clone + core::fmt::Debug + Send + Sync {
    /// Returns `self + h * rate`.
    fn add_scaled(&self, h: T, rate: &Self) -> Self;
    /// Whether every entry is finite.
    fn is_finite(&self) -> bool;
}

impl<T: Real> StateVector<T> for () {
    fn add_scaled(&self, _h: T, _rate: &Self) -> Self {}
    fn is_finite(&self) -> bool {
        true
    }
}

/// Implements [`StateVector`] for a struct whose fields are all nalgebra matrices or vectors.
macro_rules! state_vector {
    ($ty:ident { $($field:ident),+ }) => {
        impl<T: $crate::Real, const N: usize> $crate::estimator::StateVector<T> for $ty<N, T> {
            fn add_scaled(&self, h: T, rate: &Self) -> Self {
                Self { $($field: self.$field + rate.$field * h),+ }
            }
            fn is_finite(&self) -> bool {
                true $(&& $crate::all_finite(&self.$field))+
            }
        }
    };
}
pub(crate) use state_vector;

/// An estimator of unknown robot dynamics, usable in continuous time and sampled.
pub trait Estimator<const N: usize, T: Real = f64>: Clone + Send + Sync {
    /// Continuous time: the filter or observer states an integrator advances.
    type State: StateVector<T>;
    /// Sampled: what the estimator keeps from one tick to the next.
    type Memory: Copy + core::fmt::Debug + Send + Sync;
    /// What the estimate stands for.
    const QUANTITY: Quantity;
    /// The model terms it reads from each tick.
    const NEEDS: Needs;

    /// Continuous time: the state at `t = 0` for the first sample's terms (the paper's zero
    /// initial conditions).
    fn initial_state(&self, terms: &Terms<N, T>) -> Self::State;

    /// Continuous time: the estimate from the state and the current terms.
    fn estimate(&self, state: &Self::State, terms: &Terms<N, T>) -> Vector<N, T>;

    /// Continuous time: the rate of the state under torque `tau`.
    fn derivative(
        &self,
        state: &Self::State,
        terms: &Terms<N, T>,
        tau: &Vector<N, T>,
    ) -> Self::State;

    /// Sampled: the memory before the first sample.
    fn memory(&self) -> Self::Memory;

    /// Sampled: one tick. `terms` are at `y[n]`; `h > 0` is the time since the last sample (for
    /// the first sample, the nominal period: the filters start from zero as if at rest over it);
    /// `tau_bar` is the average torque applied over that interval.
    fn step(
        &self,
        memory: &mut Self::Memory,
        terms: &Terms<N, T>,
        h: T,
        tau_bar: &Vector<N, T>,
    ) -> Vector<N, T>;

    /// The terms [`Estimator::residual`] reads beyond [`Estimator::NEEDS`].
    const RESIDUAL_NEEDS: Needs = Needs::NONE;

    /// Sampled: the external-torque residual at the tick [`Estimator::step`] has just run, from
    /// its `estimate`, the same `terms` and `h`: an estimate of the filtered disturbance `d_f`
    /// (what collision detection, a tool wrench or a payload is read from). The default is the
    /// estimate itself, right for an estimator of `d` ([`Quantity::Disturbance`]) or of nothing;
    /// an estimator of anything else must override it (the USDE adds its filtered `H`).
    fn residual(
        &self,
        memory: &mut Self::Memory,
        terms: &Terms<N, T>,
        h: T,
        estimate: &Vector<N, T>,
    ) -> Vector<N, T> {
        let _ = (memory, terms, h);
        *estimate
    }
}

/// No estimate at all (`d_hat = 0`): with [`crate::controller::MudeControl`] this is PD control.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NoEstimator;

impl<T: Real, const N: usize> Estimator<N, T> for NoEstimator {
    type State = ();
    type Memory = ();
    const QUANTITY: Quantity = Quantity::Nothing;
    const NEEDS: Needs = Needs::NONE;

    fn initial_state(&self, _: &Terms<N, T>) {}

    fn estimate(&self, _: &(), _: &Terms<N, T>) -> Vector<N, T> {
        Vector::zeros()
    }

    fn derivative(&self, _: &(), _: &Terms<N, T>, _: &Vector<N, T>) {}

    fn memory(&self) {}

    fn step(&self, _: &mut (), _: &Terms<N, T>, _: T, _: &Vector<N, T>) -> Vector<N, T> {
        Vector::zeros()
    }
}
