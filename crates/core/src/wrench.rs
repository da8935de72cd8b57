//! The wrench at a point of the arm from its external joint torque: a force/torque sensor
//! without the sensor.
//!
//! A force `f` that the environment applies to the arm at the point `p`, and a moment `m`, give
//! the joint torque `tau_ext = J(q)^T [f; m]` ([`PointJacobian`], rows linear then angular): the
//! external torque the estimators give (a drive that holds the arm still against the push
//! applies `-tau_ext`). The wrench estimated is that one, the environment's on the arm. The estimate inverts it by a damped least
//! squares on the singular directions of `J` (Nakamura and Hanafusa, 1986; Maciejewski and Klein,
//! 1988: the damping rises only as a direction's singular value falls below a band):
//!
//! `F_hat = sum_k u_k (u_k^T J tau_ext) / (sigma_k^2 + lambda_k^2)`, with
//! `lambda_k^2 = lambda^2 (1 - (sigma_k / epsilon)^2)` for `sigma_k < epsilon`, else 0,
//!
//! where `J J^T = sum_k sigma_k^2 u_k u_k^T` (a 6 x 6 symmetric eigenproblem, bounded in its
//! iterations). Away from a singularity (every `sigma_k >= epsilon`) and with six or more
//! joints this is the exact least-squares wrench `(J J^T)^-1 J tau_ext`, which reproduces any
//! wrench exactly (a 7-joint arm's redundancy adds equations, not unknowns). A direction the arm
//! cannot feel (`sigma_k = 0`: a 4-joint arm has two) gives no force along it, and the singular
//! values and their directions are reported with every estimate, so that what the arm can feel
//! there, and how well, is said rather than hidden: `sigma_k` is the joint torque [N m] a unit
//! wrench along `u_k` makes.
//!
//! Force then torque, in N and N m, in the root (world) frame or in the body's frame. A tare
//! (as a force/torque sensor is zeroed at a pose) is subtracted from every estimate. The
//! external torque is what the estimators give (the GMO's or MUDE's `d_hat`, the USDE's
//! `eps_hat + H_f`): a payload that is in the model is not in it, so it is not counted as a
//! push. `no_std`, no allocation; [`Wrench::of`] takes bounded time.

use nalgebra::{Matrix3, SMatrix, SymmetricEigen, Vector3, Vector6};

use crate::model::PointJacobian;
use crate::{Real, Vector};

/// The frame a wrench is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Frame {
    /// The root (world) frame's axes.
    #[default]
    World,
    /// The body's own axes (a sensor's frame on the flange).
    Link,
}

/// The damped least squares' settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping<T = f64> {
    /// `lambda`: the damping reached at a singular value of 0 \[N m\].
    pub lambda: T,
    /// `epsilon`: the singular value below which the damping starts \[N m per unit wrench\].
    pub epsilon: T,
}

impl<T: Real> Default for Damping<T> {
    /// `lambda = epsilon = 0.01`: a direction whose unit wrench makes less than 0.01 N m at
    /// the joints (a force of 1 N at 1 cm from the axes) is damped, fully at 0; torque noise
    /// `e` [N m] then makes at most `e / epsilon` of wrench along it (3 N for 0.03 N m).
    /// (A direction mixes force and moment, so its singular value mixes a lever arm [m] and a
    /// ratio: the band is a torque per unit wrench, whatever the mix.)
    fn default() -> Self {
        Self {
            lambda: T::of(0.01),
            epsilon: T::of(0.01),
        }
    }
}

/// An estimated wrench, and how well the arm feels each direction there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench<T = f64> {
    /// Force \[N\].
    pub force: Vector3<T>,
    /// Torque (moment about the point) \[N m\].
    pub torque: Vector3<T>,
    /// The singular values of `J`, largest first \[N m per unit wrench\]: 0 for a direction the
    /// arm cannot feel.
    pub singular_values: [T; 6],
    /// Their directions (columns, in the wrench's frame; force part then torque part).
    pub directions: SMatrix<T, 6, 6>,
    /// Whether a direction was damped (a singular value below `epsilon`).
    pub damped: bool,
}

impl<T: Real> Wrench<T> {
    /// The wrench whose joint torque is `tau_ext` at the point and pose of `jacobian`, in
    /// `frame`, less `tare` (force then torque, in the same frame). `None` when the
    /// eigenproblem does not converge within its bounded iterations (a NaN in `tau_ext` or `q`).
    pub fn of<const N: usize>(
        jacobian: &PointJacobian<N, T>,
        tau_ext: &Vector<N, T>,
        damping: &Damping<T>,
        frame: Frame,
        tare: &Vector6<T>,
    ) -> Option<Self> {
        let j = &jacobian.j;
        let jjt: SMatrix<T, 6, 6> = j * j.transpose();
        let eig = SymmetricEigen::try_new(jjt, T::default_epsilon(), 100)?;
        let rhs: Vector6<T> = j * tau_ext;
        // Directions largest first.
        let mut order = [0, 1, 2, 3, 4, 5];
        order.sort_unstable_by(|&a, &b| {
            eig.eigenvalues[b]
                .partial_cmp(&eig.eigenvalues[a])
                .unwrap_or(core::cmp::Ordering::Equal)
        });
        let top = eig.eigenvalues[order[0]].max(T::zero());
        let mut f = Vector6::<T>::zeros();
        let mut singular_values = [T::zero(); 6];
        let mut directions = SMatrix::<T, 6, 6>::zeros();
        let mut damped = false;
        let (lambda2, eps) = (damping.lambda * damping.lambda, damping.epsilon);
        for (k, &c) in order.iter().enumerate() {
            // Eigenvalues at rounding level of the largest are zero singular values.
            let s2 = if eig.eigenvalues[c] > top * T::of(1e-14) {
                eig.eigenvalues[c]
            } else {
                T::zero()
            };
            let sigma = s2.sqrt();
            let u = eig.eigenvectors.column(c);
            let l2 = if sigma < eps {
                damped = true;
                lambda2 * (T::one() - (sigma / eps) * (sigma / eps))
            } else {
                T::zero()
            };
            let denominator = s2 + l2;
            if denominator > T::zero() {
                f += u * (u.dot(&rhs) / denominator);
            }
            singular_values[k] = sigma;
            directions.set_column(k, &u);
        }
        let (mut force, mut torque) = (
            f.fixed_rows::<3>(0).into_owned(),
            f.fixed_rows::<3>(3).into_owned(),
        );
        if frame == Frame::Link {
            let rt: Matrix3<T> = jacobian.rotation.transpose();
            force = rt * force;
            torque = rt * torque;
            for k in 0..6 {
                let col = directions.column(k).into_owned();
                let (a, b) = (rt * col.fixed_rows::<3>(0), rt * col.fixed_rows::<3>(3));
                directions.set_column(k, &Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2]));
            }
        }
        force -= tare.fixed_rows::<3>(0);
        torque -= tare.fixed_rows::<3>(3);
        if !(force.iter().chain(torque.iter()).all(|x| x.is_finite())) {
            return None;
        }
        Some(Self {
            force,
            torque,
            singular_values,
            directions,
            damped,
        })
    }

    /// Force then torque, as one vector (a tare is one).
    pub fn as_vector(&self) -> Vector6<T> {
        Vector6::new(
            self.force[0],
            self.force[1],
            self.force[2],
            self.torque[0],
            self.torque[1],
            self.torque[2],
        )
    }
}
