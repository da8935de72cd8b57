//! The geometric Jacobian of a point fixed on a body (Siciliano et al., *Robotics: Modelling,
//! Planning and Control*, 2009, eq. 3.30): in the root frame, the velocity of the point `p` and
//! the body's angular velocity are `[p'; w] = J(q) q'` with, for each joint `i` up to the body
//! (axis `z_i` through `p_i`),
//!
//! * revolute: `J_i = [z_i x (p - p_i); z_i]`,
//! * prismatic: `J_i = [z_i; 0]`,
//!
//! and zero columns for the joints beyond it. From the walk's unit twists
//! `S_i = (z_i, p_i x z_i)` (angular, then linear at the root's origin) this is
//! `J_i = [S_i,lin + z_i x p; z_i]`. Rows are linear then angular, the order of a wrench's force
//! then torque (ros2_control's force/torque sensor, `geometry_msgs/Wrench`), so that
//! `tau = J^T [f; m]` for a force `f` at `p` and a moment `m`.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::Chain;
use crate::{Real, Vector};

/// A point's Jacobian and where it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointJacobian<const N: usize, T = f64> {
    /// `[p'; w] = J q'`, rows linear then angular, in the root frame.
    pub j: SMatrix<T, 6, N>,
    /// The point in the root frame.
    pub point: Vector3<T>,
    /// The axes of the frame the point is on, in the root frame (the body's; a caller may turn
    /// them to a link held to it).
    pub rotation: Matrix3<T>,
}

impl<T: Real, const N: usize> Chain<N, T> {
    /// The Jacobian of the point `offset` (in body `body`'s frame: the frame of its joint's
    /// child link) at `q`. `body` is 0-based, root to tip; a body past the tip is the tip.
    pub fn point_jacobian(
        &self,
        q: &Vector<N, T>,
        body: usize,
        offset: &Vector3<T>,
    ) -> PointJacobian<N, T> {
        let body = body.min(N.saturating_sub(1));
        let mut s = [nalgebra::Vector6::<T>::zeros(); N];
        let (mut rotation, mut origin) = (Matrix3::identity(), Vector3::zeros());
        self.walk(q, &Self::sincos(q), |i, si, _, rot, pos| {
            s[i] = *si;
            if i == body {
                (rotation, origin) = (*rot, *pos);
            }
        });
        let point = origin + rotation * offset;
        let mut j = SMatrix::<T, 6, N>::zeros();
        for (i, si) in s.iter().enumerate().take(body + 1) {
            let z = Vector3::new(si[0], si[1], si[2]);
            let linear = Vector3::new(si[3], si[4], si[5]) + z.cross(&point);
            for r in 0..3 {
                j[(r, i)] = linear[r];
                j[(r + 3, i)] = z[r];
            }
        }
        PointJacobian { j, point, rotation }
    }
}
