//! The first-order low-pass filter `1/(k s + 1)` of eqs. (6) and (18): `k x' + x = u`, `x(0) = 0`.
//!
//! Continuous time: [`LowPass::rate`] gives `x' = (u - x)/k`, integrated by the caller.
//! Sampled, with `u` held constant over an interval of length `h` (zero-order hold), the exact
//! solution is `x[n+1] = a x[n] + (1 - a) u[n]` with `a = exp(-h/k)`. It is exact for a held
//! input (the torque) and stable for any `h > 0`, unlike forward Euler, which needs `h < 2k`.
//! The interval may change from tick to tick (a measured period): [`Pole`] recomputes `a` only
//! when `h` changes, so a fixed-period loop pays for one `exp` in all.

use crate::error::{positive, Error};
use crate::{Real, Vector};

/// Filter constant `k > 0` \[s\] of `1/(k s + 1)`, eq. (6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass<T = f64> {
    k: T,
}

impl<T: Real> LowPass<T> {
    /// A filter with time constant `k` \[s\]; refuses `k <= 0` and non-finite `k`.
    pub fn new(k: T) -> Result<Self, Error> {
        Ok(Self {
            k: positive("k", k)?,
        })
    }

    /// The time constant `k` \[s\].
    pub fn k(&self) -> T {
        self.k
    }

    /// `x' = (u - x) / k`.
    pub fn rate<const N: usize>(&self, x: &Vector<N, T>, u: &Vector<N, T>) -> Vector<N, T> {
        (u - x) / self.k
    }

    /// The pole `a = exp(-h/k)` of the exact filter over an interval `h` \[s\].
    pub fn pole(&self, h: T) -> T {
        (-h / self.k).exp()
    }
}

/// The pole `a = exp(-h/k)` of the last interval `h`. Kept in a sampled memory (an estimator's,
/// the loop's velocity filter); recomputed only when `h` changes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pole<T = f64> {
    h: T,
    a: T,
}

impl<T: Real> Pole<T> {
    /// Not yet computed for any interval.
    pub fn new() -> Self {
        Self {
            h: T::zero(),
            a: T::zero(),
        }
    }

    /// `a = exp(-h/k)` for filter `filter` over the interval `h > 0`.
    #[inline]
    pub fn at(&mut self, filter: &LowPass<T>, h: T) -> T {
        if h != self.h {
            self.h = h;
            self.a = filter.pole(h);
        }
        self.a
    }
}

impl<T: Real> Default for Pole<T> {
    fn default() -> Self {
        Self::new()
    }
}
