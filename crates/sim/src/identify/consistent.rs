//! The physically consistent fit: each body's parameters through the log-Cholesky factor of
//! its pseudo-inertia (positive definite by construction), fitted by Levenberg-Marquardt to the
//! least squares' normal equations near the unconstrained estimate, with a small prior toward
//! the nominal model on what the data leave undetermined.

use super::*;

/// A body's pseudo-inertia `J` from its ten parameters ([`Link::parameters`]): positive
/// definite for a physical body.
pub fn pseudo_inertia(p: &[f64]) -> Matrix4<f64> {
    let (m, h) = (p[0], [p[1], p[2], p[3]]);
    let i = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let sigma = Matrix3::identity() * (0.5 * i.trace()) - i;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&sigma);
    for k in 0..3 {
        j[(k, 3)] = h[k];
        j[(3, k)] = h[k];
    }
    j[(3, 3)] = m;
    j
}

/// The positive definite matrix nearest to the symmetric `j` with eigenvalues at least
/// `1e-6` times its largest (or than 1e-9 if none is positive).
pub(super) fn nearest_definite(j: &Matrix4<f64>) -> Matrix4<f64> {
    let e = j.symmetric_eigen();
    let floor = (e.eigenvalues.max() * 1e-6).max(1e-9);
    let l = e.eigenvalues.map(|v| v.max(floor));
    e.eigenvectors * Matrix4::from_diagonal(&l) * e.eigenvectors.transpose()
}

/// The ten parameters of a pseudo-inertia.
pub(super) fn parameters_of(j: &Matrix4<f64>) -> [f64; BODY_PARAMETERS] {
    let sigma = j.fixed_view::<3, 3>(0, 0).into_owned();
    let i = Matrix3::identity() * sigma.trace() - sigma;
    [
        j[(3, 3)],
        j[(0, 3)],
        j[(1, 3)],
        j[(2, 3)],
        i[(0, 0)],
        i[(0, 1)],
        i[(1, 1)],
        i[(0, 2)],
        i[(1, 2)],
        i[(2, 2)],
    ]
}

/// The log-Cholesky exponents' bound in the fit.
const LOG_BOUND: f64 = 30.0;

/// The pull toward the nominal in the consistent fit, relative to the largest eigenvalue of the
/// scaled normal equations: directions the data determine with a singular value below
/// `sqrt(PRIOR)` times the largest stay near the nominal.
pub(super) const PRIOR: f64 = 1e-8;

/// The upper-triangular `U` of log-Cholesky parameters `x` (alpha, d1..d3, s12, s23, s13,
/// t1..t3): `U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3],
/// [0, 0, 0, 1]]`.
fn log_cholesky(x: &[f64]) -> Matrix4<f64> {
    // (Bounded, so that a trial step of the fit far out gives a large cost, not an overflow.)
    let exp = |v: f64| v.clamp(-LOG_BOUND, LOG_BOUND).exp();
    let e = exp(x[0]);
    Matrix4::new(
        exp(x[1]),
        x[4],
        x[6],
        x[7],
        0.0,
        exp(x[2]),
        x[5],
        x[8],
        0.0,
        0.0,
        exp(x[3]),
        x[9],
        0.0,
        0.0,
        0.0,
        1.0,
    ) * e
}

