//! Typed errors of parameter validation. Library code never panics on bad parameters:
//! constructors return one of these, naming the parameter.

use core::fmt;

use crate::{Matrix, Real, Vector};

/// Why a set of parameters was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// A scalar that must be positive (a filter constant `k`, a period, a gain) is not.
    NonPositive {
        /// Name of the parameter, as in the paper where it has one (`k`, `sigma`).
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// Name of the parameter.
        name: &'static str,
    },
    /// A gain matrix that must be symmetric positive definite is not.
    NotPositiveDefinite {
        /// Name of the matrix (`K1`, `K2`, `eta`, `K_O`).
        name: &'static str,
    },
    /// A feedback gain that the sampling period cannot hold: `K_j / M_jj x period` beyond
    /// [`crate::limits::MAX_LOOP_GAIN`].
    LoopGain {
        /// Name of the gain (`K`; a binding may call it as its caller spells it).
        name: &'static str,
        /// The joint (0-based).
        joint: usize,
        /// `K_j / M_jj x period`.
        loop_gain: f64,
        /// The largest `K_j` the period holds.
        largest: f64,
    },
    /// A known friction whose compensation the loop cannot hold: joint `joint`'s viscous
    /// friction beyond the joint's feedback gain `K_j` (were the arm without that friction, its
    /// compensation would be negative damping faster than the feedback damps; see
    /// [`crate::dynamic::FrictionCheck`]).
    FrictionSlope {
        /// The joint (0-based).
        joint: usize,
        /// The model's viscous friction [N m s/rad or N s/m].
        slope: f64,
        /// The largest slope the loop holds there (`K_j`).
        largest: f64,
    },
    /// A name that is none of the choices.
    UnknownName {
        /// Name of the parameter.
        name: &'static str,
        /// The choices, as the message says them.
        expected: &'static str,
    },
    /// A value outside the range it must lie in.
    OutOfRange {
        /// Name of the parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The range, as the message says it (`"in (0, 1]"`, `"not negative"`).
        range: &'static str,
    },
    /// A slice or list has the wrong number of entries for the arm.
    DimensionMismatch {
        /// Name of the parameter.
        name: &'static str,
        /// The arm's number of joints.
        expected: usize,
        /// The length given.
        got: usize,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::NonPositive { name, value } => {
                write!(f, "`{name}` must be positive, got {value}")
            }
            Error::NotFinite { name } => write!(f, "`{name}` must be finite (not NaN or infinite)"),
            Error::NotPositiveDefinite { name } => {
                write!(f, "`{name}` must be symmetric positive definite")
            }
            Error::DimensionMismatch {
                name,
                expected,
                got,
            } => write!(f, "`{name}` needs {expected} entries, got {got}"),
            Error::OutOfRange { name, value, range } => {
                write!(f, "`{name}` must be {range}, got {value}")
            }
            Error::UnknownName { name, expected } => {
                write!(f, "`{name}` must be {expected}")
            }
            Error::LoopGain { .. } | Error::FrictionSlope { .. } => {
                self.describe::<&str>(&[]).fmt(f)
            }
        }
    }
}

/// An [`Error`] spelled with the arm's joint names ([`Error::describe`]).
#[derive(Debug, Clone, Copy)]
pub struct Described<'a, S> {
    error: Error,
    joints: &'a [S],
}

impl<S: AsRef<str>> fmt::Display for Described<'_, S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.error {
            Error::LoopGain {
                name,
                joint,
                loop_gain,
                largest,
            } => {
                match self.joints.get(joint) {
                    Some(j) => write!(f, "`{name}` on joint `{}`", j.as_ref())?,
                    None => write!(f, "`{name}` on joint {}", joint + 1)?,
                }
                write!(
                    f,
                    ": K / M_jj x period = {loop_gain:.3e} is more than the period holds (at \
                     most {}); the largest safe value there is {largest:.3e} (the default \
                     scales K by the arm's inertia)",
                    crate::limits::MAX_LOOP_GAIN
                )
            }
            Error::FrictionSlope {
                joint,
                slope,
                largest,
            } => {
                match self.joints.get(joint) {
                    Some(j) => write!(f, "friction of joint `{}`", j.as_ref())?,
                    None => write!(f, "friction of joint {}", joint + 1)?,
                }
                write!(
                    f,
                    ": its viscous slope (damping) {slope:.3e} is more than the loop holds \
                     there: the largest stable one is the joint's feedback gain K = {largest:.3e} \
                     (compensating more than that would drive the joint should it have less \
                     friction than the model says)"
                )
            }
            e => e.fmt(f),
        }
    }
}

impl Error {
    /// The name of the refused parameter.
    pub fn name(&self) -> &'static str {
        match self {
            Error::NonPositive { name, .. }
            | Error::NotFinite { name }
            | Error::NotPositiveDefinite { name }
            | Error::DimensionMismatch { name, .. }
            | Error::OutOfRange { name, .. }
            | Error::UnknownName { name, .. }
            | Error::LoopGain { name, .. } => name,
            Error::FrictionSlope { .. } => "friction",
        }
    }

    /// The error with the joint it is about named as `joints` name them (root to tip); a joint
    /// beyond them is called by its number from 1.
    pub fn describe<'a, S: AsRef<str>>(&self, joints: &'a [S]) -> Described<'a, S> {
        Described {
            error: *self,
            joints,
        }
    }
}

