//! What became of a tick, for C: a code, the signal and the 0-based joint.

use usde_core::control_loop::{Signal, Status};

/// What became of a tick (`usde_status.code`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_status_code {
    /// The sample was used.
    Ok = 0,
    /// A NaN or infinite entry of `signal` at `joint`.
    NotFinite = 1,
    /// `|signal[joint]|` beyond its bound.
    OutOfBounds = 2,
    /// `dt` NaN, infinite, zero or negative.
    BadPeriod = 3,
    /// The estimate or the torque came out non-finite (the estimator was rolled back).
    NonFiniteOutput = 4,
    /// A runaway: `|signal[joint]|` (the tracking error or the velocity) past its runaway
    /// limit; the torque follows the reject policy.
    Runaway = 5,
}

/// The signal a status is about.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum usde_signal {
    /// No signal (the status is not about one).
    None = 0,
    /// Joint positions `q`.
    Position = 1,
    /// Joint velocities `qd`.
    Velocity = 2,
    /// The applied torque reported by the drive.
    AppliedTorque = 3,
    /// The tracking error `q - q_d`.
    TrackingError = 4,
}

/// The status of one tick: on a rejected sample the torque follows the reject policy and the
/// estimator is left untouched; after a runaway every tick returns the runaway torque and the
/// runaway's status until `usde_controller_reset`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct usde_status {
    /// What happened.
    pub code: usde_status_code,
    /// Which signal, for `NOT_FINITE`, `OUT_OF_BOUNDS` and `RUNAWAY`.
    pub signal: usde_signal,
    /// Which joint (0-based), for `NOT_FINITE`, `OUT_OF_BOUNDS` and `RUNAWAY`.
    pub joint: u32,
    /// For `RUNAWAY`: `|signal[joint]|` when it was caught (0 otherwise).
    pub value: f64,
    /// For `RUNAWAY`: its runaway limit (0 otherwise).
    pub limit: f64,
}

impl From<Status> for usde_status {
    fn from(s: Status) -> Self {
        let sig = |s: Signal| match s {
            Signal::Position => usde_signal::Position,
            Signal::Velocity => usde_signal::Velocity,
            Signal::AppliedTorque => usde_signal::AppliedTorque,
            Signal::TrackingError => usde_signal::TrackingError,
        };
        let (value, limit) = match s {
            Status::Runaway { value, limit, .. } => (value, limit),
            _ => (0.0, 0.0),
        };
        let (code, signal, joint) = match s {
            Status::Ok => (usde_status_code::Ok, usde_signal::None, 0),
            Status::NotFinite { signal, joint } => {
                (usde_status_code::NotFinite, sig(signal), joint)
            }
            Status::OutOfBounds { signal, joint } => {
                (usde_status_code::OutOfBounds, sig(signal), joint)
            }
            Status::Runaway { signal, joint, .. } => {
                (usde_status_code::Runaway, sig(signal), joint)
            }
            Status::BadPeriod => (usde_status_code::BadPeriod, usde_signal::None, 0),
            Status::NonFiniteOutput => (usde_status_code::NonFiniteOutput, usde_signal::None, 0),
        };
        usde_status {
            code,
            signal,
            joint: joint as u32,
            value,
            limit,
        }
    }
}