/// The log-Cholesky parameters of a positive definite `J` (`J = U U^T`, `U` upper
/// triangular), or `None` if `J` is not positive definite.
pub(super) fn log_cholesky_of(j: &Matrix4<f64>) -> Option<[f64; 10]> {
    // U U^T = J  <=>  (P U P)(P U P)^T = P J P with P the reversal: a lower Cholesky factor.
    let rev = Matrix4::from_fn(|r, c| j[(3 - r, 3 - c)]);
    let l = rev.cholesky()?.l();
    let u = Matrix4::from_fn(|r, c| l[(3 - r, 3 - c)]);
    let e = u[(3, 3)];
    let x = [
        e.ln(),
        (u[(0, 0)] / e).ln(),
        (u[(1, 1)] / e).ln(),
        (u[(2, 2)] / e).ln(),
        u[(0, 1)] / e,
        u[(1, 2)] / e,
        u[(0, 2)] / e,
        u[(0, 3)] / e,
        u[(1, 3)] / e,
        u[(2, 3)] / e,
    ];
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The derivative of a body's ten parameters with respect to its log-Cholesky `x`
/// (`dJ = dU U^T + U dU^T`, mapped linearly to the parameters).
fn log_cholesky_jacobian(x: &[f64]) -> [[f64; BODY_PARAMETERS]; 10] {
    let u = log_cholesky(x);
    let exp = |v: f64| v.clamp(-LOG_BOUND, LOG_BOUND).exp();
    let e = exp(x[0]);
    let mut out = [[0.0; BODY_PARAMETERS]; 10];
    for (k, col) in out.iter_mut().enumerate() {
        let mut du = Matrix4::zeros();
        match k {
            0 => du = u,
            1..=3 => du[(k - 1, k - 1)] = e * exp(x[k]),
            4 => du[(0, 1)] = e,
            5 => du[(1, 2)] = e,
            6 => du[(0, 2)] = e,
            _ => du[(k - 7, 3)] = e,
        }
        let dj = du * u.transpose() + u * du.transpose();
        *col = parameters_of(&dj);
    }
    out
}

/// The consistent fit: `|L^T D (theta(x) - theta_ls)|^2 + gamma |D (theta(x) - theta_nom)|^2`
/// over the free parameters, `theta(x)` the log-Cholesky bodies and squared joint terms.
pub(super) struct Consistent {
    pub(super) x: DVector<f64>,
    /// `L^T D` restricted to the free parameters (rank x free).
    pub(super) data: DMatrix<f64>,
    /// `sqrt(gamma) D` on the free parameters.
    pub(super) prior: DVector<f64>,
    pub(super) theta_ls: DVector<f64>,
    pub(super) theta_nom: DVector<f64>,
    /// The free parameters' indices in `theta`.
    pub(super) free: Vec<usize>,
    pub(super) bodies: usize,
    pub(super) total: usize,
}

impl Consistent {
    /// `theta` (all parameters) of `x`: the held ones at the nominal.
    pub(super) fn theta(&self, x: &DVector<f64>) -> DVector<f64> {
        let mut theta = self.theta_nom.clone();
        for b in 0..self.bodies {
            let p = parameters_of(&{
                let u = log_cholesky(&x.as_slice()[10 * b..10 * b + 10]);
                u * u.transpose()
            });
            for k in 0..BODY_PARAMETERS {
                theta[b * BODY_PARAMETERS + k] = p[k];
            }
        }
        for (i, &c) in self.joint_free().iter().enumerate() {
            let s = x[10 * self.bodies + i];
            theta[c] = s * s;
        }
        theta
    }

    /// The free joint parameters (beyond the bodies), in `x`'s order.
    fn joint_free(&self) -> Vec<usize> {
        self.free
            .iter()
            .copied()
            .filter(|&c| c >= BODY_PARAMETERS * self.bodies)
            .collect()
    }

    /// d theta / dx, every parameter (total x len(x)).
    fn theta_jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(self.total, x.len());
        for b in 0..self.bodies {
            let jb = log_cholesky_jacobian(&x.as_slice()[10 * b..10 * b + 10]);
            for (k, col) in jb.iter().enumerate() {
                for (r, v) in col.iter().enumerate() {
                    j[(b * BODY_PARAMETERS + r, 10 * b + k)] = *v;
                }
            }
        }
        for (i, &c) in self.joint_free().iter().enumerate() {
            let xi = 10 * self.bodies + i;
            j[(c, xi)] = 2.0 * x[xi];
        }
        j
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Consistent {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let theta = self.theta(&self.x);
        let pick = |v: &DVector<f64>| {
            DVector::from_iterator(self.free.len(), self.free.iter().map(|&c| v[c]))
        };
        let (t, ls, nom) = (pick(&theta), pick(&self.theta_ls), pick(&self.theta_nom));
        let data = &self.data * (&t - ls);
        let prior = (t - nom).component_mul(&self.prior);
        let r = DVector::from_iterator(
            data.len() + prior.len(),
            data.iter().chain(prior.iter()).copied(),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let jt = self.theta_jacobian(&self.x);
        let jf = DMatrix::from_fn(self.free.len(), jt.ncols(), |r, c| jt[(self.free[r], c)]);
        let top = &self.data * &jf;
        let mut bottom = jf;
        for r in 0..bottom.nrows() {
            let w = self.prior[r];
            bottom.row_mut(r).scale_mut(w);
        }
        let mut j = DMatrix::zeros(top.nrows() + bottom.nrows(), top.ncols());
        j.rows_mut(0, top.nrows()).copy_from(&top);
        j.rows_mut(top.nrows(), bottom.nrows()).copy_from(&bottom);
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// How the consistent fit (Levenberg-Marquardt) ended after `evaluations`, and what that
/// means for the identified model, in words for the report; and whether it converged.
pub(super) fn fit_words(
    end: &levenberg_marquardt::TerminationReason,
    evaluations: usize,
) -> (String, bool) {
    use levenberg_marquardt::TerminationReason as End;
    let words = match end {
        End::Converged { .. } | End::Orthogonal | End::ResidualsZero => {
            return (
                format!(
                    "converged after {evaluations} evaluations: the model is the physical one \
                     closest to the data"
                ),
                true,
            )
        }
        End::LostPatience => format!(
            "stopped at its budget of {evaluations} evaluations before converging: the model is \
             physical and the best one reached, but a longer fit could still lower its residual \
             (judge it by the validation errors)"
        ),
        other => format!(
            "stopped after {evaluations} evaluations ({other:?}): the model is physical but not \
             proven the closest to the data (judge it by the validation errors)"
        ),
    };
    (words, false)
}
