//! The unknown system dynamics estimator (USDE), eqs. (6) and (9).
//!
//! Knows only `M(q)`. With `F = M q'` and the filters `k F_f' + F_f = F`, `k tau_f' + tau_f = tau`
//! (eq. 6, zero initial states), the lumped dynamics `eps = d - H` of eq. (4) are estimated as
//!
//! ```text
//! eps_hat = (F - F_f) / k - tau_f                                   (9)
//! ```
//!
//! with no acceleration and no `M^-1`. Lemma 2: `eps_hat = eps_f`, the output of the same filter
//! fed with `eps`; Theorem 1 bounds the error by `sqrt(eps~(0)^2 e^{-t/k} + k^2 lambda^2)`.
//!
//! **Sampled, exactly, on a measured period.** Over the interval `h` since the last sample,
//! `a = exp(-h/k)`, and the torque applied over it averages `tau_bar` (the held torque when it
//! was held). Because `F' = tau + eps`, `eps_bar = (F[n] - F[n-1])/h - tau_bar` is exactly the
//! average of `eps` over the interval, and the estimator is the discrete Lemma 2 itself:
//!
//! ```text
//! eps_hat[n] = a eps_hat[n-1] + (1 - a) ((F[n] - F[n-1])/h - tau_bar)
//! ```
//!
//! For a constant `h = Ts` this equals (9) sampled with the exact filters
//! `F_f[n+1] = a F_f[n] + (1-a) F[n]`, `tau_f[n] = a tau_f[n-1] + (1-a) tau[n-1]` and `1/k`
//! replaced by `(1-a)/Ts`, that is `eps_hat[n] = (1-a)/Ts (F[n] - F_f[n]) - tau_f[n]`; but
//! unlike that form it stays exact when `h` changes (the `F_f` terms stop cancelling when the
//! gain `(1-a)/h` changes). The memory starts at zero (`F_f(0) = 0`), so the
//! first sample gives `(1-a)/h F[0]`, as (9) does. A constant `eps` is recovered exactly once
//! the transient `a^n` has died out. `(1-a)/h -> 1/k` as `h -> 0`.
//!
//! **The residual** ([`Estimator::residual`]). By eq. (4) `d = eps + H`, and by Lemma 2
//! `eps_hat = eps_f`, so `eps_hat + H_f` estimates `d_f`, the same filtered disturbance as the
//! MUDE's and the GMO's `d_hat`. `H_f` is `H` through this filter, the same pole `a`, with `H`'s
//! average over the interval taken as the mean of its ends:
//!
//! ```text
//! H_f[n] = a H_f[n-1] + (1 - a) (H[n] + H[n-1]) / 2,      H[-1] = H[0],  H_f from zero
//! ```
//!
//! It needs the whole model (`C`, `G`, the known friction), as the others' residuals do; the
//! estimate and the controller (15) still need only `M`.

use super::{state_vector, Estimator, Quantity};
use crate::error::Error;
use crate::filter::{LowPass, Pole};
use crate::model::{Needs, Terms};
use crate::{Real, Vector};

/// USDE parameters: the filter constant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usde<T = f64> {
    filter: LowPass<T>,
}

impl<T: Real> Usde<T> {
    /// A USDE with filter constant `k > 0` \[s\], eq. (6); the paper uses 0.01 in simulation and 0.3
    /// on the test-rig (Remark 2: smaller `k`, smaller bias, more noise).
    ///
    /// ```
    /// assert!(usde_core::estimator::Usde::new(0.01).is_ok());
    /// assert!(usde_core::estimator::Usde::new(0.0).is_err());
    /// assert!(usde_core::estimator::Usde::new(0.01_f32).is_ok());
    /// ```
    pub fn new(k: T) -> Result<Self, Error> {
        Ok(Self {
            filter: LowPass::new(k)?,
        })
    }

    /// The filter constant `k` \[s\].
    pub fn k(&self) -> T {
        self.filter.k()
    }
}

/// USDE continuous state: the filtered momentum `F_f` and filtered torque `tau_f` of eq. (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdeState<const N: usize, T = f64> {
    /// `F_f`, the filtered `F = M q'`.
    pub f_f: Vector<N, T>,
    /// `tau_f`, the filtered torque.
    pub tau_f: Vector<N, T>,
}
state_vector!(UsdeState { f_f, tau_f });

/// USDE sampled memory: the last estimate and the last momentum (and, for the residual, the
/// filtered `H` and the last `H`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdeMemory<const N: usize, T = f64> {
    /// `eps_hat[n-1]`.
    pub eps_hat: Vector<N, T>,
    /// `F[n-1]`.
    pub f_prev: Vector<N, T>,
    /// The pole of the last interval.
    pub pole: Pole<T>,
    /// `H_f[n-1]`, the residual's filtered `H`.
    pub h_f: Vector<N, T>,
    /// `H[n-1]`, if the residual has run.
    pub h_prev: Option<Vector<N, T>>,
}

impl<T: Real, const N: usize> Estimator<N, T> for Usde<T> {
    type State = UsdeState<N, T>;
    type Memory = UsdeMemory<N, T>;
    const QUANTITY: Quantity = Quantity::LumpedDynamics;
    const NEEDS: Needs = Needs {
        momentum: true,
        ..Needs::NONE
    };

    fn initial_state(&self, _terms: &Terms<N, T>) -> UsdeState<N, T> {
        UsdeState {
            f_f: Vector::zeros(),
            tau_f: Vector::zeros(),
        }
    }

    fn estimate(&self, state: &UsdeState<N, T>, terms: &Terms<N, T>) -> Vector<N, T> {
        (terms.momentum - state.f_f) / self.k() - state.tau_f
    }

    fn derivative(
        &self,
        state: &UsdeState<N, T>,
        terms: &Terms<N, T>,
        tau: &Vector<N, T>,
    ) -> UsdeState<N, T> {
        UsdeState {
            f_f: self.filter.rate(&state.f_f, &terms.momentum),
            tau_f: self.filter.rate(&state.tau_f, tau),
        }
    }

    fn memory(&self) -> UsdeMemory<N, T> {
        UsdeMemory {
            eps_hat: Vector::zeros(),
            f_prev: Vector::zeros(),
            pole: Pole::new(),
            h_f: Vector::zeros(),
            h_prev: None,
        }
    }

    fn step(
        &self,
        m: &mut UsdeMemory<N, T>,
        terms: &Terms<N, T>,
        h: T,
        tau_bar: &Vector<N, T>,
    ) -> Vector<N, T> {
        let a = m.pole.at(&self.filter, h);
        let f = terms.momentum;
        let eps_bar = (f - m.f_prev) / h - tau_bar;
        m.eps_hat = m.eps_hat * a + eps_bar * (T::one() - a);
        m.f_prev = f;
        m.eps_hat
    }

    const RESIDUAL_NEEDS: Needs = Needs {
        h: true,
        ..Needs::NONE
    };

    fn residual(
        &self,
        m: &mut UsdeMemory<N, T>,
        terms: &Terms<N, T>,
        h: T,
        eps_hat: &Vector<N, T>,
    ) -> Vector<N, T> {
        let a = m.pole.at(&self.filter, h);
        let before = m.h_prev.unwrap_or(terms.h);
        let gain = (T::one() - a) * T::of(0.5);
        m.h_f = Vector::from_fn(|j, _| a * m.h_f[j] + gain * (terms.h[j] + before[j]));
        m.h_prev = Some(terms.h);
        eps_hat + m.h_f
    }
}
