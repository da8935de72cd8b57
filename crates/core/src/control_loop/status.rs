//! What became of a tick ([`Status`]), spelled for machines and for people.

use core::fmt;

/// Which measured signal a [`Status`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// Joint positions `q`.
    Position,
    /// Joint velocities `q'` (measured, or differentiated from positions).
    Velocity,
    /// The applied torque reported by the drive.
    AppliedTorque,
    /// The tracking error `e = q - q_d`.
    TrackingError,
}

impl fmt::Display for Signal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Signal::Position => "q",
            Signal::Velocity => "qd",
            Signal::AppliedTorque => "tau_applied",
            Signal::TrackingError => "e",
        })
    }
}

/// What became of a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Status {
    /// The sample was used.
    #[default]
    Ok,
    /// A NaN or infinite entry of `signal` at `joint` (0-based).
    NotFinite {
        /// The signal.
        signal: Signal,
        /// The joint.
        joint: usize,
    },
    /// `|signal[joint]|` beyond its bound.
    OutOfBounds {
        /// The signal.
        signal: Signal,
        /// The joint.
        joint: usize,
    },
    /// A runaway: the tracking error or the velocity of `joint` past its runaway limit
    /// ([`super::LoopOptions::with_runaway_limits`]). The loop stops pushing: this tick and every
    /// later one until [`super::SampledLoop::reset`] return the [`super::OnRunaway`] torque and this status
    /// (the first tick's signal, value and limit).
    Runaway {
        /// [`Signal::TrackingError`] or [`Signal::Velocity`].
        signal: Signal,
        /// The joint.
        joint: usize,
        /// `|signal|` at the tick it was caught [rad, m, rad/s or m/s].
        value: f64,
        /// Its runaway limit.
        limit: f64,
    },
    /// `dt` is NaN, infinite, zero or negative (this tick's time is not counted).
    BadPeriod,
    /// The estimate or the torque came out non-finite (the estimator was rolled back).
    NonFiniteOutput,
}

impl Status {
    /// Whether the sample was used.
    pub fn is_ok(&self) -> bool {
        *self == Status::Ok
    }

    /// Its code for machines (CSV columns, Python's `status_code`): `ok`, `not-finite`,
    /// `out-of-bounds`, `runaway`, `bad-period` or `non-finite-output`.
    pub fn code(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NotFinite { .. } => "not-finite",
            Status::OutOfBounds { .. } => "out-of-bounds",
            Status::Runaway { .. } => "runaway",
            Status::BadPeriod => "bad-period",
            Status::NonFiniteOutput => "non-finite-output",
        }
    }

    /// The signal it is about, if any.
    pub fn signal(&self) -> Option<Signal> {
        match self {
            Status::NotFinite { signal, .. }
            | Status::OutOfBounds { signal, .. }
            | Status::Runaway { signal, .. } => Some(*signal),
            _ => None,
        }
    }

    /// The joint it is about (0-based), if any: for machine fields only.
    pub fn joint(&self) -> Option<usize> {
        match self {
            Status::NotFinite { joint, .. }
            | Status::OutOfBounds { joint, .. }
            | Status::Runaway { joint, .. } => Some(*joint),
            _ => None,
        }
    }

    /// The one spelling for people, with the joints named: ``q of joint `elbow` is not
    /// finite``. `joints` are the arm's joint names, root to tip; a joint beyond them is
    /// called by its number from 1 (as the columns `q1`, `q2`, ... are). Plain
    /// [`Display`](fmt::Display) is this with no names.
    pub fn describe<'a, S: AsRef<str>>(&self, joints: &'a [S]) -> Described<'a, S> {
        Described {
            status: *self,
            joints,
        }
    }
}

/// A [`Status`] spelled for people ([`Status::describe`]).
#[derive(Debug, Clone, Copy)]
pub struct Described<'a, S> {
    status: Status,
    joints: &'a [S],
}

impl<S: AsRef<str>> fmt::Display for Described<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let joint = |f: &mut fmt::Formatter<'_>, j: usize| match self.joints.get(j) {
            Some(name) => write!(f, "joint `{}`", name.as_ref()),
            None => write!(f, "joint {}", j + 1),
        };
        match self.status {
            Status::Ok => f.write_str("ok"),
            Status::NotFinite { signal, joint: j } => {
                write!(f, "{signal} of ")?;
                joint(f, j)?;
                f.write_str(" is not finite")
            }
            Status::OutOfBounds { signal, joint: j } => {
                write!(f, "|{signal}| of ")?;
                joint(f, j)?;
                f.write_str(" is beyond its bound")
            }
            Status::Runaway {
                signal,
                joint: j,
                value,
                limit,
            } => {
                write!(f, "runaway: |{signal}| of ")?;
                joint(f, j)?;
                write!(
                    f,
                    " is {}, past its runaway limit {}",
                    Short(value),
                    Short(limit)
                )
            }
            Status::BadPeriod => f.write_str("dt is not a finite positive period"),
            Status::NonFiniteOutput => f.write_str("the estimate or the torque is not finite"),
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.describe::<&str>(&[]).fmt(f)
    }
}

/// A number in a message: 4 significant digits.
struct Short(f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let a = libm::fabs(x);
        if (1e-3..1e5).contains(&a) {
            let digits = (3 - libm::floor(libm::log10(a)) as i32).max(0) as usize;
            write!(f, "{x:.digits$}")
        } else {
            write!(f, "{x:.3e}")
        }
    }
}
