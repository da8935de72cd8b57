//! The options of a sampled loop ([`LoopOptions`]), validated once: the period, limits and
//! bounds, and what a rejected tick and a runaway return.

use crate::error::{positive, positive_entries, Error};
use crate::filter::LowPass;
use crate::{Real, Vector};

/// The torque a rejected tick returns.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnReject {
    /// The last command (what a drive that misses a command does anyway).
    #[default]
    Hold = 0,
    /// Zero torque.
    Zero = 1,
}

crate::error::choices!(OnReject, "on_reject", "\"hold\" or \"zero\"", {
    Hold = "hold",
    Zero = "zero",
});

/// The torque every tick returns once the loop has run away ([`super::Status::Runaway`]), until
/// [`super::SampledLoop::reset`]. Never the held command: a runaway is the command's own doing.
///
/// The default ([`OnRunaway::Damp`], which a [`crate::dynamic::DynController`] gives
/// `D_i = min(K_i, BRAKE_BANDWIDTH M_ii(0))`, the feedback gains capped at 10 /s of the inertia)
/// brakes each joint with `tau_i = -D_i q'_i` (within the torque limits):
/// its power `tau . q' = -sum D_i q'_i^2` is never positive, so it takes energy out of a spinning
/// wrist and slows a falling arm, and it is zero on a blocked arm (`q' = 0`), where it pushes on
/// nothing. Held over a sample, a brake can itself go unstable on a coupled arm (the eigenvalues
/// of `M^-1 D` exceed the diagonal's `D_i / M_ii`); capped at 10 /s of `M_ii(0)`, `D h / M` is
/// a hundredth at 1 kHz, and a tick that comes later than the nominal period brakes with
/// `D_i period / dt`, so it stays so. [`OnRunaway::Zero`]
/// lets the arm coast (and fall under gravity): choose it where the drive's own brake takes over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OnRunaway<const N: usize, T = f64> {
    /// `tau_i = -D_i q'_i`, `D_i >= 0` [N m s/rad or N s/m].
    Damp(Vector<N, T>),
    /// Zero torque.
    Zero,
}

/// The torque every tick returns once the loop has run away, until it is reset, where the gains
/// come later (bindings, scenarios): the kind of `OnRunaway` alone.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RunawayTorque {
    /// Brake: `tau_i = -D_i qd_i`, `D_i = min(K_i, 10 M_ii(0))` (no positive work; zero on a
    /// blocked arm). The default.
    #[default]
    Damp = 0,
    /// Zero torque (the arm coasts, and falls under gravity).
    Zero = 1,
}

crate::error::choices!(RunawayTorque, "on_runaway", "\"damp\" or \"zero\"", {
    Damp = "damp",
    Zero = "zero",
});

/// Where the loop's velocity comes from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Velocity<T = f64> {
    /// The input's `qd`.
    #[default]
    Measured,
    /// The backward difference of the positions through a low-pass of this time constant \[s\]
    /// (the paper's test-rig: 0.002).
    FromPosition {
        /// Time constant `T_v > 0` \[s\].
        filter: T,
    },
}

/// The options of a sampled loop, validated once: the nominal period, per-joint torque limits
/// and bounds on `|q|`, `|q'|`, the [`OnReject`] policy and where velocity comes from. Any
/// estimator and controller bind to them without a check ([`super::SampledLoop::with_options`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopOptions<const N: usize, T = f64> {
    pub(super) period: T,
    pub(super) torque_limits: Vector<N, T>,
    pub(super) q_bounds: Vector<N, T>,
    pub(super) qd_bounds: Vector<N, T>,
    /// Runaway limits on `|e|` and `|q'|` (infinity: none).
    pub(super) error_limits: Vector<N, T>,
    pub(super) velocity_limits: Vector<N, T>,
    pub(super) on_reject: OnReject,
    pub(super) on_runaway: OnRunaway<N, T>,
    /// The low-pass of the differentiated positions, if velocity comes from position.
    pub(super) velocity_filter: Option<LowPass<T>>,
    /// Whether each tick computes the estimator's residual.
    pub(super) residual: bool,
}

