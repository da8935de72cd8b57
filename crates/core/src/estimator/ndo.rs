//! The nonlinear disturbance observer (NDO) of Chen et al., as the paper states it in section V,
//! generalized to `n` joints.
//!
//! ```text
//! z'    = -L z + L (C q' + G - tau - p)
//! d_hat = z + p
//! p = sigma X q',  L = sigma X M^-1(q)
//! ```
//!
//! (the paper prints `C + G` for `C q' + G` and `d' = z + p` for `d_hat = z + p`, two typos).
//! `X` is the lower-triangular matrix of ones, so `p_i = sigma (q1' + ... + qi')`; for two joints
//! it is the paper's `[[1, 0], [1, 1]]`. Then `d_hat' = L (d - d_hat)`. Initial state
//! `z(0) = -p(q'(0))`, so `d_hat(0) = 0`. Reads `M` (for `M^-1`) and the bias `C q' + G`.
//!
//! **Sampled.** The continuous observer is `d_hat' = L (d - d_hat)` with a time-varying `L` whose
//! eigenvalues reach about 800 1/s on the SCARA with `sigma = 50`. Over one period, the
//! measurements give the interval measure of `d` without any acceleration signal beyond the
//! velocity increment that the `p` term already uses:
//! `d_bar[n-1] = M[n-1] (q'[n] - q'[n-1]) / h + C q'[n-1] + G[n-1] - tau_bar` over the interval
//! `h` since the last sample (measured; `tau_bar` the average applied torque). Both schemes are
//! the update `d_hat[n] = d_hat[n-1] + Gamma[n-1] (d_bar[n-1] - d_hat[n-1])`, and `z = d_hat - p`:
//!
//! * [`NdoScheme::ForwardEuler`]: `Gamma = h L`. Written in `z` this is exactly forward Euler on
//!   `z' = -L z + L (C q' + G - tau - p)`. Unbiased, but stable only while
//!   `h lambda_max(L) < 2` (about 1 at 800 Hz on the SCARA, see [`Ndo::euler_margin`]).
//! * [`NdoScheme::Exponential`] (default): `Gamma = I - exp(-h L)`, the exact solution of
//!   `d_hat' = L (d - d_hat)` for `L` and `d` frozen over the period. Stable for every `h`, and
//!   unbiased: a constant `d` is its fixed point. Freezing `L` in the `z` form instead (the
//!   "obvious" exponential integrator of the `z` equation) is biased, because the `p` increment
//!   is exact while the `z` update is not: its fixed point is off by `(I - e^{-h L})^-1 h L`.

use super::{state_vector, Estimator, Quantity};
use crate::error::{positive, Error};
use crate::linalg::expm;
use crate::model::{Needs, RobotModel, Terms};
use crate::{Matrix, Real, Vector};

/// How the sampled NDO integrates its observer state.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NdoScheme {
    /// `L` frozen over each interval, the linear update solved exactly with a matrix exponential.
    #[default]
    Exponential = 0,
    /// Forward Euler; stable while `h lambda_max(L) < 2`.
    ForwardEuler = 1,
}

crate::error::choices!(NdoScheme, "ndo_scheme", "\"exponential\" or \"forward-euler\"", {
    Exponential = "exponential",
    ForwardEuler = "forward-euler",
});

/// NDO parameters: the constant `sigma` of `p = sigma X q'` and the sampled scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ndo<T = f64> {
    sigma: T,
    scheme: NdoScheme,
}

impl<T: Real> Ndo<T> {
    /// An NDO with `sigma > 0` [1/s] (the paper: 50) and the default exponential scheme.
    ///
    /// ```
    /// assert!(usde_core::estimator::Ndo::new(50.0).is_ok());
    /// assert!(usde_core::estimator::Ndo::new(-1.0).is_err());
    /// ```
    pub fn new(sigma: T) -> Result<Self, Error> {
        Ok(Self {
            sigma: positive("sigma", sigma)?,
            scheme: NdoScheme::default(),
        })
    }

    /// The same observer with another sampled scheme.
    pub fn with_scheme(self, scheme: NdoScheme) -> Self {
        Self { scheme, ..self }
    }

    /// `sigma` [1/s].
    pub fn sigma(&self) -> T {
        self.sigma
    }

    /// The sampled scheme.
    pub fn scheme(&self) -> NdoScheme {
        self.scheme
    }

    /// `X`, the lower-triangular matrix of ones.
    pub fn x<const N: usize>() -> Matrix<N, T> {
        Matrix::<N, T>::from_fn(|i, j| if j <= i { T::one() } else { T::zero() })
    }

