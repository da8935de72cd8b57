//! The generalized momentum observer (GMO) of De Luca et al. (2003, 2006): the estimator most
//! used on industrial arms. Not in the paper; the fifth baseline.
//!
//! With the momentum `p = M q'` and, by Property 1, `p' = tau + d + C^T q' - G`:
//!
//! ```text
//! r = K_O (p(t) - p(0) - integral_0^t (tau + C^T q' - G + r) ds),   so   r' = K_O (d - r)
//! ```
//!
//! Needs `M`, the Christoffel `C` (through `C^T q'`) and `G`. In continuous time with the exact
//! model and `K_O = I/k` it coincides with the MUDE: by Property 1, `H = -C^T q' + G`, and both
//! are `d` through `1/(k s + 1)`.
//!
//! **Sampled.** As run on industrial controllers: the integral by forward Euler,
//! `I[n] = I[n-1] + Ts (tau[n-1] + C^T q'[n-1] - G[n-1] + r[n-1])`, and
//! `r[n] = K_O (p[n] - p(0) - I[n])`.

use super::{state_vector, Estimator, Quantity};
use crate::error::{positive, positive_definite, Error};
use crate::model::RobotModel;
use crate::signal::Measurement;
use crate::{Matrix, Vector};

/// GMO parameters: the observer gain `K_O`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gmo<const N: usize> {
    k_o: Matrix<N>,
}

impl<const N: usize> Gmo<N> {
    /// A GMO with a symmetric positive definite gain `K_O` [1/s].
    pub fn new(k_o: Matrix<N>) -> Result<Self, Error> {
        Ok(Self {
            k_o: positive_definite("K_O", k_o)?,
        })
    }

    /// `K_O = I / k`: the bandwidth of a USDE or MUDE with filter constant `k` \[s\].
    ///
    /// ```
    /// let gmo = usde_core::estimator::Gmo::<2>::with_filter_constant(0.01).unwrap();
    /// assert_eq!(gmo.k_o()[(0, 0)], 100.0);
    /// ```
    pub fn with_filter_constant(k: f64) -> Result<Self, Error> {
        let k = positive("k", k)?;
        Self::new(Matrix::<N>::identity() / k)
    }

    /// The gain `K_O`.
    pub fn k_o(&self) -> &Matrix<N> {
        &self.k_o
    }

    fn residual<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &GmoState<N>,
        y: &Measurement<N>,
    ) -> Vector<N> {
        self.k_o * (model.momentum(&y.q, &y.qd) - state.p0 - state.integral)
    }

    /// `C^T q' - G`, the model part of the integrand.
    fn model_part<R: RobotModel<N>>(&self, model: &R, y: &Measurement<N>) -> Vector<N> {
        model.coriolis_matrix(&y.q, &y.qd).transpose() * y.qd - model.gravity(&y.q)
    }
}

/// GMO state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmoState<const N: usize> {
    /// Initial momentum `p(0) = M(q(0)) q'(0)`; constant.
    pub p0: Vector<N>,
    /// The integral of `tau + C^T q' - G + r`.
    pub integral: Vector<N>,
    /// Sampled only: `C^T q' - G + r` at the last sample.
    pub last: Vector<N>,
}
state_vector!(GmoState { p0, integral, last });

/// Cached sampled coefficients of the GMO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmoCoefficients {
    ts: f64,
}

impl<const N: usize> Estimator<N> for Gmo<N> {
    type State = GmoState<N>;
    type Coefficients = GmoCoefficients;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NAME: &'static str = "gmo";

    fn initial_state<R: RobotModel<N>>(&self, model: &R, y: &Measurement<N>) -> GmoState<N> {
        GmoState {
            p0: model.momentum(&y.q, &y.qd),
            integral: Vector::zeros(),
            last: Vector::zeros(),
        }
    }

    fn estimate<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &GmoState<N>,
        y: &Measurement<N>,
    ) -> Vector<N> {
        self.residual(model, state, y)
    }

    fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &GmoState<N>,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> GmoState<N> {
        let r = self.residual(model, state, y);
        GmoState {
            p0: Vector::zeros(),
            integral: tau + self.model_part(model, y) + r,
            last: Vector::zeros(),
        }
    }

    fn coefficients(&self, ts: f64) -> Result<GmoCoefficients, Error> {
        Ok(GmoCoefficients {
            ts: positive("Ts", ts)?,
        })
    }

    fn step<R: RobotModel<N>>(
        &self,
        c: &GmoCoefficients,
        model: &R,
        state: &mut GmoState<N>,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N> {
        state.integral += (tau_prev + state.last) * c.ts;
        let r = self.residual(model, state, y);
        state.last = self.model_part(model, y) + r;
        r
    }
}
