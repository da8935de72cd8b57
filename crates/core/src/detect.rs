//! Collision detection on an estimator's residual: the GMO's `r`, the MUDE's or the NDO's
//! `d_hat` (the external torque the model does not explain), checked against a band per joint.
//!
//! The band of joint `i` at the sample's velocity and torque is
//!
//! ```text
//! b_i = base_i + velocity_i |q'_i| + torque_i |tau_i|
//! ```
//!
//! (static thresholds: the slopes are zero, as libfranka's per-joint 20, 20, 18, 18, 16, 14,
//! 12 N m; a band scheduled on the motion widens where model error grows, with speed and load).
//! Joint `i` *exceeds* when `|r_i| > b_i`. A contact is declared once some joint has exceeded at
//! every sample for `min_duration` (its onset is the first of those samples), and it ends once
//! every joint has stayed below `release b_i` for `min_duration` (hysteresis: `release <= 1`).
//! Isolation: the last joint (root to tip) that exceeded during the contact names the link the
//! contact is on, or a link beyond it (a force on link `j` moves no residual past joint `j`).
//!
//! [`Detector`] holds the parameters, [`DetectorState`] what changes every sample; `step`
//! allocates nothing and costs `O(N)`.

use crate::error::Error;
use crate::{Real, Vector};

/// The band `b = base + velocity |q'| + torque |tau|`, per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band<const N: usize, T = f64> {
    /// The threshold at rest [N m or N].
    pub base: Vector<N, T>,
    /// Its growth with `|q'|` [N m s/rad or N s/m].
    pub velocity: Vector<N, T>,
    /// Its growth with `|tau|` (a fraction).
    pub torque: Vector<N, T>,
}

impl<T: Real, const N: usize> Band<N, T> {
    /// Static thresholds: `b = base`.
    pub fn fixed(base: Vector<N, T>) -> Self {
        Self {
            base,
            velocity: Vector::zeros(),
            torque: Vector::zeros(),
        }
    }

    /// The band at velocity `qd` and torque `tau`.
    #[inline]
    pub fn at(&self, qd: &Vector<N, T>, tau: &Vector<N, T>) -> Vector<N, T> {
        Vector::<N, T>::from_fn(|i, _| {
            self.base[i] + self.velocity[i] * qd[i].abs() + self.torque[i] * tau[i].abs()
        })
    }

    fn check(&self) -> Result<(), Error> {
        for (name, v, range) in [
            ("band.base", &self.base, "finite and positive [N m or N]"),
            ("band.velocity", &self.velocity, "finite and not negative"),
            ("band.torque", &self.torque, "finite and not negative"),
        ] {
            let positive = name == "band.base";
            if let Some(x) = v
                .iter()
                .find(|x| !(x.is_finite() && (**x > T::zero() || (!positive && **x == T::zero()))))
            {
                return Err(Error::OutOfRange {
                    name,
                    value: x.to_f64(),
                    range,
                });
            }
        }
        Ok(())
    }
}

/// A collision detector: a band per joint, a minimum duration and a release fraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detector<const N: usize, T = f64> {
    band: Band<N, T>,
    min_duration: T,
    release: T,
}

/// One detected contact, reported when it ends (or by [`Detector::finish`] at the end of a log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event<const N: usize, T = f64> {
    /// The first sample of the exceedance that was confirmed [s].
    pub onset: T,
    /// When it was confirmed, `min_duration` after the onset at the earliest [s].
    pub detected: T,
    /// The first sample of the quiet spell that ended it [s]; the last sample if the log ended
    /// first.
    pub end: T,
    /// Which joints exceeded their band during the contact.
    pub joints: [bool; N],
    /// The last of them, root to tip: the contact is on its link or beyond (isolation).
    pub link: usize,
    /// The largest `|r_i|` per joint during the contact.
    pub peak: Vector<N, T>,
    /// The residual (the estimated external torque) at the sample where `|r_i| / b_i` was
    /// largest.
    pub external: Vector<N, T>,
    /// That sample's time \[s\] (where a wrench or a contact point is read from it).
    pub external_at: T,
}

/// What changes every sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorState<const N: usize, T = f64> {
    /// Since when some joint has exceeded at every sample (free or releasing), if it has.
    above_since: Option<T>,
    /// Since when every joint has stayed below the release level (in contact), if it has.
    quiet_since: Option<T>,
    /// The contact under way, if one is.
    current: Option<Event<N, T>>,
    /// Largest `|r_i| / b_i` of the current contact (for `external`).
    worst_ratio: T,
    /// The last sample's time.
    last_t: Option<T>,
}

/// One sample's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection<const N: usize, T = f64> {
    /// Whether a contact is under way after this sample.
    pub in_contact: bool,
    /// Whether it was confirmed at this sample.
    pub started: bool,
    /// The contact that ended at this sample, if one did.
    pub ended: Option<Event<N, T>>,
    /// The band at this sample.
    pub band: Vector<N, T>,
}