impl Error {
    /// The same error with the parameter `from` called `to` (a binding naming it as its caller
    /// spells it); any other error unchanged.
    pub fn renamed(self, from: &str, to: &'static str) -> Self {
        if self.name() != from {
            return self;
        }
        match self {
            Error::NonPositive { value, .. } => Error::NonPositive { name: to, value },
            Error::NotFinite { .. } => Error::NotFinite { name: to },
            Error::NotPositiveDefinite { .. } => Error::NotPositiveDefinite { name: to },
            Error::OutOfRange { value, range, .. } => Error::OutOfRange {
                name: to,
                value,
                range,
            },
            Error::DimensionMismatch { expected, got, .. } => Error::DimensionMismatch {
                name: to,
                expected,
                got,
            },
            Error::LoopGain {
                joint,
                loop_gain,
                largest,
                ..
            } => Error::LoopGain {
                name: to,
                joint,
                loop_gain,
                largest,
            },
            Error::UnknownName { expected, .. } => Error::UnknownName { name: to, expected },
            e @ Error::FrictionSlope { .. } => e,
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite and strictly positive.
pub fn positive<T: Real>(name: &'static str, value: T) -> Result<T, Error> {
    if !value.is_finite() {
        return Err(Error::NotFinite { name });
    }
    if value <= T::zero() {
        return Err(Error::NonPositive {
            name,
            value: value.to_f64(),
        });
    }
    Ok(value)
}

/// Checks that every entry of a vector is finite and strictly positive (a bound, a limit).
pub fn positive_entries<T: Real, const N: usize>(
    name: &'static str,
    v: Vector<N, T>,
) -> Result<Vector<N, T>, Error> {
    for &x in v.iter() {
        if x.is_nan() {
            return Err(Error::NotFinite { name });
        }
        if x <= T::zero() {
            return Err(Error::NonPositive {
                name,
                value: x.to_f64(),
            });
        }
    }
    Ok(v)
}

/// Checks that a matrix is finite, symmetric and positive definite (by a Cholesky factorization).
pub fn positive_definite<T: Real, const N: usize>(
    name: &'static str,
    m: Matrix<N, T>,
) -> Result<Matrix<N, T>, Error> {
    if !crate::all_finite(&m) {
        return Err(Error::NotFinite { name });
    }
    let scale = m.amax().max(T::one());
    if (m - m.transpose()).amax() > T::of(1e-12) * scale || m.cholesky().is_none() {
        return Err(Error::NotPositiveDefinite { name });
    }
    Ok(m)
}

/// Builds a diagonal matrix from a slice, checking its length and that every entry is positive.
pub fn diagonal<T: Real, const N: usize>(
    name: &'static str,
    d: &[T],
) -> Result<Matrix<N, T>, Error> {
    if d.len() != N {
        return Err(Error::DimensionMismatch {
            name,
            expected: N,
            got: d.len(),
        });
    }
    for &x in d {
        positive(name, x)?;
    }
    Ok(Matrix::<N, T>::from_diagonal(
        &Vector::<N, T>::from_column_slice(d),
    ))
}

/// A choice named in files, flags and Python, with its value in the C ABI: every enumeration a
/// binding takes ([`crate::control_loop::OnReject`], [`crate::control_loop::RunawayTorque`],
/// [`crate::dynamic::FrictionCheck`], [`crate::estimator::NdoScheme`]; the kinds have their own,
/// [`crate::compose::Kind`]). Its `FromStr` and `TryFrom<u32>` refuse with
/// [`Error::UnknownName`], naming the parameter and listing the names.
pub trait Choice: Copy + Sized + 'static {
    /// Every choice, in order.
    const ALL: &'static [Self];
    /// The parameter it is the value of (`on_reject`).
    const PARAMETER: &'static str;
    /// Its name in files, flags and Python (`hold`).
    fn name(self) -> &'static str;
    /// Its value in the C ABI (the enumeration's discriminant, exported by cbindgen).
    fn code(self) -> u32;
}

/// Implements [`Choice`], `FromStr` and `TryFrom<u32>` for a `#[repr(u32)]` enumeration:
/// `choices!(OnReject, "on_reject", "\"hold\" or \"zero\"", { Hold = "hold", Zero = "zero" })`.
macro_rules! choices {
    ($ty:ident, $param:literal, $expected:literal, { $($v:ident = $name:literal),+ $(,)? }) => {
        impl $crate::error::Choice for $ty {
            const ALL: &'static [Self] = &[$($ty::$v),+];
            const PARAMETER: &'static str = $param;
            fn name(self) -> &'static str {
                match self { $($ty::$v => $name),+ }
            }
            fn code(self) -> u32 {
                self as u32
            }
        }
        impl $ty {
            /// Its name in files, flags, Python and C.
            pub const fn name(self) -> &'static str {
                match self { $($ty::$v => $name),+ }
            }
        }
        impl core::str::FromStr for $ty {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($name => Ok($ty::$v),)+
                    _ => Err($crate::error::Error::UnknownName { name: $param, expected: $expected }),
                }
            }
        }
        impl TryFrom<u32> for $ty {
            type Error = $crate::error::Error;
            fn try_from(code: u32) -> Result<Self, Self::Error> {
                <Self as $crate::error::Choice>::ALL
                    .iter()
                    .copied()
                    .find(|c| *c as u32 == code)
                    .ok_or($crate::error::Error::UnknownName { name: $param, expected: $expected })
            }
        }
    };
}
pub(crate) use choices;