impl<T: Real, const N: usize> LoopOptions<N, T> {
    /// The nominal sample period `period` \[s\] (the first tick's interval; later ticks bring
    /// their own `dt`). No torque limits, no bounds, no runaway limits, measured velocity,
    /// [`OnReject::Hold`] and [`OnRunaway::Zero`] until set otherwise.
    pub fn new(period: T) -> Result<Self, Error> {
        let inf = Vector::repeat(T::of(f64::INFINITY));
        Ok(Self {
            period: positive("period", period)?,
            torque_limits: inf,
            q_bounds: inf,
            qd_bounds: inf,
            error_limits: inf,
            velocity_limits: inf,
            on_reject: OnReject::default(),
            on_runaway: OnRunaway::Zero,
            velocity_filter: None,
            residual: false,
        })
    }

    /// Whether each tick also computes the estimator's external-torque residual
    /// ([`crate::estimator::Estimator::residual`], [`super::LoopOutput::residual`]); off by default, because the USDE's
    /// needs `H` of the model, which neither it nor controller (15) otherwise reads.
    pub fn with_residual(self, residual: bool) -> Self {
        Self { residual, ..self }
    }

    /// Whether each tick computes the residual.
    pub fn residual(&self) -> bool {
        self.residual
    }

    /// Runaway limits on the tracking error `|q_i - q_d,i|` and the velocity `|q'_i|`
    /// (positive; infinity for none): a sample past one is valid but the loop is running away,
    /// so the tick gets [`super::Status::Runaway`] and the [`OnRunaway`] torque at once, with the
    /// estimator left untouched, and so does every later tick until [`super::SampledLoop::reset`].
    pub fn with_runaway_limits(
        self,
        error: Vector<N, T>,
        velocity: Vector<N, T>,
    ) -> Result<Self, Error> {
        Ok(Self {
            error_limits: positive_entries("error_limits", error)?,
            velocity_limits: positive_entries("velocity_limits", velocity)?,
            ..self
        })
    }

    /// Per-joint torque limits `|tau_i| <= limit_i` (positive; infinity for none), e.g. a URDF's
    /// `effort` limits.
    pub fn with_torque_limits(self, limits: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            torque_limits: positive_entries("torque_limits", limits)?,
            ..self
        })
    }

    /// Per-joint bounds on `|q_i|` and `|q'_i|` (positive; infinity for none): a sample beyond
    /// them is rejected.
    pub fn with_bounds(self, q: Vector<N, T>, qd: Vector<N, T>) -> Result<Self, Error> {
        Ok(Self {
            q_bounds: positive_entries("q_bounds", q)?,
            qd_bounds: positive_entries("qd_bounds", qd)?,
            ..self
        })
    }

    /// The torque a rejected tick returns.
    pub fn with_on_reject(self, on_reject: OnReject) -> Self {
        Self { on_reject, ..self }
    }

    /// The torque once the loop has run away (damping gains finite and not negative).
    pub fn with_on_runaway(self, on_runaway: OnRunaway<N, T>) -> Result<Self, Error> {
        if let OnRunaway::Damp(d) = &on_runaway {
            for &x in d.iter() {
                if !x.is_finite() {
                    return Err(Error::NotFinite { name: "on_runaway" });
                }
                if x < T::zero() {
                    return Err(Error::OutOfRange {
                        name: "on_runaway",
                        value: x.to_f64(),
                        range: "not negative",
                    });
                }
            }
        }
        Ok(Self { on_runaway, ..self })
    }

    /// The torque once the loop has run away.
    pub fn on_runaway(&self) -> &OnRunaway<N, T> {
        &self.on_runaway
    }

    /// Where velocity comes from; a filter constant must be positive.
    pub fn with_velocity(self, velocity: Velocity<T>) -> Result<Self, Error> {
        let velocity_filter = match velocity {
            Velocity::Measured => None,
            Velocity::FromPosition { filter } => {
                Some(LowPass::new(positive("velocity_filter", filter)?)?)
            }
        };
        Ok(Self {
            velocity_filter,
            ..self
        })
    }

    /// The nominal sample period \[s\].
    pub fn period(&self) -> T {
        self.period
    }

    /// The torque limits.
    pub fn torque_limits(&self) -> &Vector<N, T> {
        &self.torque_limits
    }

    /// Whether velocity is differentiated from position.
    pub fn differentiates(&self) -> bool {
        self.velocity_filter.is_some()
    }
}
