//! The generalized momentum observer (GMO) of De Luca et al. (2003, 2006): the estimator most
//! used on industrial arms. Not in the paper; the fifth baseline.
//!
//! With the momentum `p = M q'` and, by Property 1, `p' = tau + d + C^T q' - G = tau + d - beta`
//! (De Luca's `beta = G - C^T q'`):
//!
//! ```text
//! r = K_O (p(t) - p(0) - integral_0^t (tau - beta + r) ds),   so   r' = K_O (d - r)
//! ```
//!
//! Reads `F = M q'` and `beta` (from `M`, the Christoffel `C` and `G`). In continuous time with the exact
//! model and `K_O = I/k` it coincides with the MUDE: by Property 1, `H = -C^T q' + G`, and both
//! are `d` through `1/(k s + 1)`.
//!
//! **Sampled.** As run on industrial controllers: the integral by forward Euler over the
//! interval `h` since the last sample, with the average applied torque `tau_bar`,
//! `I[n] = I[n-1] + h (tau_bar - beta[n-1] + r[n-1])`, and `r[n] = K_O (p[n] - p[0] - I[n])`;
//! `p[0]` is the momentum at the first sample, where `r = 0`.

use super::{state_vector, Estimator, Quantity};
use crate::error::{positive, positive_definite, Error};
use crate::model::{Needs, Terms};
use crate::{Matrix, Real, Vector};

/// GMO parameters: the observer gain `K_O`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gmo<const N: usize, T = f64> {
    k_o: Matrix<N, T>,
}

impl<T: Real, const N: usize> Gmo<N, T> {
    /// A GMO with a symmetric positive definite gain `K_O` [1/s].
    pub fn new(k_o: Matrix<N, T>) -> Result<Self, Error> {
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
    pub fn with_filter_constant(k: T) -> Result<Self, Error> {
        let k = positive("k", k)?;
        Self::new(Matrix::<N, T>::identity() / k)
    }

    /// The gain `K_O`.
    pub fn k_o(&self) -> &Matrix<N, T> {
        &self.k_o
    }
}

/// GMO continuous state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmoState<const N: usize, T = f64> {
    /// Initial momentum `p(0) = M(q(0)) q'(0)`; constant.
    pub p0: Vector<N, T>,
    /// The integral of `tau - beta + r`.
    pub integral: Vector<N, T>,
}
state_vector!(GmoState { p0, integral });

/// GMO sampled memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmoMemory<const N: usize, T = f64> {
    /// Whether a sample has been taken (`p0` is set).
    pub started: bool,
    /// The momentum at the first sample.
    pub p0: Vector<N, T>,
    /// The integral of `tau - beta + r`.
    pub integral: Vector<N, T>,
    /// `r - beta` at the last sample.
    pub last: Vector<N, T>,
}

impl<T: Real, const N: usize> Estimator<N, T> for Gmo<N, T> {
    type State = GmoState<N, T>;
    type Memory = GmoMemory<N, T>;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NEEDS: Needs = Needs {
        momentum: true,
        beta: true,
        ..Needs::NONE
    };

    fn initial_state(&self, terms: &Terms<N, T>) -> GmoState<N, T> {
        GmoState {
            p0: terms.momentum,
            integral: Vector::zeros(),
        }
    }

    fn estimate(&self, state: &GmoState<N, T>, terms: &Terms<N, T>) -> Vector<N, T> {
        self.k_o * (terms.momentum - state.p0 - state.integral)
    }

    fn derivative(
        &self,
        state: &GmoState<N, T>,
        terms: &Terms<N, T>,
        tau: &Vector<N, T>,
    ) -> GmoState<N, T> {
        let r = self.estimate(state, terms);
        GmoState {
            p0: Vector::zeros(),
            integral: tau - terms.beta + r,
        }
    }

    fn memory(&self) -> GmoMemory<N, T> {
        GmoMemory {
            started: false,
            p0: Vector::zeros(),
            integral: Vector::zeros(),
            last: Vector::zeros(),
        }
    }

    fn step(
        &self,
        m: &mut GmoMemory<N, T>,
        terms: &Terms<N, T>,
        h: T,
        tau_bar: &Vector<N, T>,
    ) -> Vector<N, T> {
        if m.started {
            m.integral += (tau_bar + m.last) * h;
        } else {
            m.started = true;
            m.p0 = terms.momentum;
        }
        let r = self.k_o * (terms.momentum - m.p0 - m.integral);
        m.last = r - terms.beta;
        r
    }
}
