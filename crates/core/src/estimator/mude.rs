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
//! **Sampled.** As for the USDE: `a = exp(-Ts/k)`, `1/k -> (1-a)/Ts`, and every filter is the
//! exact filter of the previous sample (`F[n-1]`, `H[n-1]`, held `tau[n-1]`):
//!
//! ```text
//! d_hat[n] = (1-a)/Ts (F[n] - F_f[n]) + H_f[n] - tau_f[n]
//! d_hat[n] = a d_hat[n-1] + (1-a) (d_bar[n-1] - (H_bar[n-1] - H[n-1]))
//! ```
//!
//! where bars are averages over `[t_{n-1}, t_n]` (because `F' = tau + d - H`). The identity is
//! exact to rounding; unlike the USDE, `H` is not held, so the MUDE carries the bias
//! `H_bar - H[n-1]`, about `Ts H'/2`, which vanishes when `H` is constant (at rest, or a constant
//! gravity load) and falls linearly with `Ts`.

use super::{state_vector, Estimator, Quantity};
use crate::error::Error;
use crate::filter::{LowPass, SampledFilter};
use crate::model::RobotModel;
use crate::signal::Measurement;
use crate::Vector;

/// MUDE parameters: the filter constant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mude {
    filter: LowPass,
}

impl Mude {
    /// A MUDE with filter constant `k > 0` \[s\], eq. (18).
    ///
    /// ```
    /// assert!(usde_core::estimator::Mude::new(0.3).is_ok());
    /// assert!(usde_core::estimator::Mude::new(f64::NAN).is_err());
    /// ```
    pub fn new(k: f64) -> Result<Self, Error> {
        Ok(Self {
            filter: LowPass::new(k)?,
        })
    }

    /// The filter constant `k` \[s\].
    pub fn k(&self) -> f64 {
        self.filter.k()
    }
}

/// MUDE state: `F_f`, `H_f` and `tau_f` of eq. (18).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MudeState<const N: usize> {
    /// Filtered momentum `F_f`.
    pub f_f: Vector<N>,
    /// Filtered `H_f`.
    pub h_f: Vector<N>,
    /// Filtered torque `tau_f`.
    pub tau_f: Vector<N>,
}
state_vector!(MudeState { f_f, h_f, tau_f });

impl<const N: usize> Estimator<N> for Mude {
    type State = MudeState<N>;
    type Coefficients = SampledFilter;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NAME: &'static str = "mude";

    fn initial_state<R: RobotModel<N>>(&self, _model: &R, _y: &Measurement<N>) -> MudeState<N> {
        MudeState {
            f_f: Vector::zeros(),
            h_f: Vector::zeros(),
            tau_f: Vector::zeros(),
        }
    }

    fn estimate<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &MudeState<N>,
        y: &Measurement<N>,
    ) -> Vector<N> {
        let f = model.momentum(&y.q, &y.qd);
        (f - state.f_f) / self.k() + state.h_f - state.tau_f
    }

    fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &MudeState<N>,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> MudeState<N> {
        let f = model.momentum(&y.q, &y.qd);
        let h = model.h(&y.q, &y.qd);
        MudeState {
            f_f: self.filter.rate(&state.f_f, &f),
            h_f: self.filter.rate(&state.h_f, &h),
            tau_f: self.filter.rate(&state.tau_f, tau),
        }
    }

    fn coefficients(&self, ts: f64) -> Result<SampledFilter, Error> {
        self.filter.sampled(ts)
    }

    fn step<R: RobotModel<N>>(
        &self,
        c: &SampledFilter,
        model: &R,
        state: &mut MudeState<N>,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N> {
        state.tau_f = c.filter.next(&state.tau_f, tau_prev);
        let f = model.momentum(&y.q, &y.qd);
        let h = model.h(&y.q, &y.qd);
        let d_hat = (f - state.f_f) * c.gain + state.h_f - state.tau_f;
        state.f_f = c.filter.next(&state.f_f, &f);
        state.h_f = c.filter.next(&state.h_f, &h);
        d_hat
    }
}
