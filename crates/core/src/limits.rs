//! The limits every loop is built with: the largest loop gain a period holds and the runaway
//! limits. Re-exported in [`crate::compose::defaults`] beside the other defaults; a leaf module,
//! so that [`crate::error`]'s messages can name them without depending on the composition.

/// The most `K_i / M_ii(0) x period` a loop may have (larger, the sampled feedback
/// overshoots each period and oscillates): construction refuses more, naming the joint.
pub const MAX_LOOP_GAIN: f64 = 1.0;
/// A runaway: a tracking error past this on a revolute joint \[rad\] ...
pub const RUNAWAY_ERROR_RAD: f64 = core::f64::consts::FRAC_PI_2;
/// ... or on a prismatic joint \[m\] ...
pub const RUNAWAY_ERROR_M: f64 = 0.5;
/// ... or a velocity past this many times the URDF's `<limit velocity>` ...
pub const RUNAWAY_VELOCITY_FACTOR: f64 = 2.0;
/// ... or, where the file gives none, past this on a revolute joint \[rad/s\] ...
pub const RUNAWAY_VELOCITY_RAD_S: f64 = 10.0;
/// ... or on a prismatic joint \[m/s\].
pub const RUNAWAY_VELOCITY_M_S: f64 = 2.0;
