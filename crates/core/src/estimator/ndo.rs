//! The nonlinear disturbance observer (NDO) of Chen et al., as the paper states it in section V,
//! generalized to `n` joints.
//!
//! ```text
//! z'    = -L z + L (C q' + G - tau - p)
//! d_hat = z + p
//! p = sigma X q',  L = sigma X M^-1(q)
//! ```
//!
//! (the paper prints `C + G` for `C q' + G` and `d' = z + p` for `d_hat = z + p`, SPEC pitfall 5).
//! `X` is the lower-triangular matrix of ones, so `p_i = sigma (q1' + ... + qi')`; for two joints
//! it is the paper's `[[1, 0], [1, 1]]`. Then `d_hat' = L (d - d_hat)`. Initial state
//! `z(0) = -p(q'(0))`, so `d_hat(0) = 0`. Needs `M^-1`, `C` and `G`.
//!
//! **Sampled.** The continuous observer is `d_hat' = L (d - d_hat)` with a time-varying `L` whose
//! eigenvalues reach about 800 1/s on the SCARA with `sigma = 50`. Over one period, the
//! measurements give the interval measure of `d` without any acceleration signal beyond the
//! velocity increment that the `p` term already uses:
//! `d_bar[n-1] = M[n-1] (q'[n] - q'[n-1]) / Ts + C q'[n-1] + G[n-1] - tau[n-1]`. Both schemes are
//! the update `d_hat[n] = d_hat[n-1] + Gamma[n-1] (d_bar[n-1] - d_hat[n-1])`, and `z = d_hat - p`:
//!
//! * [`NdoScheme::ForwardEuler`]: `Gamma = Ts L`. Written in `z` this is exactly forward Euler on
//!   `z' = -L z + L (C q' + G - tau - p)`. Unbiased, but stable only while
//!   `Ts lambda_max(L) < 2` (about 1 at 800 Hz on the SCARA, see [`Ndo::euler_margin`]).
//! * [`NdoScheme::Exponential`] (default): `Gamma = I - exp(-Ts L)`, the exact solution of
//!   `d_hat' = L (d - d_hat)` for `L` and `d` frozen over the period. Stable for every `Ts`, and
//!   unbiased: a constant `d` is its fixed point. Freezing `L` in the `z` form instead (the
//!   "obvious" exponential integrator of the `z` equation) is biased, because the `p` increment
//!   is exact while the `z` update is not: its fixed point is off by `(I - e^{-Ts L})^-1 Ts L`.

use super::{state_vector, Estimator, Quantity};
use crate::error::{positive, Error};
use crate::linalg::expm;
use crate::model::RobotModel;
use crate::signal::Measurement;
use crate::{Matrix, Vector};

/// How the sampled NDO integrates its observer state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NdoScheme {
    /// `L` frozen over each period, the linear update solved exactly with a matrix exponential.
    #[default]
    Exponential,
    /// Forward Euler; stable while `Ts lambda_max(L) < 2`.
    ForwardEuler,
}

/// NDO parameters: the constant `sigma` of `p = sigma X q'` and the sampled scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ndo {
    sigma: f64,
    scheme: NdoScheme,
}