impl<T: Real, const N: usize> Detector<N, T> {
    /// A detector with the band `band`, declaring a contact after `min_duration` [s, >= 0] of
    /// exceedance and ending it after as long below `release` times the band
    /// (`0 < release <= 1`).
    pub fn new(band: Band<N, T>, min_duration: T, release: T) -> Result<Self, Error> {
        band.check()?;
        if !(min_duration.is_finite() && min_duration >= T::zero()) {
            return Err(Error::OutOfRange {
                name: "min_duration",
                value: min_duration.to_f64(),
                range: "finite and not negative [s]",
            });
        }
        if !(release.is_finite() && release > T::zero() && release <= T::one()) {
            return Err(Error::OutOfRange {
                name: "release",
                value: release.to_f64(),
                range: "in (0, 1] (the fraction of the band a contact ends below)",
            });
        }
        Ok(Self {
            band,
            min_duration,
            release,
        })
    }

    /// The band.
    pub fn band(&self) -> &Band<N, T> {
        &self.band
    }

    /// The minimum duration [s].
    pub fn min_duration(&self) -> T {
        self.min_duration
    }

    /// The release fraction.
    pub fn release(&self) -> T {
        self.release
    }

    /// A state with no contact under way.
    pub fn init_state(&self) -> DetectorState<N, T> {
        DetectorState {
            above_since: None,
            quiet_since: None,
            current: None,
            worst_ratio: T::zero(),
            last_t: None,
        }
    }

    /// One sample at time `t` [s]: the residual `r`, and the velocity and torque the band is
    /// scheduled on. A sample with a non-finite value counts as exceeding (a residual that is
    /// NaN is no evidence of free motion).
    pub fn step(
        &self,
        state: &mut DetectorState<N, T>,
        t: T,
        r: &Vector<N, T>,
        qd: &Vector<N, T>,
        tau: &Vector<N, T>,
    ) -> Detection<N, T> {
        let band = self.band.at(qd, tau);
        state.last_t = Some(t);
        let exceeds = |i: usize| Self::exceeds(r[i], band[i]);
        let any = (0..N).any(exceeds);
        let mut out = Detection {
            in_contact: state.current.is_some(),
            started: false,
            ended: None,
            band,
        };
        match &mut state.current {
            None => {
                if !any {
                    state.above_since = None;
                    return out;
                }
                let since = *state.above_since.get_or_insert(t);
                if self.lasted(since, t) {
                    state.current = Some(Event {
                        onset: since,
                        detected: t,
                        end: t,
                        joints: [false; N],
                        link: 0,
                        peak: Vector::zeros(),
                        external: *r,
                        external_at: t,
                    });
                    state.worst_ratio = T::zero();
                    state.quiet_since = None;
                    state.above_since = None;
                    out.in_contact = true;
                    out.started = true;
                    Self::record(state, t, r, &band);
                }
            }
            Some(_) => {
                Self::record(state, t, r, &band);
                let quiet = (0..N).all(|i| r[i].abs() < self.release * band[i]);
                if !quiet {
                    state.quiet_since = None;
                    return out;
                }
                let since = *state.quiet_since.get_or_insert(t);
                if self.lasted(since, t) {
                    let mut event = state.current.take().unwrap_or_else(|| unreachable!());
                    event.end = since;
                    state.quiet_since = None;
                    out.in_contact = false;
                    out.ended = Some(event);
                }
            }
        }
        out
    }

    /// The contact under way at the end of a log, ended at its last sample.
    pub fn finish(&self, state: &mut DetectorState<N, T>) -> Option<Event<N, T>> {
        let mut event = state.current.take()?;
        event.end = state.last_t.unwrap_or(event.detected);
        state.quiet_since = None;
        Some(event)
    }

    /// Whether `|r| > b`, or `r` is NaN (no evidence of free motion).
    fn exceeds(r: T, b: T) -> bool {
        r.abs() > b || r.is_nan()
    }

    /// Whether a spell from `since` to `t` lasts `min_duration`, up to the rounding of the times
    /// (1.010 - 1.005 is 0.00499999... in binary).
    fn lasted(&self, since: T, t: T) -> bool {
        let rounding = T::default_epsilon() * T::of(8.0) * (t.abs() + T::one());
        t - since >= self.min_duration - rounding
    }

    fn record(state: &mut DetectorState<N, T>, t: T, r: &Vector<N, T>, band: &Vector<N, T>) {
        let Some(e) = &mut state.current else { return };
        let mut ratio = T::zero();
        for i in 0..N {
            let a = r[i].abs();
            if Self::exceeds(r[i], band[i]) {
                e.joints[i] = true;
                e.link = e.link.max(i);
            }
            if a > e.peak[i] || a.is_nan() {
                e.peak[i] = a;
            }
            let x = a / band[i];
            if x > ratio || x.is_nan() {
                ratio = x;
            }
        }
        if ratio > state.worst_ratio || ratio.is_nan() {
            state.worst_ratio = ratio;
            e.external = *r;
            e.external_at = t;
        }
    }
}
