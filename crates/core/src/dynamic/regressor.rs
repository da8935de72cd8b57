//! The body regressors and the momentum of a [`DynArm`], sized at run time: what identification
//! over logs needs per sample ([`Chain::regressors`]: `p = M q' = Y_p theta` and
//! `H = G - C^T q' = Y_H theta`, linear in each body's ten inertial parameters).

use crate::error::Error;
use crate::model::{Chain, RobotModel, Scara, BODY_PARAMETERS};
use crate::Vector;

use super::{check_len, vector, with_arm, DynArm};

impl DynArm {
    /// The rigid bodies' regressors at `(q, q')` into rows of `stride` entries, joint by joint:
    /// `yp[j * stride + 10 b + k]` is body `b`'s parameter `k` in joint `j`'s momentum
    /// `p = M q'`, `yh` the same in `H = G - C^T q'` ([`Chain::regressors`]). Entries past
    /// `10 dof` in a row are left as they are. A chain only: the SCARA's model is lumped.
    pub fn body_regressors(
        &self,
        q: &[f64],
        qd: &[f64],
        stride: usize,
        yp: &mut [f64],
        yh: &mut [f64],
    ) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            if stride < BODY_PARAMETERS * N {
                return Err(Error::DimensionMismatch {
                    name: "stride",
                    expected: BODY_PARAMETERS * N,
                    got: stride,
                });
            }
            check_len("Y_p", yp, N * stride)?;
            check_len("Y_H", yh, N * stride)?;
            Bodies::regressors(model, &q, &qd, Rows { stride, yp, yh })
        })
    }

    /// The generalized momentum `F = M(q) q'` of eq. (2) into `out`.
    pub fn momentum(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            check_len("F", out, N)?;
            out.copy_from_slice(RobotModel::momentum(model, &q, &qd).as_slice());
            Ok(())
        })
    }
}

/// Rows of `stride` entries, joint by joint, for `Y_p` and `Y_H`.
struct Rows<'a> {
    stride: usize,
    yp: &'a mut [f64],
    yh: &'a mut [f64],
}

/// A model whose rigid bodies have regressors (a chain's; the SCARA's parameters are lumped).
trait Bodies<const N: usize> {
    fn regressors(&self, _q: &Vector<N>, _qd: &Vector<N>, _rows: Rows<'_>) -> Result<(), Error> {
        Err(Error::UnknownName {
            name: "arm",
            expected: "a serial chain for body regressors (the SCARA's model is lumped; open \
                       models/scara.urdf)",
        })
    }
}

impl Bodies<2> for Scara {}

impl<const N: usize> Bodies<N> for Chain<N> {
    fn regressors(&self, q: &Vector<N>, qd: &Vector<N>, rows: Rows<'_>) -> Result<(), Error> {
        let y = Chain::regressors(self, q, qd, None);
        let Rows { stride, yp, yh } = rows;
        for j in 0..N {
            for b in 0..N {
                for k in 0..BODY_PARAMETERS {
                    yp[j * stride + b * BODY_PARAMETERS + k] = y.momentum[b][k][j];
                    yh[j * stride + b * BODY_PARAMETERS + k] = y.bias[b][k][j];
                }
            }
        }
        Ok(())
    }
}
