//! The modified unknown disturbance estimator (MUDE), eqs. (18) and (20).
//!
//! Knows `M, C, G`, so `H = -M' q' + C q' + G` of eq. (2) is available. With the filters of
//! eq. (18) on `F`, `H` and `tau` (constant `k`, zero initial states):
//!
//! ```text
//! d_hat = (F - F_f) / k + H_f - tau_f                               (20)
//! ```
//!
//! Lemma 4: `d~' = -d~/k + d'`, so a constant `d` is recovered exactly (Remark 3).
//!
//! **Sampled, on a measured period.** As for the USDE: over the interval `h` since the last
//! sample, `a = exp(-h/k)`, the average applied torque `tau_bar`, and `H` held at its value of
//! the last sample (the exact filter of a held input):
//!
//! ```text
//! d_hat[n] = a d_hat[n-1] + (1-a) ((F[n] - F[n-1])/h + H[n-1] - tau_bar)
//!          = a d_hat[n-1] + (1-a) (d_bar - (H_bar - H[n-1]))
//! ```
//!
//! where bars are averages over the interval (because `F' = tau + d - H`). For a constant `h`
//! it equals (20) with every filter the exact filter of the previous sample,
//! `d_hat[n] = (1-a)/Ts (F[n] - F_f[n]) + H_f[n] - tau_f[n]`, and it stays exact when `h`
//! changes. Unlike the USDE, `H` is not held, so the MUDE carries the bias `H_bar - H[n-1]`,
//! about `h H'/2`, which vanishes when `H` is constant (at rest, or a constant gravity load) and
//! falls linearly with `h`.

use super::{state_vector, Estimator, Quantity};
use crate::error::Error;
use crate::filter::{LowPass, Pole};
use crate::model::{Needs, Terms};
use crate::{Real, Vector};

/// MUDE parameters: the filter constant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mude<T = f64> {
    filter: LowPass<T>,
}

impl<T: Real> Mude<T> {
    /// A MUDE with filter constant `k > 0` \[s\], eq. (18).
    ///
    /// ```
    /// assert!(usde_core::estimator::Mude::new(0.3).is_ok());
    /// assert!(usde_core::estimator::Mude::new(f64::NAN).is_err());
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

/// MUDE continuous state: `F_f`, `H_f` and `tau_f` of eq. (18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudeState<const N: usize, T = f64> {
    /// Filtered momentum `F_f`.
    pub f_f: Vector<N, T>,
    /// Filtered `H_f`.
    pub h_f: Vector<N, T>,
    /// Filtered torque `tau_f`.
    pub tau_f: Vector<N, T>,
}
state_vector!(MudeState { f_f, h_f, tau_f });

/// MUDE sampled memory: the last estimate, momentum and `H`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudeMemory<const N: usize, T = f64> {
    /// `d_hat[n-1]`.
    pub d_hat: Vector<N, T>,
    /// `F[n-1]`.
    pub f_prev: Vector<N, T>,
    /// `H[n-1]`.
    pub h_prev: Vector<N, T>,
    /// The pole of the last interval.
    pub pole: Pole<T>,
}

impl<T: Real, const N: usize> Estimator<N, T> for Mude<T> {
    type State = MudeState<N, T>;
    type Memory = MudeMemory<N, T>;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NEEDS: Needs = Needs {
        momentum: true,
        h: true,
        ..Needs::NONE
    };

    fn initial_state(&self, _terms: &Terms<N, T>) -> MudeState<N, T> {
        MudeState {
            f_f: Vector::zeros(),
            h_f: Vector::zeros(),
            tau_f: Vector::zeros(),
        }
    }

    fn estimate(&self, state: &MudeState<N, T>, terms: &Terms<N, T>) -> Vector<N, T> {
        (terms.momentum - state.f_f) / self.k() + state.h_f - state.tau_f
    }

    fn derivative(
        &self,
        state: &MudeState<N, T>,
        terms: &Terms<N, T>,
        tau: &Vector<N, T>,
    ) -> MudeState<N, T> {
        MudeState {
            f_f: self.filter.rate(&state.f_f, &terms.momentum),
            h_f: self.filter.rate(&state.h_f, &terms.h),
            tau_f: self.filter.rate(&state.tau_f, tau),
        }
    }

    fn memory(&self) -> MudeMemory<N, T> {
        MudeMemory {
            d_hat: Vector::zeros(),
            f_prev: Vector::zeros(),
            h_prev: Vector::zeros(),
            pole: Pole::new(),
        }
    }

    fn step(
        &self,
        m: &mut MudeMemory<N, T>,
        terms: &Terms<N, T>,
        h: T,
        tau_bar: &Vector<N, T>,
    ) -> Vector<N, T> {
        let a = m.pole.at(&self.filter, h);
        let d_bar = (terms.momentum - m.f_prev) / h + m.h_prev - tau_bar;
        m.d_hat = m.d_hat * a + d_bar * (T::one() - a);
        m.f_prev = terms.momentum;
        m.h_prev = terms.h;
        m.d_hat
    }
}
