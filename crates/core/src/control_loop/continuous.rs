//! [`ContinuousLoop`]: the same composition in continuous time, for a simulator that integrates
//! the estimator state with the plant.

use super::{LoopOutput, Status};
use crate::controller::Controller;
use crate::estimator::Estimator;
use crate::model::{Data, RobotModel};
use crate::signal::{Measurement, Reference};
use crate::{Real, Vector};

/// A continuous-time estimator and a controller.
#[derive(Debug, Clone, Copy)]
pub struct ContinuousLoop<E, C> {
    estimator: E,
    controller: C,
}

impl<E, C> ContinuousLoop<E, C> {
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

    /// The estimator state at `t = 0` for the first measurement `y0`.
    pub fn init_state<T: Real, const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        y0: &Measurement<N, T>,
    ) -> E::State
    where
        E: Estimator<N, T>,
    {
        let mut data = model.data();
        model.update(&mut data, &y0.q, &y0.qd, E::NEEDS);
        self.estimator.initial_state(&data.terms)
    }

    /// Torque and estimate at one instant; fills `data` at `y` (reuse it for
    /// [`ContinuousLoop::derivative`] at the same instant).
    pub fn output<T: Real, const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        data: &mut Data<N, T, R::Kinematics>,
        state: &E::State,
        y: &Measurement<N, T>,
        r: &Reference<N, T>,
    ) -> LoopOutput<N, T>
    where
        E: Estimator<N, T>,
        C: Controller<N, T>,
    {
        model.update(data, &y.q, &y.qd, E::NEEDS.or(C::NEEDS));
        let estimate = self.estimator.estimate(state, &data.terms);
        let tau = self.controller.torque(model, data, r, &estimate);
        LoopOutput {
            tau,
            estimate,
            residual: None,
            status: Status::Ok,
        }
    }

    /// The estimator state's rate under torque `tau`, at the instant `data` was filled for.
    pub fn derivative<T: Real, const N: usize, K>(
        &self,
        data: &Data<N, T, K>,
        state: &E::State,
        tau: &Vector<N, T>,
    ) -> E::State
    where
        E: Estimator<N, T>,
    {
        self.estimator.derivative(state, &data.terms, tau)
    }
}