impl Ndo {
    /// An NDO with `sigma > 0` [1/s] (the paper: 50) and the default exponential scheme.
    ///
    /// ```
    /// assert!(usde_core::estimator::Ndo::new(50.0).is_ok());
    /// assert!(usde_core::estimator::Ndo::new(-1.0).is_err());
    /// ```
    pub fn new(sigma: f64) -> Result<Self, Error> {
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
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The sampled scheme.
    pub fn scheme(&self) -> NdoScheme {
        self.scheme
    }

    /// `X`, the lower-triangular matrix of ones.
    pub fn x<const N: usize>() -> Matrix<N> {
        Matrix::<N>::from_fn(|i, j| if j <= i { 1.0 } else { 0.0 })
    }

    /// `p(q') = sigma X q'`.
    pub fn p<const N: usize>(&self, qd: &Vector<N>) -> Vector<N> {
        Self::x::<N>() * qd * self.sigma
    }

    /// `L(q) = sigma X M^-1(q)`. A singular `M` (never the case for a valid model) gives zero.
    pub fn gain<const N: usize, R: RobotModel<N>>(&self, model: &R, q: &Vector<N>) -> Matrix<N> {
        let m_inv = model
            .mass_matrix(q)
            .cholesky()
            .map(|c| c.inverse())
            .unwrap_or_else(Matrix::zeros);
        Self::x::<N>() * m_inv * self.sigma
    }

    /// Forward Euler's stability measure at `q`: `Ts` times the spectral radius of `L(q)`.
    /// For real positive eigenvalues, Euler on `z' = -L z` is stable while this stays below 2
    /// (`|1 - Ts lambda| < 1`).
    pub fn euler_margin<const N: usize, R: RobotModel<N>>(
        &self,
        model: &R,
        q: &Vector<N>,
        ts: f64,
    ) -> f64 {
        crate::linalg::spectral_radius(&self.gain(model, q)) * ts
    }
}

/// NDO state: the observer state `z`, and (sampled only) what the coming update needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdoState<const N: usize> {
    /// Observer state `z`, with `d_hat = z + p`.
    pub z: Vector<N>,
    /// Sampled only: the update gain `Gamma` of the coming period (`Ts L` or `I - exp(-Ts L)`).
    pub gain: Matrix<N>,
    /// Sampled only: `M` at the last sample.
    pub m: Matrix<N>,
    /// Sampled only: `q'` at the last sample.
    pub qd: Vector<N>,
    /// Sampled only: `C q' + G` at the last sample.
    pub w: Vector<N>,
}
state_vector!(NdoState { z, gain, m, qd, w });

/// Cached sampled coefficients of the NDO.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NdoCoefficients {
    ts: f64,
}

/// `C q' + G`.
fn w<const N: usize, R: RobotModel<N>>(model: &R, y: &Measurement<N>) -> Vector<N> {
    model.coriolis_matrix(&y.q, &y.qd) * y.qd + model.gravity(&y.q)
}

impl<const N: usize> Estimator<N> for Ndo {
    type State = NdoState<N>;
    type Coefficients = NdoCoefficients;
    const QUANTITY: Quantity = Quantity::Disturbance;
    const NAME: &'static str = "ndo";

    fn initial_state<R: RobotModel<N>>(&self, _model: &R, y: &Measurement<N>) -> NdoState<N> {
        NdoState {
            z: -self.p(&y.qd),
            gain: Matrix::zeros(),
            m: Matrix::zeros(),
            qd: y.qd,
            w: Vector::zeros(),
        }
    }

    fn estimate<R: RobotModel<N>>(
        &self,
        _model: &R,
        state: &NdoState<N>,
        y: &Measurement<N>,
    ) -> Vector<N> {
        state.z + self.p(&y.qd)
    }

    fn derivative<R: RobotModel<N>>(
        &self,
        model: &R,
        state: &NdoState<N>,
        y: &Measurement<N>,
        tau: &Vector<N>,
    ) -> NdoState<N> {
        let l = self.gain(model, &y.q);
        NdoState {
            z: l * (w(model, y) - self.p(&y.qd) - tau - state.z),
            gain: Matrix::zeros(),
            m: Matrix::zeros(),
            qd: Vector::zeros(),
            w: Vector::zeros(),
        }
    }

    fn coefficients(&self, ts: f64) -> Result<NdoCoefficients, Error> {
        Ok(NdoCoefficients {
            ts: positive("Ts", ts)?,
        })
    }

    fn step<R: RobotModel<N>>(
        &self,
        c: &NdoCoefficients,
        model: &R,
        state: &mut NdoState<N>,
        y: &Measurement<N>,
        tau_prev: &Vector<N>,
    ) -> Vector<N> {
        // Finish the last period, under the torque that was held over it.
        let d_prev = state.z + self.p(&state.qd);
        let d_bar = state.m * (y.qd - state.qd) / c.ts + state.w - tau_prev;
        let d_hat = d_prev + state.gain * (d_bar - d_prev);
        state.z = d_hat - self.p(&y.qd);
        // Prepare the coming period from the sample just taken.
        let l = self.gain(model, &y.q);
        state.gain = match self.scheme {
            NdoScheme::ForwardEuler => l * c.ts,
            NdoScheme::Exponential => Matrix::<N>::identity() - expm(&(-l * c.ts)),
        };
        state.m = model.mass_matrix(&y.q);
        state.qd = y.qd;
        state.w = w(model, y);
        d_hat
    }
}
