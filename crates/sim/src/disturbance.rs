//! Disturbances acting on the plant: the paper's friction (28)-(30) and additive signals.
//!
//! Friction, elementwise, with `T = sat(tau, zeta)` (29) and `f = zeta sign(q') + psi q'` (30):
//!
//! ```text
//! d = f + (T - f) exp(-(q'/ell)^2)                                  (28)
//! ```
//!
//! Literally, (28) enters (1) with a plus sign: at rest it equals `sat(tau)` and pushes along the
//! torque, the opposite of physical friction. [`FrictionSign::Paper`] keeps it
//! as printed (what the paper simulated); [`FrictionSign::Physical`] negates it, so that it
//! opposes motion and, at rest, cancels the torque up to `zeta`. `d` is continuous in `q'`
//! (`sign` is multiplied by `1 - exp(-(q'/ell)^2)`); its kinks come from the saturation.

use usde_core::Vector;

/// The sign with which (28) enters the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionSign {
    /// As printed: `+d` in eq. (1).
    Paper,
    /// Opposing motion: `-d` in eq. (1).
    Physical,
}

/// The friction disturbance of eqs. (28)-(30).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction<const N: usize> {
    /// Steepness `ell` [rad/s]; the paper: 0.1.
    pub ell: f64,
    /// Coulomb level and saturation `zeta` [N m]; the paper: `[0.541, 0.876]`.
    pub zeta: Vector<N>,
    /// Viscous coefficient `psi` [N m s/rad]; the paper: `[0.0676, 0.088]`.
    pub psi: Vector<N>,
    /// Sign convention.
    pub sign: FrictionSign,
}

impl<const N: usize> Friction<N> {
    /// `d(q', tau)` of eq. (28), with the chosen sign.
    pub fn torque(&self, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let s = match self.sign {
            FrictionSign::Paper => 1.0,
            FrictionSign::Physical => -1.0,
        };
        Vector::<N>::from_fn(|i, _| {
            let zeta = self.zeta[i];
            let big_t = tau[i].clamp(-zeta, zeta);
            let sign = if qd[i] > 0.0 {
                1.0
            } else if qd[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            let f = zeta * sign + self.psi[i] * qd[i];
            s * (f + (big_t - f) * (-(qd[i] / self.ell).powi(2)).exp())
        })
    }
}

/// A disturbance that adds to the torque, independent of the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Additive<const N: usize> {
    /// `amplitude sin(2 pi frequency t)`.
    Sine {
        /// Amplitude per joint [N m].
        amplitude: Vector<N>,
        /// Frequency \[Hz\].
        frequency: f64,
    },
    /// A constant torque [N m].
    Constant {
        /// Value per joint [N m].
        value: Vector<N>,
    },
}

impl<const N: usize> Additive<N> {
    /// Whether `self` and `other` are the same disturbance to the last bit (`-0.0` is not
    /// `0.0` here, as it is for `==`), so that one's torques may stand for the other's.
    pub fn same_bits(&self, other: &Self) -> bool {
        let bits = |v: &Vector<N>| v.map(f64::to_bits);
        match (self, other) {
            (
                Additive::Sine {
                    amplitude: a,
                    frequency: f,
                },
                Additive::Sine {
                    amplitude: b,
                    frequency: g,
                },
            ) => bits(a) == bits(b) && f.to_bits() == g.to_bits(),
            (Additive::Constant { value: a }, Additive::Constant { value: b }) => {
                bits(a) == bits(b)
            }
            _ => false,
        }
    }

    /// The torque at time `t`.
    pub fn torque(&self, t: f64) -> Vector<N> {
        match self {
            Additive::Sine {
                amplitude,
                frequency,
            } => amplitude * (2.0 * std::f64::consts::PI * frequency * t).sin(),
            Additive::Constant { value } => *value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn friction(sign: FrictionSign) -> Friction<2> {
        Friction {
            ell: 0.1,
            zeta: Vector::<2>::new(0.541, 0.876),
            psi: Vector::<2>::new(0.0676, 0.088),
            sign,
        }
    }

    #[test]
    fn paper_sign_pushes_along_the_torque_at_rest_and_physical_opposes_it() {
        let tau = Vector::<2>::new(0.3, -5.0);
        let rest = Vector::<2>::zeros();
        // At rest: d = T = sat(tau, zeta).
        let paper = friction(FrictionSign::Paper).torque(&rest, &tau);
        assert_eq!(paper, Vector::<2>::new(0.3, -0.876));
        let physical = friction(FrictionSign::Physical).torque(&rest, &tau);
        assert_eq!(physical, -paper);
        // Moving fast (|q'| >> ell): d -> f = zeta sign(q') + psi q'.
        let qd = Vector::<2>::new(2.0, -3.0);
        let fast = friction(FrictionSign::Paper).torque(&qd, &tau);
        let f = Vector::<2>::new(0.541 + 0.0676 * 2.0, -0.876 - 0.088 * 3.0);
        assert!((fast - f).amax() < 1e-12);
        // Physical friction does negative work on the motion.
        let physical = friction(FrictionSign::Physical).torque(&qd, &tau);
        assert!(physical.dot(&qd) < 0.0);
    }

    #[test]
    fn friction_is_continuous_in_velocity() {
        let tau = Vector::<2>::new(0.2, 0.4);
        let fr = friction(FrictionSign::Paper);
        let at = |v: f64| fr.torque(&Vector::<2>::new(v, -v), &tau);
        assert!((at(1e-9) - at(-1e-9)).amax() < 1e-6);
        assert!((at(1e-9) - at(0.0)).amax() < 1e-6);
    }
}
