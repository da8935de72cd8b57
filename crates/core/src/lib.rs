//! # usde-core
//!
//! The estimators and controllers of Na et al., *Unknown System Dynamics Estimator for Motion
//! Control of Nonlinear Robotic Systems* (IEEE TIE), for a robot
//! `M(q) q'' + C(q, q') q' + G(q) = tau + d` (eq. 1), written without the acceleration as
//! `F' + H = tau + d` with `F = M q'` and `H = -M' q' + C q' + G` (eqs. 2-3).
//!
//! * [`estimator::Usde`]: eqs. (6), (9). Knows only `M(q)`; estimates the lumped `eps = d - H`.
//! * [`estimator::Mude`]: eqs. (18), (20). Knows `M, C, G`; estimates `d`.
//! * [`estimator::Ndo`]: the nonlinear disturbance observer of Chen et al. (paper, section V).
//! * [`estimator::Gmo`]: the generalized momentum observer of De Luca et al. (not in the paper).
//! * [`controller::UsdeControl`] (eq. 15) and [`controller::MudeControl`] (eq. 23, also used
//!   with the NDO, the GMO and, with no estimate, as PD).
//! * Models: the paper's [`model::Scara`] (eq. 26) and [`model::Chain`], any serial arm (what a
//!   URDF becomes, see `usde-urdf`): CRBA, RNEA, gravity, the Christoffel Coriolis matrix, `M'`.
//!
//! Every estimator runs in continuous time (its state has a derivative, integrated together with
//! the plant by a simulator) or sampled, with an exact discretization ([`estimator::Sampled`]).
//! Parameters are validated at construction and kept apart from state; the per-sample step
//! allocates nothing. The crate is `#![no_std]` without its default `std` feature.
//!
//! ```
//! use usde_core::prelude::*;
//!
//! let scara = Scara::paper();
//! let usde = Usde::new(0.01).unwrap();
//! let control = UsdeControl::<2>::new(Matrix::<2>::identity() * 5.0, Matrix::identity()).unwrap();
//! // A 1 kHz loop: one call per sample, no allocation inside.
//! let mut rt = SampledLoop::new(usde, control, 1e-3).unwrap();
//! let mut state = rt.init_state(&scara, &Measurement::new(Vector::zeros(), Vector::zeros()));
//! let y = Measurement::new(Vector::<2>::new(0.1, 0.0), Vector::zeros());
//! let out = rt.step(&scara, &mut state, &y, &Reference::hold(Vector::zeros()));
//! assert!(out.tau.iter().all(|t| t.is_finite()));
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod control_loop;
pub mod controller;
pub mod error;
pub mod estimator;
pub mod filter;
pub mod linalg;
pub mod model;
pub mod signal;

/// `(sin x, cos x)`: the platform's fast version with `std`, `libm` without.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    {
        x.sin_cos()
    }
    #[cfg(not(feature = "std"))]
    {
        (libm::sin(x), libm::cos(x))
    }
}

/// `sin x`, as [`sin_cos`].
#[inline]
pub(crate) fn sin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sin()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sin(x)
    }
}

/// `cos x`, as [`sin_cos`].
#[inline]
pub(crate) fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.cos()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::cos(x)
    }
}

/// A column vector of the `N` joint coordinates (or torques).
pub type Vector<const N: usize> = nalgebra::SVector<f64, N>;
/// An `N x N` matrix (inertia, Coriolis, gains).
pub type Matrix<const N: usize> = nalgebra::SMatrix<f64, N, N>;

/// The README's examples, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

/// The names most users want, in one import.
pub mod prelude {
    pub use crate::control_loop::{ContinuousLoop, LoopOutput, LoopState, SampledLoop};
    pub use crate::controller::{Controller, MudeControl, UsdeControl};
    pub use crate::error::Error;
    pub use crate::estimator::{
        Estimator, Gmo, Mude, Ndo, NdoScheme, NoEstimator, Quantity, Sampled, StateVector, Usde,
    };
    pub use crate::model::{CoriolisForm, RobotModel, Scara, ScaraParams};
    pub use crate::signal::{Measurement, Reference};
    pub use crate::{Matrix, Vector};
}
