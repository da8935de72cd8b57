//! Hand guiding: an admittance closed on the estimated tool wrench, turned into joint references
//! by a damped least-squares inverse kinematics.
//!
//! The tool follows the admittance (Hogan, "Impedance control", 1985; the admittance form of
//! ros2_control's `admittance_controller`), per direction of its twist `v = [p'; w]` (world axes,
//! linear then angular) under the wrench `F` there (force then moment, the environment's on the
//! arm: a hand pushing the tool):
//!
//! `M_a v' + D_a v = band(F)`,
//!
//! with a mass `M_a` and a damping `D_a` for translation and for rotation, and a dead band at the
//! estimate's noise: `band(f) = f (1 - b / |f|)` for `|f| > b`, else 0 (the force and the moment
//! each, so that the law is continuous and a push below the band moves nothing). Each sample,
//! exactly for a wrench held over `dt`: `v <- e^(-dt D/M) v + (1 - e^(-dt D/M)) band(F) / D`,
//! then `|p'|` and `|w|` are held under `max_speed` (the scaled twist is the state: no wind-up).
//! The joints follow by a damped least squares (Wampler, 1986; Nakamura and Hanafusa, 1986) at
//! the reference pose, damped per singular direction of `J` as the wrench is
//! ([`crate::wrench::damped_inverse`]: only the directions whose singular value falls below a
//! band, so that away from a singularity the tool moves at exactly the twist):
//!
//! `q_d' = J(q_d)^T (J J^T)^+_damped v`, `q_d <- q_d + dt q_d'`, `q_d'' = (q_d' - q_d'_prev) / dt`,
//!
//! which a joint controller (the estimators' composite controllers) tracks. The reference is
//! integrated on itself, not on the measured pose, so that a tracking error is not fed back as
//! motion. Safety: every default errs towards moving less (see [`Admittance::default`]), and a
//! wrench that is not finite stops the tool (its twist is zeroed, the reference holds).
//! `no_std`, no allocation, bounded time.

use nalgebra::{Vector3, Vector6};

use crate::error::Error;
use crate::model::PointJacobian;
use crate::signal::Reference;
use crate::wrench::{damped_inverse, Damping, WarmStart};
use crate::{Real, Vector};

/// The admittance's parameters, translation then rotation in each pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Admittance<T = f64> {
    /// `M_a` \[kg\], \[kg m^2\].
    pub mass: [T; 2],
    /// `D_a` \[N s/m\], \[N m s/rad\].
    pub damping: [T; 2],
    /// The dead band on `|f|` \[N\] and `|m|` \[N m\].
    pub dead_band: [T; 2],
    /// The largest tool speed \[m/s\], \[rad/s\].
    pub max_speed: [T; 2],
    /// The inverse kinematics' damping, per singular direction of `J` as the wrench's
    /// ([`crate::wrench`]): `lambda` reached at a singular value of 0, from `epsilon` down (in
    /// the Jacobian's units, m and 1).
    pub ik_damping: Damping<T>,
}

impl<T: Real> Default for Admittance<T> {
    /// `M_a` = 5 kg and 0.1 kg m^2, `D_a` = 50 N s/m and 2 N m s/rad (0.1 s and 0.05 s time
    /// constants: a 10 N push moves the tool at 0.2 m/s, 1 N m turns it at 0.5 rad/s), a dead band
    /// of 3 N and 0.3 N m (above what the estimate gives with no push on an identified model;
    /// a model 10 % off gives more, see docs/wrench.md), the speed held under 0.25 m/s (the
    /// reduced speed of ISO 10218-1 for collaborative operation) and 0.5 rad/s, and the inverse
    /// kinematics damped from a singular value of 0.1 down to `lambda` = 0.05 at 0 (a joint
    /// then moves at most 1 / (2 lambda) = 10 rad/s per m/s of the tool).
    fn default() -> Self {
        Self {
            mass: [T::of(5.0), T::of(0.1)],
            damping: [T::of(50.0), T::of(2.0)],
            dead_band: [T::of(3.0), T::of(0.3)],
            max_speed: [T::of(0.25), T::of(0.5)],
            ik_damping: Damping {
                lambda: T::of(0.05),
                epsilon: T::of(0.1),
            },
        }
    }
}

