//! Mass properties: the union of rigid bodies (parallel-axis theorem) and the rules the mature
//! libraries apply to inertias. A body must have a non-negative mass and a positive
//! semidefinite rotational inertia (checked on the merged bodies, so that a dummy frame with zero
//! inertia is fine); whether the arm's mass matrix stays positive definite is the chain's check.
//! A link whose principal moments violate the triangle inequality `I1 <= I2 + I3` (no mass
//! distribution has them) is only implausible: a warning, an error when strict.

use nalgebra::{Matrix3, Vector3};

/// Mass, centre of mass and rotational inertia about the centre of mass, in one frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MassProps {
    pub mass: f64,
    pub com: Vector3<f64>,
    pub inertia: Matrix3<f64>,
}

impl MassProps {
    pub const ZERO: MassProps = MassProps {
        mass: 0.0,
        com: Vector3::new(0.0, 0.0, 0.0),
        inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// The union of two bodies (parallel-axis theorem). A massless body's rotational inertia
    /// (a pure rotor) is the same about every point and is added unshifted.
    pub fn add(&self, o: &MassProps) -> MassProps {
        let mass = self.mass + o.mass;
        if mass == 0.0 {
            return MassProps {
                inertia: self.inertia + o.inertia,
                ..MassProps::ZERO
            };
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let shift = |p: &MassProps| {
            let d = p.com - com;
            p.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * p.mass
        };
        MassProps {
            mass,
            com,
            inertia: shift(self) + shift(o),
        }
    }
}

/// The principal moments of a symmetric inertia, ascending.
pub(crate) fn principal_moments(i: &Matrix3<f64>) -> [f64; 3] {
    let e = i.symmetric_eigen().eigenvalues;
    let mut m = [e[0], e[1], e[2]];
    m.sort_by(f64::total_cmp);
    m
}

/// Rounding allowed in the inertia rules, relative to the largest principal moment.
const TOLERANCE: f64 = 1e-9;

/// Whether the symmetric `i` is positive semidefinite up to rounding.
pub(crate) fn semidefinite(i: &Matrix3<f64>) -> bool {
    let [lo, _, hi] = principal_moments(i);
    lo >= -TOLERANCE * hi.abs().max(f64::MIN_POSITIVE)
}

/// Why the inertia of a link is implausible, if it is: not positive semidefinite, or principal
/// moments that break the triangle inequality.
pub(crate) fn implausible(i: &Matrix3<f64>) -> Option<String> {
    let [a, b, c] = principal_moments(i);
    let moments = format!("principal moments {a:.6e}, {b:.6e}, {c:.6e}");
    if !semidefinite(i) {
        Some(format!("inertia is not positive semidefinite ({moments})"))
    } else if c > (a + b) * (1.0 + TOLERANCE) + TOLERANCE * c {
        Some(format!(
            "inertia breaks the triangle inequality I1 <= I2 + I3 ({moments}): no mass distribution has it"
        ))
    } else {
        None
    }
}