    /// `p(q') = sigma X q'`.
    pub fn p<const N: usize>(&self, qd: &Vector<N, T>) -> Vector<N, T> {
        Self::x::<N>() * qd * self.sigma
    }

    /// `L = sigma X M^-1` for the inertia matrix `m`. A singular `M` (never the case for a valid
    /// model) gives zero.
    pub fn gain_of<const N: usize>(&self, m: &Matrix<N, T>) -> Matrix<N, T> {
        let m_inv = m
            .cholesky()
            .map(|c| c.inverse())
            .unwrap_or_else(Matrix::zeros);
        Self::x::<N>() * m_inv * self.sigma
    }

    /// `L(q) = sigma X M^-1(q)`.
    pub fn gain<const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        q: &Vector<N, T>,
    ) -> Matrix<N, T> {
        self.gain_of(&model.mass_matrix(q))
    }

    /// Forward Euler's stability measure at `q`: `h` times the spectral radius of `L(q)`.
    /// For real positive eigenvalues, Euler on `z' = -L z` is stable while this stays below 2
    /// (`|1 - h lambda| < 1`).
    pub fn euler_margin<const N: usize, R: RobotModel<N, T>>(
        &self,
        model: &R,
        q: &Vector<N, T>,
        h: T,
    ) -> T {
        crate::linalg::spectral_radius(&self.gain(model, q)) * h
    }
}

/// NDO continuous state: the observer state `z`, with `d_hat = z + p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdoState<const N: usize, T = f64> {
    /// Observer state `z`.
    pub z: Vector<N, T>,
}
state_vector!(NdoState { z });

/// NDO sampled memory: `z` and what the coming update needs from the last sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdoMemory<const N: usize, T = f64> {
    /// Whether a sample has been taken.
    pub started: bool,
    /// Observer state `z`.
    pub z: Vector<N, T>,
    /// `L = sigma X M^-1` at the last sample.
    pub l: Matrix<N, T>,
    /// `M` at the last sample.
    pub m: Matrix<N, T>,
    /// `q'` at the last sample.
    pub qd: Vector<N, T>,
    /// `C q' + G` at the last sample.
    pub w: Vector<N, T>,
}

impl<T: Real, const N: usize> Estimator<N, T> for Ndo<T> {
    type State = NdoState<N, T>;
    type Memory = NdoMemory<N, T>;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NEEDS: Needs = Needs {
        mass: true,
        bias: true,
        ..Needs::NONE
    };

    fn initial_state(&self, terms: &Terms<N, T>) -> NdoState<N, T> {
        NdoState {
            z: -self.p(&terms.qd),
        }
    }

    fn estimate(&self, state: &NdoState<N, T>, terms: &Terms<N, T>) -> Vector<N, T> {
        state.z + self.p(&terms.qd)
    }

    fn derivative(
        &self,
        state: &NdoState<N, T>,
        terms: &Terms<N, T>,
        tau: &Vector<N, T>,
    ) -> NdoState<N, T> {
        let l = self.gain_of(&terms.mass);
        NdoState {
            z: l * (terms.bias - self.p(&terms.qd) - tau - state.z),
        }
    }

    fn memory(&self) -> NdoMemory<N, T> {
        NdoMemory {
            started: false,
            z: Vector::zeros(),
            l: Matrix::zeros(),
            m: Matrix::zeros(),
            qd: Vector::zeros(),
            w: Vector::zeros(),
        }
    }

    fn step(
        &self,
        m: &mut NdoMemory<N, T>,
        terms: &Terms<N, T>,
        h: T,
        tau_bar: &Vector<N, T>,
    ) -> Vector<N, T> {
        let d_hat = if m.started {
            // Finish the last interval, under the torque applied over it.
            let d_prev = m.z + self.p(&m.qd);
            let d_bar = m.m * (terms.qd - m.qd) / h + m.w - tau_bar;
            let gain = match self.scheme {
                NdoScheme::ForwardEuler => m.l * h,
                NdoScheme::Exponential => Matrix::<N, T>::identity() - expm(&(-m.l * h)),
            };
            d_prev + gain * (d_bar - d_prev)
        } else {
            m.started = true;
            Vector::zeros()
        };
        m.z = d_hat - self.p(&terms.qd);
        // Keep what the coming interval needs from the sample just taken.
        m.l = self.gain_of(&terms.mass);
        m.m = terms.mass;
        m.qd = terms.qd;
        m.w = terms.bias;
        d_hat
    }
}
