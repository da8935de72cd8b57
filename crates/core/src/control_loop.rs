//! An estimator and a controller composed into one loop, with the order within a tick fixed:
//!
//! 1. measure `y[n]`;
//! 2. the estimator updates from `y[n]` and `tau[n-1]` (the torque held over the last period);
//! 3. the controller computes `tau[n]` from `y[n]`, the reference and the estimate;
//! 4. the plant advances under `tau[n]`, held until `n + 1`.
//!
//! The torque does not feed through to the estimate within a tick, so there is no algebraic
//! loop. [`SampledLoop::step`] is what goes into a real-time loop: it allocates nothing, locks
//! nothing and prints nothing. [`ContinuousLoop`] is the same composition in continuous time,
//! for a simulator that integrates the estimator state with the plant.

use crate::controller::Controller;
use crate::error::Error;
use crate::estimator::{Estimator, Sampled};
use crate::model::RobotModel;
use crate::signal::{Measurement, Reference};
use crate::Vector;

/// What one tick produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOutput<const N: usize> {
    /// The torque `tau[n]` to apply (and hold) until the next tick.
    pub tau: Vector<N>,
    /// The estimator's output at `n` (`eps_hat` or `d_hat`).
    pub estimate: Vector<N>,
}

/// The state of a sampled loop: the estimator's state and the torque of the last tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopState<S, const N: usize> {
    /// The estimator's state.
    pub estimator: S,
    /// `tau[n-1]`, zero before the first tick.
    pub tau_prev: Vector<N>,
}

/// A sampled estimator and a controller.
#[derive(Debug, Clone, Copy)]
pub struct SampledLoop<E: Estimator<N>, C: Controller<N>, const N: usize> {
    estimator: Sampled<E, N>,
    controller: C,
}

impl<E: Estimator<N>, C: Controller<N>, const N: usize> SampledLoop<E, C, N> {
    /// Composes `estimator` and `controller` at sample period `ts` \[s\].
    pub fn new(estimator: E, controller: C, ts: f64) -> Result<Self, Error> {
        Ok(Self {
            estimator: Sampled::new(estimator, ts)?,
            controller,
        })
    }

    /// The sampled estimator.
    pub fn estimator(&self) -> &Sampled<E, N> {
        &self.estimator
    }

    /// The sample period `Ts` \[s\].
    pub fn period(&self) -> f64 {
        self.estimator.period()
    }

    /// The state before the first tick, for the first measurement `y0`.
    pub fn init_state<R: RobotModel<N>>(
        &self,
        model: &R,
        y0: &Measurement<N>,
    ) -> LoopState<E::State, N> {
        LoopState {
            estimator: self.estimator.initial_state(model, y0),
            tau_prev: Vector::zeros(),
        }
    }

    /// One tick (steps 2 and 3 above).
    pub fn step<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &mut LoopState<E::State, N>,
        y: &Measurement<N>,
        r: &Reference<N>,
    ) -> LoopOutput<N> {
        let estimate = self
            .estimator
            .step(model, &mut state.estimator, y, &state.tau_prev);
        let tau = self.controller.torque(model, y, r, &estimate);
        state.tau_prev = tau;
        LoopOutput { tau, estimate }
    }
}

/// A continuous-time estimator and a controller.
#[derive(Debug, Clone, Copy)]
pub struct ContinuousLoop<E: Estimator<N>, C: Controller<N>, const N: usize> {
    estimator: E,
    controller: C,
}

impl<E: Estimator<N>, C: Controller<N>, const N: usize> ContinuousLoop<E, C, N> {
    /// Composes `estimator` and `controller`.
    pub fn new(estimator: E, controller: C) -> Self {
        Self {
            estimator,
            controller,
        }
    }

    /// The estimator.
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The estimator state at `t = 0`.
    pub fn init_state<R: RobotModel<N>>(&self, model: &R, y0: &Measurement<N>) -> E::State {
        self.estimator.initial_state(model, y0)
    }

    /// Torque and estimate at one instant.
    pub fn output<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &E::State,
        y: &Measurement<N>,
        r: &Reference<N>,
    ) -> LoopOutput<N> {
        let estimate = self.estimator.estimate(model, state, y);
        let tau = self.controller.torque(model, y, r, &estimate);
        LoopOutput { tau, estimate }
    }

    /// The estimator state's rate under torque `tau`.
    pub fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &E::State,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> E::State {
        self.estimator.derivative(model, state, y, tau)
    }
}
