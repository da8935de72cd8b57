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
//! where `J J^T = sum_k sigma_k^2 u_k u_k^T`: a 6 x 6 symmetric eigenproblem, solved by cyclic
//! Jacobi rotations (Golub and Van Loan, *Matrix Computations*, 4th ed., sec. 8.5), started from
//! the previous sample's directions ([`WarmStart`]) and bounded in its sweeps. Away from a singularity (every `sigma_k >= epsilon`) and with six or more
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

use nalgebra::{Matrix3, SMatrix, Vector3, Vector6};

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
        Self::tracked(
            jacobian,
            tau_ext,
            damping,
            frame,
            tare,
            &mut WarmStart::default(),
        )
    }

    /// [`Wrench::of`], with the eigenproblem started from the previous sample's directions
    /// (`warm`, updated): a pose that moved little since makes it one or two Jacobi sweeps
    /// instead of the six to ten of a cold start. What a per-tick estimator calls.
    pub fn tracked<const N: usize>(
        jacobian: &PointJacobian<N, T>,
        tau_ext: &Vector<N, T>,
        damping: &Damping<T>,
        frame: Frame,
        tare: &Vector6<T>,
        warm: &mut WarmStart<T>,
    ) -> Option<Self> {
        let j = &jacobian.j;
        let Solved {
            x: f,
            singular_values,
            mut directions,
            damped,
        } = damped_inverse(j, &(j * tau_ext), damping, warm)?;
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

/// `x = sum_k u_k (u_k^T b) / (sigma_k^2 + lambda_k^2)`: the damped inverse of `J J^T` on `b`
/// (this module's equation, with `b = J tau_ext` for the wrench; hand guiding's inverse
/// kinematics is `J^T x` with `b` the twist), and `J J^T`'s singular values and directions,
/// largest first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solved<T> {
    /// The solution.
    pub x: Vector6<T>,
    /// The singular values of `J`, largest first (0 at rounding level of the largest).
    pub singular_values: [T; 6],
    /// Their directions (columns).
    pub directions: SMatrix<T, 6, 6>,
    /// Whether a direction was damped.
    pub damped: bool,
}

/// [`Solved`] for `j` and `b`, `J J^T`'s eigenproblem started from `warm` (updated). `None`
/// when it does not converge (a NaN).
pub fn damped_inverse<T: Real, const N: usize>(
    j: &SMatrix<T, 6, N>,
    b: &Vector6<T>,
    damping: &Damping<T>,
    warm: &mut WarmStart<T>,
) -> Option<Solved<T>> {
    let jjt: SMatrix<T, 6, 6> = j * j.transpose();
    // Away from a singularity (every sigma_k > epsilon: J J^T - epsilon^2 I is positive definite,
    // which its Cholesky factorization certifies) nothing is damped and x = (J J^T)^-1 b
    // exactly, by Cholesky; the eigenproblem is then only for the report, and its directions,
    // within 1e-6 of converged, give the singular values to about 1e-12 (the error of a
    // Rayleigh quotient is the square of its direction's).
    let eps2 = damping.epsilon * damping.epsilon;
    let shifted = jjt - SMatrix::<T, 6, 6>::identity() * eps2;
    if !b.iter().all(|x| x.is_finite()) {
        return None;
    }
    let clear = shifted
        .cholesky()
        .and_then(|_| jjt.cholesky())
        .map(|c| c.solve(b));
    let eig = warm.solve(
        &jjt,
        if clear.is_some() {
            T::of(1e-6)
        } else {
            T::of(1e-13)
        },
    )?;
    // Directions largest first.
    let mut order = [0, 1, 2, 3, 4, 5];
    order.sort_unstable_by(|&a, &c| {
        eig.eigenvalues[c]
            .partial_cmp(&eig.eigenvalues[a])
            .unwrap_or(core::cmp::Ordering::Equal)
    });
    let top = eig.eigenvalues[order[0]].max(T::zero());
    let mut x = Vector6::<T>::zeros();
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
        if clear.is_none() && denominator > T::zero() {
            x += u * (u.dot(b) / denominator);
        }
        singular_values[k] = sigma;
        directions.set_column(k, &u);
    }
    if let Some(exact) = clear {
        x = exact;
        damped = false;
    }
    Some(Solved {
        x,
        singular_values,
        directions,
        damped,
    })
}

