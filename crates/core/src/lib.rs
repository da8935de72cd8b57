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
//! the plant by a simulator) or sampled on a measured, jittering period
//! ([`control_loop::SampledLoop`], the step for hardware: bad samples, applied torque, torque
//! limits, runaway limits, velocity from position), each module stating how exact its sampled
//! realization is (the USDE's is the discrete Lemma 2 itself; the GMO's is forward Euler, as
//! industrial controllers run it). Every estimator also gives its external-torque residual per
//! tick ([`estimator::Estimator::residual`]), alone or in a loop, what collision detection reads. A model is constant and shared; each loop
//! keeps a [`model::Data`] workspace that one dynamics pass fills per tick. Parameters are
//! validated at construction and kept apart from state; the per-sample step allocates nothing.
//! Everything is generic over the scalar ([`Real`]: `f64` or `f32`). The crate is `#![no_std]`
//! without its default `std` feature.
//!
//! ```
//! use usde_core::prelude::*;
//!
//! let scara = Scara::paper();
//! let usde = Usde::new(0.01).unwrap();
//! let control = UsdeControl::<2>::new(Matrix::<2>::identity() * 5.0, Matrix::identity()).unwrap();
//! // A 1 kHz loop: one call per sample, no allocation inside.
//! let rt = SampledLoop::new(usde, control, 1e-3).unwrap();
//! let mut state = rt.init_state(&scara);
//! let input = Input::new(Vector::<2>::new(0.1, 0.0), Vector::zeros(), 1e-3);
//! let out = rt.step(&scara, &mut state, &input, &Reference::hold(Vector::zeros()));
//! assert!(out.status.is_ok() && out.tau.iter().all(|t| t.is_finite()));
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod compose;
pub mod control_loop;
pub mod controller;
pub mod detect;
pub mod dof;
#[cfg(feature = "alloc")]
pub mod dynamic;
pub mod error;
pub mod estimator;
pub mod filter;
pub mod guiding;
pub mod limits;
pub mod linalg;
pub mod model;
pub mod signal;
pub mod wrench;

/// The scalar of every model, estimator, controller and loop: `f64` for studies, `f32` for small
/// targets. Math functions come from nalgebra's `RealField` (the platform's with `std`, `libm`
/// without).
pub trait Real:
    nalgebra::RealField + Copy + Default + core::fmt::Debug + core::fmt::Display + Send + Sync + 'static
{
    /// The nearest value to an `f64` constant or parameter.
    fn of(x: f64) -> Self;
    /// As `f64` (for error messages and comparisons across scalars).
    fn to_f64(self) -> f64;
    /// Whether this is NaN.
    fn is_nan(self) -> bool;
    /// `(sin x, cos x)` from one argument reduction (libm's `sincos`, the same on every
    /// platform, with or without `std`).
    fn sincos(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline]
    fn of(x: f64) -> Self {
        x
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline]
    fn sincos(self) -> (Self, Self) {
        libm::sincos(self)
    }
}

impl Real for f32 {
    #[inline]
    fn of(x: f64) -> Self {
        x as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn is_nan(self) -> bool {
        f32::is_nan(self)
    }
    #[inline]
    fn sincos(self) -> (Self, Self) {
        libm::sincosf(self)
    }
}

/// A column vector of the `N` joint coordinates (or torques).
pub type Vector<const N: usize, T = f64> = nalgebra::SVector<T, N>;
/// An `N x N` matrix (inertia, Coriolis, gains).
pub type Matrix<const N: usize, T = f64> = nalgebra::SMatrix<T, N, N>;

/// Whether every entry is finite (neither NaN nor infinite).
#[inline]
pub fn all_finite<T: Real, const R: usize, const C: usize>(m: &nalgebra::SMatrix<T, R, C>) -> bool {
    m.iter().all(|x| x.is_finite())
}

/// docs/rust.md's examples, compiled and run as doc tests (the README's are the urdf crate's).
#[cfg(doctest)]
#[doc = include_str!("../../../docs/rust.md")]
pub struct RustDocDoctests;

/// The names most users want, in one import.
pub mod prelude {
    pub use crate::control_loop::{
        ContinuousLoop, Input, LoopOutput, LoopState, OnReject, SampledLoop, Signal, Status,
        Velocity,
    };
    pub use crate::controller::{Controller, MudeControl, UsdeControl};
    pub use crate::error::Error;
    pub use crate::estimator::{
        Estimator, Gmo, Mude, Ndo, NdoScheme, NoEstimator, Quantity, StateVector, Usde,
    };
    pub use crate::model::{CoriolisForm, Data, Needs, RobotModel, Scara, ScaraParams, Terms};
    pub use crate::signal::{Measurement, Reference};
    pub use crate::{Matrix, Vector};
}
