//! A point's Jacobian and the tool wrench of a [`DynArm`], sized at run time
//! ([`Chain::point_jacobian`], [`Wrench::of`]): what the bindings and the offline tools call
//! per sample, without allocating.

use crate::error::Error;
use crate::model::{Chain, PointJacobian, Scara};
use crate::wrench::{Damping, Frame, Wrench};
use crate::Vector;

use super::{check_len, vector, with_arm, DynArm};

/// Where a wrench is asked: a body (0-based, root to tip), a point in its frame \[m\], and the
/// axes a wrench "in the link's frame" is given in (a link held to the body with its own
/// rotation, UR's `tool0`: its axes in the body's frame, row-major; the identity for the body's
/// own link).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The body, 0-based from the root.
    pub body: usize,
    /// The point in the body's frame \[m\].
    pub offset: [f64; 3],
    /// The link's axes in the body's frame (row-major rotation matrix).
    pub axes: [f64; 9],
}

impl Point {
    /// The point `offset` on the body's own link.
    pub fn on_body(body: usize, offset: [f64; 3]) -> Self {
        Self {
            body,
            offset,
            axes: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        }
    }
}

impl DynArm {
    /// The Jacobian of `at` at `q` into `j`, row-major (6 rows: linear then angular velocity in
    /// the root frame; `dof` columns).
    pub fn point_jacobian(&self, q: &[f64], at: &Point, j: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let q = vector::<N>("q", q)?;
            check_len("J", j, 6 * N)?;
            let jac = Points::<N>::jacobian(model, &q, at)?;
            for r in 0..6 {
                for c in 0..N {
                    j[r * N + c] = jac.j[(r, c)];
                }
            }
            Ok(())
        })
    }

    /// The wrench at `at` whose joint torque is `tau_ext` ([`Wrench::of`]), in `frame`, less
    /// `tare` (force then torque).
    pub fn wrench(
        &self,
        q: &[f64],
        at: &Point,
        tau_ext: &[f64],
        damping: &Damping,
        frame: Frame,
        tare: &[f64; 6],
    ) -> Result<Wrench, Error> {
        with_arm!(self, model, N => {
            let (q, tau) = (vector::<N>("q", q)?, vector::<N>("tau_ext", tau_ext)?);
            if !damping.lambda.is_finite() {
                return Err(Error::NotFinite { name: "lambda" });
            }
            if damping.lambda < 0.0 {
                return Err(Error::NonPositive { name: "lambda", value: damping.lambda });
            }
            if !(damping.epsilon > 0.0 && damping.epsilon.is_finite()) {
                return Err(Error::NonPositive { name: "epsilon", value: damping.epsilon });
            }
            let jac = Points::<N>::jacobian(model, &q, at)?;
            let tare = nalgebra::Vector6::from_column_slice(tare);
            Wrench::of(&jac, &tau, damping, frame, &tare).ok_or(Error::NotFinite { name: "tau_ext" })
        })
    }
}

/// A model whose bodies have a geometry (a chain's; the paper's SCARA model has none).
trait Points<const N: usize> {
    fn jacobian(&self, _q: &Vector<N>, _at: &Point) -> Result<PointJacobian<N>, Error> {
        Err(Error::UnknownName {
            name: "arm",
            expected: "a serial chain for a point's Jacobian (the paper's SCARA model has no \
                       geometry; open models/scara.urdf)",
        })
    }
}

impl Points<2> for Scara {}

impl<const N: usize> Points<N> for Chain<N> {
    fn jacobian(&self, q: &Vector<N>, at: &Point) -> Result<PointJacobian<N>, Error> {
        if at.body >= N {
            return Err(Error::DimensionMismatch {
                name: "body",
                expected: N,
                got: at.body,
            });
        }
        if !at.offset.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "offset" });
        }
        if !at.axes.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "axes" });
        }
        let offset = nalgebra::Vector3::from(at.offset);
        let mut jac = self.point_jacobian(q, at.body, &offset);
        jac.rotation *= nalgebra::Matrix3::from_row_slice(&at.axes);
        Ok(jac)
    }
}