impl<T: Real> Admittance<T> {
    /// Checks that masses, dampings and speeds are positive and finite, the dead bands and
    /// `lambda` finite and not negative.
    pub fn check(&self) -> Result<(), Error> {
        let positive = [
            ("mass", self.mass[0]),
            ("rotational mass", self.mass[1]),
            ("damping", self.damping[0]),
            ("rotational damping", self.damping[1]),
            ("max_speed", self.max_speed[0]),
            ("max angular speed", self.max_speed[1]),
        ];
        for (name, v) in positive {
            if !(v > T::zero() && v.is_finite()) {
                return Err(Error::NonPositive {
                    name,
                    value: v.to_f64(),
                });
            }
        }
        let not_negative = [
            ("dead_band", self.dead_band[0]),
            ("rotational dead_band", self.dead_band[1]),
            ("ik_damping", self.ik_damping.lambda),
        ];
        for (name, v) in not_negative {
            if !v.is_finite() {
                return Err(Error::NotFinite { name });
            }
            if v < T::zero() {
                return Err(Error::NonPositive {
                    name,
                    value: v.to_f64(),
                });
            }
        }
        let eps = self.ik_damping.epsilon;
        if !(eps > T::zero() && eps.is_finite()) {
            return Err(Error::NonPositive {
                name: "ik_damping epsilon",
                value: eps.to_f64(),
            });
        }
        Ok(())
    }
}

/// The guided tool's state: its twist and the joint reference it has integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guide<const N: usize, T = f64> {
    pub(crate) params: Admittance<T>,
    /// The tool's commanded twist (linear then angular, world).
    pub(crate) twist: Vector6<T>,
    pub(crate) reference: Reference<N, T>,
    /// `J J^T`'s directions at the last sample.
    pub(crate) warm: WarmStart<T>,
}

impl<T: Real, const N: usize> Guide<N, T> {
    /// A guide holding the pose `q` (parameters checked).
    pub fn new(params: Admittance<T>, q: Vector<N, T>) -> Result<Self, Error> {
        params.check()?;
        if !q.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "q" });
        }
        Ok(Self {
            params,
            twist: Vector6::zeros(),
            reference: Reference::hold(q),
            warm: WarmStart::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Admittance<T> {
        &self.params
    }

    /// The commanded twist (linear then angular, world) after the last step.
    pub fn twist(&self) -> &Vector6<T> {
        &self.twist
    }

    /// The joint reference after the last step.
    pub fn reference(&self) -> &Reference<N, T> {
        &self.reference
    }

    /// Holds the pose `q` with the tool at rest (after a stop, or to resume from where the arm is).
    pub fn hold(&mut self, q: Vector<N, T>) {
        self.twist = Vector6::zeros();
        self.reference = Reference::hold(q);
    }

    /// One sample: the wrench `wrench` at the tool (force then moment, world axes, held over the
    /// last `dt` [s]) and the tool's Jacobian `jacobian` at [`Guide::reference`]'s pose give the
    /// next joint reference. A wrench or `dt` that is not finite (or `dt` not positive) stops the
    /// tool where its reference is.
    pub fn step(
        &mut self,
        jacobian: &PointJacobian<N, T>,
        wrench: &Vector6<T>,
        dt: T,
    ) -> &Reference<N, T> {
        if !(dt > T::zero() && dt.is_finite() && wrench.iter().all(|x| x.is_finite())) {
            self.twist = Vector6::zeros();
            self.reference.qd = Vector::zeros();
            self.reference.qdd = Vector::zeros();
            return &self.reference;
        }
        let p = &self.params;
        for (part, row) in [(0usize, 0usize), (1, 3)] {
            let f = Vector3::new(wrench[row], wrench[row + 1], wrench[row + 2]);
            let magnitude = f.norm();
            let band = p.dead_band[part];
            let pushed = if magnitude > band {
                f * ((magnitude - band) / magnitude)
            } else {
                Vector3::zeros()
            };
            let decay = (-dt * p.damping[part] / p.mass[part]).exp();
            let mut v = Vector3::new(self.twist[row], self.twist[row + 1], self.twist[row + 2])
                * decay
                + pushed * ((T::one() - decay) / p.damping[part]);
            let speed = v.norm();
            if speed > p.max_speed[part] {
                v *= p.max_speed[part] / speed;
            }
            for k in 0..3 {
                self.twist[row + k] = v[k];
            }
        }
        let j = &jacobian.j;
        let qd = match damped_inverse(j, &self.twist, &p.ik_damping, &mut self.warm) {
            Some(solved) => j.transpose() * solved.x,
            // J is not finite.
            None => Vector::zeros(),
        };
        if !qd.iter().all(|x| x.is_finite()) || !j.iter().all(|x| x.is_finite()) {
            self.twist = Vector6::zeros();
            self.reference.qd = Vector::zeros();
            self.reference.qdd = Vector::zeros();
            return &self.reference;
        }
        self.reference.qdd = (qd - self.reference.qd) / dt;
        self.reference.qd = qd;
        self.reference.q += qd * dt;
        &self.reference
    }
}
