//! The first-order low-pass filter `1/(k s + 1)` of eqs. (6) and (18): `k x' + x = u`, `x(0) = 0`.
//!
//! Continuous time: [`LowPass::rate`] gives `x' = (u - x)/k`, integrated by the caller.
//! Sampled, with `u` held constant over each period `Ts` (zero-order hold), the exact solution is
//! `x[n+1] = a x[n] + (1 - a) u[n]` with `a = exp(-Ts/k)` ([`LowPass::discrete`]). It is exact
//! for a held input (the torque) and stable for any `Ts > 0`, unlike forward Euler, which needs
//! `Ts < 2k`.

use crate::error::{positive, Error};
use crate::Vector;

/// Filter constant `k > 0` \[s\] of `1/(k s + 1)`, eq. (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    k: f64,
}

impl LowPass {
    /// A filter with time constant `k` \[s\]; refuses `k <= 0` and non-finite `k`.
    pub fn new(k: f64) -> Result<Self, Error> {
        Ok(Self {
            k: positive("k", k)?,
        })
    }

    /// The time constant `k` \[s\].
    pub fn k(&self) -> f64 {
        self.k
    }

    /// `x' = (u - x) / k`.
    pub fn rate<const N: usize>(&self, x: &Vector<N>, u: &Vector<N>) -> Vector<N> {
        (u - x) / self.k
    }

    /// The exact zero-order-hold discretization for sample period `ts`.
    pub fn discrete(&self, ts: f64) -> Result<DiscreteLowPass, Error> {
        let ts = positive("Ts", ts)?;
        Ok(DiscreteLowPass {
            a: libm::exp(-ts / self.k),
        })
    }
}

/// What the sampled USDE and MUDE cache for a period `Ts`: the exact filter and the gain
/// `(1 - a)/Ts` that replaces `1/k` (it tends to `1/k` as `Ts -> 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledFilter {
    /// The exact discrete filter.
    pub filter: DiscreteLowPass,
    /// `(1 - a) / Ts` [1/s].
    pub gain: f64,
}

impl LowPass {
    /// The exact filter for period `ts` with the matching gain `(1 - a)/Ts`.
    pub fn sampled(&self, ts: f64) -> Result<SampledFilter, Error> {
        let filter = self.discrete(ts)?;
        Ok(SampledFilter {
            filter,
            gain: (1.0 - filter.a()) / ts,
        })
    }
}

/// `x[n+1] = a x[n] + (1 - a) u[n]`, `a = exp(-Ts/k)`: the exact sampled form of [`LowPass`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscreteLowPass {
    a: f64,
}

impl DiscreteLowPass {
    /// The pole `a = exp(-Ts/k)`, in `(0, 1)`.
    pub fn a(&self) -> f64 {
        self.a
    }

    /// One update: returns `a x + (1 - a) u`.
    pub fn next<const N: usize>(&self, x: &Vector<N>, u: &Vector<N>) -> Vector<N> {
        x * self.a + u * (1.0 - self.a)
    }
}
