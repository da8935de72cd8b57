//! Shared by the core's integration tests.

use nalgebra::{Isometry3, Matrix3, Vector3};
use usde_core::model::{Chain, JointKind, Link};

/// The largest absolute entry, or infinity if any entry is NaN or infinite (`amax` skips NaN,
/// so a residual check must not use it alone).
#[allow(dead_code)]
pub fn err<const R: usize, const C: usize>(m: nalgebra::SMatrix<f64, R, C>) -> f64 {
    if m.iter().all(|x| x.is_finite()) {
        m.amax()
    } else {
        f64::INFINITY
    }
}

/// Two revolute links about y with offset centres of mass, under gravity: a small URDF-style arm.
#[allow(dead_code)]
pub fn two_link_chain() -> Chain<2> {
    let link = |x: f64| Link {
        kind: JointKind::Revolute,
        origin: Isometry3::translation(x, 0.0, 0.0),
        axis: Vector3::y_axis(),
        mass: 1.5,
        com: Vector3::new(0.2, 0.0, 0.05),
        inertia: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.015)),
    };
    Chain::new([link(0.0), link(0.4)], Vector3::new(0.0, 0.0, -9.81)).unwrap()
}
