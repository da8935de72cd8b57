//! Desired trajectories `q_d(t)` with their first two derivatives.

use usde_core::signal::Reference;
use usde_core::Vector;

/// A reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trajectory<const N: usize> {
    /// `q_d = amplitude sin(omega t)`; the paper's simulation uses amplitude 1 rad, omega 1 rad/s.
    Sine {
        /// Amplitude per joint \[rad\].
        amplitude: Vector<N>,
        /// Angular frequency [rad/s].
        omega: f64,
    },
    /// A step to `target` at `start`, smoothed by `1/(smoothing s + 1)^2`, which also gives
    /// `q_d'` and `q_d''` in closed form.
    Step {
        /// Final position per joint \[rad\].
        target: Vector<N>,
        /// Time of the step \[s\].
        start: f64,
        /// Time constant of the double low-pass \[s\].
        smoothing: f64,
    },
}

impl<const N: usize> Trajectory<N> {
    /// `(q_d, q_d', q_d'')` at time `t`.
    pub fn at(&self, t: f64) -> Reference<N> {
        match *self {
            Trajectory::Sine { amplitude, omega } => {
                let (s, c) = (omega * t).sin_cos();
                Reference {
                    q: amplitude * s,
                    qd: amplitude * (omega * c),
                    qdd: amplitude * (-omega * omega * s),
                }
            }
            Trajectory::Step {
                target,
                start,
                smoothing: tc,
            } => {
                let u = t - start;
                if u < 0.0 {
                    return Reference::hold(Vector::zeros());
                }
                let e = (-u / tc).exp();
                Reference {
                    q: target * (1.0 - (1.0 + u / tc) * e),
                    qd: target * (u / (tc * tc) * e),
                    qdd: target * ((1.0 - u / tc) / (tc * tc) * e),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form derivatives match finite differences of the position.
    #[test]
    fn derivatives_match_finite_differences() {
        let refs = [
            Trajectory::Sine {
                amplitude: Vector::<2>::new(1.0, 0.5),
                omega: 1.3,
            },
            Trajectory::Step {
                target: Vector::<2>::new(1.0, -2.0),
                start: 0.5,
                smoothing: 0.1,
            },
        ];
        let h = 1e-6;
        for r in refs {
            for &t in &[0.7, 1.1, 2.9] {
                let (a, b, c) = (r.at(t - h), r.at(t), r.at(t + h));
                let qd = (c.q - a.q) / (2.0 * h);
                let qdd = (c.qd - a.qd) / (2.0 * h);
                assert!((qd - b.qd).amax() < 1e-6, "{r:?} q_d' at {t}");
                assert!((qdd - b.qdd).amax() < 1e-5, "{r:?} q_d'' at {t}");
            }
        }
    }
}