/// Cyclic Jacobi sweeps at most: a cold start of a 6 x 6 takes 6 to 10 (quadratic convergence).
const SWEEPS: usize = 30;

/// An eigen decomposition of `J J^T`, kept from one sample to the next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarmStart<T = f64> {
    /// Orthonormal columns: the last sample's eigenvectors (the identity before the first).
    v: SMatrix<T, 6, 6>,
    /// Samples since `v` was last re-orthonormalized.
    age: u32,
}

impl<T: Real> Default for WarmStart<T> {
    fn default() -> Self {
        Self {
            v: SMatrix::identity(),
            age: 0,
        }
    }
}

/// Eigenvalues and eigenvectors (columns, in the same order, unsorted).
struct Eigen<T> {
    eigenvalues: Vector6<T>,
    eigenvectors: SMatrix<T, 6, 6>,
}

impl<T: Real> WarmStart<T> {
    /// `a = V diag(values) V^T` by Jacobi rotations on `V^T a V` until every off-diagonal is
    /// below `small` of its pair's diagonal, with `V` started at the last sample's and left at
    /// this one's. `None` (and a cold start next time) when it does not
    /// converge within [`SWEEPS`] (a NaN).
    fn solve(&mut self, a: &SMatrix<T, 6, 6>, small: T) -> Option<Eigen<T>> {
        // Rounding in the rotations accumulates in V over millions of samples: re-orthonormalize
        // it now and then (modified Gram-Schmidt).
        self.age += 1;
        if self.age >= 1024 {
            self.age = 0;
            for c in 0..6 {
                for p in 0..c {
                    let d = self.v.column(p).dot(&self.v.column(c));
                    let vp = self.v.column(p).into_owned();
                    self.v.column_mut(c).axpy(-d, &vp, T::one());
                }
                let norm = self.v.column(c).norm();
                self.v.column_mut(c).unscale_mut(norm);
            }
        }
        let mut b: SMatrix<T, 6, 6> = self.v.transpose() * a * self.v;
        let v = &mut self.v;
        // A pair is done when its off-diagonal is below `small` of its diagonal's scale (the
        // eigenvalues' error is then the square of that; the directions' is that, relative).
        let floor = T::default_epsilon() * T::default_epsilon();
        for _ in 0..SWEEPS {
            let mut rotated = false;
            for p in 0..5 {
                for q in p + 1..6 {
                    let bpq = b[(p, q)];
                    let (bpp, bqq) = (b[(p, p)], b[(q, q)]);
                    if !bpq.is_finite() {
                        *self = Self::default();
                        return None;
                    }
                    if bpq.abs() <= small * (bpp.abs() + bqq.abs()) + floor {
                        continue;
                    }
                    rotated = true;
                    // The rotation that zeroes b_pq (Golub and Van Loan, alg. 8.5.1).
                    let theta = (bqq - bpp) / (bpq + bpq);
                    let t = theta.signum() / (theta.abs() + (theta * theta + T::one()).sqrt());
                    let c = T::one() / (t * t + T::one()).sqrt();
                    let s = t * c;
                    // B <- J^T B J, symmetric: rows and columns p and q.
                    for k in (0..6).filter(|&k| k != p && k != q) {
                        let (bkp, bkq) = (b[(k, p)], b[(k, q)]);
                        let (np, nq) = (c * bkp - s * bkq, s * bkp + c * bkq);
                        (b[(k, p)], b[(p, k)], b[(k, q)], b[(q, k)]) = (np, np, nq, nq);
                    }
                    b[(p, p)] = bpp - t * bpq;
                    b[(q, q)] = bqq + t * bpq;
                    b[(p, q)] = T::zero();
                    b[(q, p)] = T::zero();
                    for k in 0..6 {
                        let (vkp, vkq) = (v[(k, p)], v[(k, q)]);
                        v[(k, p)] = c * vkp - s * vkq;
                        v[(k, q)] = s * vkp + c * vkq;
                    }
                }
            }
            if !rotated {
                return Some(Eigen {
                    eigenvalues: b.diagonal(),
                    eigenvectors: *v,
                });
            }
        }
        *self = Self::default();
        None
    }
}
