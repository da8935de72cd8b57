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
//! **Sampled, exactly.** With `a = exp(-Ts/k)`, filters `F_f[n+1] = a F_f[n] + (1-a) F[n]`,
//! `tau_f[n] = a tau_f[n-1] + (1-a) tau[n-1]` (exact for the held torque), and `1/k` replaced by
//! `(1-a)/Ts`:
//!
//! ```text
//! eps_hat[n] = (1-a)/Ts (F[n] - F_f[n]) - tau_f[n]
//! ```
//!
//! Subtracting `a eps_hat[n-1]` gives the discrete Lemma 2, exact to rounding:
//! `eps_hat[n] = a eps_hat[n-1] + (1-a) eps_bar[n-1]`, where
//! `eps_bar[n-1] = (F[n] - F[n-1])/Ts - tau[n-1]` is, because `F' = tau + eps` and `tau` is held,
//! exactly the average of `eps` over `[t_{n-1}, t_n]`. A constant `eps` is recovered exactly
//! once the transient `a^n` has died out. `(1-a)/Ts -> 1/k` as `Ts -> 0`.

use super::{state_vector, Estimator, Quantity};
use crate::error::Error;
use crate::filter::{LowPass, SampledFilter};
use crate::model::RobotModel;
use crate::signal::Measurement;
use crate::Vector;

/// USDE parameters: the filter constant `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Usde {
    filter: LowPass,
}

impl Usde {
    /// A USDE with filter constant `k > 0` \[s\], eq. (6); the paper uses 0.01 in simulation and 0.3
    /// on the test-rig (Remark 2: smaller `k`, smaller bias, more noise).
    ///
    /// ```
    /// assert!(usde_core::estimator::Usde::new(0.01).is_ok());
    /// assert!(usde_core::estimator::Usde::new(0.0).is_err());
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

/// USDE state: the filtered momentum `F_f` and filtered torque `tau_f` of eq. (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UsdeState<const N: usize> {
    /// `F_f`, the filtered `F = M q'`.
    pub f_f: Vector<N>,
    /// `tau_f`, the filtered torque.
    pub tau_f: Vector<N>,
}
state_vector!(UsdeState { f_f, tau_f });

impl<const N: usize> Estimator<N> for Usde {
    type State = UsdeState<N>;
    type Coefficients = SampledFilter;
    const QUANTITY: Quantity = Quantity::LumpedDynamics;
    const NAME: &'static str = "usde";

    fn initial_state<R: RobotModel<N>>(&self, _model: &R, _y: &Measurement<N>) -> UsdeState<N> {
        UsdeState {
            f_f: Vector::zeros(),
            tau_f: Vector::zeros(),
        }
    }

    fn estimate<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &UsdeState<N>,
        y: &Measurement<N>,
    ) -> Vector<N> {
        let f = model.momentum(&y.q, &y.qd);
        (f - state.f_f) / self.k() - state.tau_f
    }

    fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &UsdeState<N>,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> UsdeState<N> {
        let f = model.momentum(&y.q, &y.qd);
        UsdeState {
            f_f: self.filter.rate(&state.f_f, &f),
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
        state: &mut UsdeState<N>,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N> {
        state.tau_f = c.filter.next(&state.tau_f, tau_prev);
        let f = model.momentum(&y.q, &y.qd);
        let eps_hat = (f - state.f_f) * c.gain - state.tau_f;
        state.f_f = c.filter.next(&state.f_f, &f);
        eps_hat
    }
}
