//! One controller's run of a scenario, as plain data: its trace, its metrics, and whether it
//! tracked ([`RunStatus`]).

use std::fmt;

use usde_core::compose::Kind;

use crate::metrics::Metrics;
use crate::simulate::{SimError, Stopped};
use crate::trace::Trace;

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// It ran to the end and every joint's `|q - q_d|` stayed within its runaway limit.
    Ok,
    /// It ran to the end, but a joint's `|q - q_d|` went past the runaway limit of a loop
    /// ([`Scenario::runaway_error_limits`](super::Scenario::runaway_error_limits)) at `t`: its
    /// metrics are those of a loop that lost the reference. A NaN error counts as past.
    Runaway {
        /// The first output time past the limit \[s\].
        t: f64,
        /// The joint (0-based).
        joint: usize,
        /// `|q - q_d|` there (NaN if it was not a number) \[rad or m\].
        error: f64,
        /// The limit \[rad or m\].
        limit: f64,
    },
    /// The simulation stopped before the end: its trace ends there and it has no metrics.
    Diverged(SimError),
}

impl RunStatus {
    /// Its name in tables and `metrics.json`: `ok`, `runaway` or `diverged`.
    pub fn name(&self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Runaway { .. } => "runaway",
            RunStatus::Diverged(_) => "diverged",
        }
    }

    /// Whether the run tracked to the end.
    pub fn is_ok(&self) -> bool {
        *self == RunStatus::Ok
    }

    /// When it went wrong \[s\], if it did.
    pub fn time(&self) -> Option<f64> {
        match self {
            RunStatus::Ok => None,
            RunStatus::Runaway { t, .. } => Some(*t),
            RunStatus::Diverged(SimError::Diverged { t, .. } | SimError::Rejected { t, .. }) => {
                Some(*t)
            }
        }
    }

    /// The joint (0-based) that went wrong, if one did.
    pub fn joint(&self) -> Option<usize> {
        match self {
            RunStatus::Runaway { joint, .. } => Some(*joint),
            RunStatus::Diverged(SimError::Diverged { joint, .. }) => *joint,
            RunStatus::Diverged(SimError::Rejected { status, .. }) => status.joint(),
            RunStatus::Ok => None,
        }
    }

    /// The status of a run that went to the end with `trace`: the first output sample at which a
    /// joint's `|q - q_d|` is past `limits` (or NaN) makes it a runaway.
    pub fn of(trace: &Trace, limits: &[f64]) -> Self {
        for (i, t) in trace.t.iter().enumerate() {
            for (j, &limit) in limits.iter().enumerate().take(trace.joints) {
                let error = (trace.q[j][i] - trace.q_d[j][i]).abs();
                if error.is_nan() || error > limit {
                    return RunStatus::Runaway {
                        t: *t,
                        joint: j,
                        error,
                        limit,
                    };
                }
            }
        }
        RunStatus::Ok
    }
}

impl fmt::Display for RunStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunStatus::Ok => f.write_str("ok"),
            RunStatus::Runaway {
                t,
                joint,
                error,
                limit,
            } => write!(
                f,
                "ran away at t = {t:.4} s: |q - q_d| of joint {} is {error:.3}, past the runaway \
                 limit {limit}",
                joint + 1
            ),
            RunStatus::Diverged(e) => e.fmt(f),
        }
    }
}

/// The outcome of one controller on one scenario: plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Which controller ran.
    pub controller: Kind,
    /// Everything recorded: up to where it stopped if it diverged.
    pub trace: Trace,
    /// Its metrics (`rmse_e`, `max_abs_e_late`, `rms_est_err`); `None` if it diverged (a run
    /// cut short has no metric comparable with the others').
    pub metrics: Option<Metrics>,
    /// How it ended.
    pub status: RunStatus,
}

impl RunResult {
    /// A run's result from how it ended: the metrics of `kind`'s estimated quantity if it
    /// went to the end, its status against the runaway `limits`.
    pub(super) fn of(kind: Kind, run: Result<Trace, Stopped>, limits: &[f64]) -> Self {
        match run {
            Ok(trace) => Self {
                controller: kind,
                metrics: Some(Metrics::of(&trace, kind.quantity())),
                status: RunStatus::of(&trace, limits),
                trace,
            },
            Err(Stopped { error, trace }) => Self {
                controller: kind,
                trace: *trace,
                metrics: None,
                status: RunStatus::Diverged(error),
            },
        }
    }

    /// The run as a `Result`: its error if it diverged.
    pub fn finished(self) -> Result<Self, SimError> {
        match &self.status {
            RunStatus::Diverged(e) => Err(e.clone()),
            _ => Ok(self),
        }
    }
}
