//! An arm's dynamic parameters identified from logs of `t`, `q`, `q'`, `tau`: no acceleration, no
//! `M^-1` (the paper's future work, Remark 5).
//!
//! With `p = M(q) q' + I_a q'` (rotor inertia `I_a` per joint) and the paper's
//! `H = G - C^T q'`, the equation of motion is `p' + H + tau_fr(q') = tau` (no external
//! torque in the log), with friction `tau_fr = f_v q' + f_c tanh(q' / v_c)` per joint. Over one
//! interval `[t_{n-1}, t_n]` of length `h`, the torque held,
//!
//! `(p[n] - p[n-1]) / h + avg(H + tau_fr) = tau[n-1]`   (exact but for `avg`, taken by the
//! trapezoid `(H[n] + H[n-1]) / 2`, to `O(h^2)`),
//!
//! and both `p = Y_p theta` and `H + tau_fr = Y_H theta` are linear in
//! `theta = (pi, I_a, f_v, f_c)` (`pi` the ten standard parameters of each body,
//! [`usde_core::model::Regressors`]). Each side is filtered by the USDE's own low-pass (6),
//! sampled exactly on the measured interval, `x[n] = a x[n-1] + (1 - a) u[n]` with
//! `a = exp(-h / k)`, as the sampled USDE filters `F` and `tau` (exact discretization of (6)): the filtered
//! equation `X theta = y` holds row by row, for a jittering `dt`, from the first row on (both
//! sides start at zero), and `k` attenuates the noise of `(p[n] - p[n-1]) / h` (Remark 2).
//!
//! The least squares `min |X theta - y|^2` is solved in these steps:
//! 1. the normal equations, columns scaled to unit norm, and their eigen-decomposition: the
//!    directions with a singular value above [`RANK_TOLERANCE`] times the largest are what the
//!    data determine (their number is the rank; the ratio of the extreme kept singular values
//!    is the condition number); the others are held at the nominal (URDF) values, so the
//!    unconstrained estimate is the nominal moved only along determined directions;
//! 2. the base parameters, by a column-pivoted QR (rank-revealing) of the same factor: a set of
//!    standard parameters that are determined, and the combinations of the others they absorb;
//! 3. a physically consistent estimate: each body's pseudo-inertia
//!    `J = [[tr(I)/2 1 - I, m c], [m c^T, m]]` in the log-Cholesky parametrization
//!    `J = U U^T` (Rucker and Wensing, 2022), rotor inertia and friction as squares, fitted by
//!    Levenberg-Marquardt (crate `levenberg-marquardt`) to the same least squares plus a pull
//!    toward the nominal at the rank threshold's scale, from the unconstrained estimate where it
//!    is consistent, else from the nominal. Every body of the result has a positive definite
//!    pseudo-inertia (a mass, and an inertia that obeys the triangle inequality).

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn, Matrix3, Matrix4, SymmetricEigen};
use usde_core::dynamic::DynArm;
use usde_core::model::{Link, BODY_PARAMETERS};
use usde_urdf::UrdfArm;

use crate::log::Log;

mod consistent;
mod predict;
mod report;

pub use consistent::pseudo_inertia;
use consistent::{fit_words, log_cholesky_of, nearest_definite, Consistent, PRIOR};
pub use predict::{predict, Prediction};
pub use report::{study, Absorbed, Base, Mass, Parameter, Report, Study, Validation};

/// Singular values below this fraction of the largest are not determined by the data.
pub const RANK_TOLERANCE: f64 = 1e-6;

/// The names of a body's ten standard parameters, in order.
pub const BODY_PARAMETER_NAMES: [&str; BODY_PARAMETERS] = [
    "m", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz",
];

/// Why an identification failed.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifyError(pub String);

impl std::fmt::Display for IdentifyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for IdentifyError {}

fn fail<T>(m: impl Into<String>) -> Result<T, IdentifyError> {
    Err(IdentifyError(m.into()))
}

/// The default filter constant \[s\]. Both sides of the regression are filtered alike, so `k`
/// adds no bias; a larger one attenuates the noise that quantized encoders and a noisy velocity
/// put into the regressor itself (errors in variables, which a least squares turns into bias),
/// until the excitation's own content is filtered out. Measured on the MuJoCo test (a 0.1 to
/// 0.5 Hz Fourier series, 2^17-count encoders): the worst error of the base parameters that
/// carry 1 % of the torque or more is 13 % at k = 0.02 s, 4.6 % at 0.05, 3.5 % at 0.1, 2.3 %
/// at 0.2 and 2.9 % at 0.5.
pub const DEFAULT_K: f64 = 0.2;

/// What is identified, and how the log is filtered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// The filter constant `k` of (6) \[s\]; 0 for no filter.
    pub k: f64,
    /// Identify each joint's rotor inertia.
    pub armature: bool,
    /// Identify each joint's viscous and Coulomb friction.
    pub friction: bool,
    /// The velocity `v_c` of the Coulomb term `f_c tanh(q' / v_c)` [rad/s or m/s].
    pub coulomb_velocity: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            k: DEFAULT_K,
            armature: true,
            friction: true,
            coulomb_velocity: usde_core::model::COULOMB_VELOCITY,
        }
    }
}

impl Options {
    fn check(&self) -> Result<(), IdentifyError> {
        if !(self.k.is_finite() && self.k >= 0.0) {
            return fail(format!(
                "k = {}: the filter constant must be finite and not negative [s]",
                self.k
            ));
        }
        if self.k > MAX_K {
            return fail(format!(
                "k = {:e} s: the filter constant is at most {MAX_K} s (a filter that long passes \
                 nothing of a log; a few sampling intervals to a second is the range)",
                self.k
            ));
        }
        if !(self.coulomb_velocity.is_finite() && self.coulomb_velocity > 0.0) {
            return fail(format!(
                "coulomb velocity = {}: must be positive [rad/s]",
                self.coulomb_velocity
            ));
        }
        Ok(())
    }
}

/// The longest filter constant `k` \[s\] identification takes.
pub const MAX_K: f64 = 60.0;

/// The speed below which a joint is taken as at rest \[rad/s or m/s\]: a log in which every
/// joint stays below it all along shows only gravity's moments, and a bias in its torque would
/// be fitted as mass; [`identify`] refuses it.
pub const AT_REST: f64 = 1e-3;

/// An arm's dynamic model: its bodies, and per joint a rotor inertia and friction.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// The moving bodies, root to tip.
    pub links: Vec<Link>,
    /// Rotor inertia reflected to each joint [kg m^2 or kg].
    pub armature: Vec<f64>,
    /// Viscous friction `f_v` [N m s/rad or N s/m].
    pub viscous: Vec<f64>,
    /// Coulomb friction `f_c` [N m or N].
    pub coulomb: Vec<f64>,
}

impl Model {
    /// The URDF's model: its inertials, `<dynamics damping friction>` and rotor inertia.
    pub fn nominal(arm: &UrdfArm) -> Self {
        Self {
            links: arm.links.clone(),
            armature: arm.rotor_inertia.clone(),
            viscous: arm.damping.clone(),
            coulomb: arm.friction.clone(),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// `theta`: every body's ten parameters, then the rotor inertias, viscous and Coulomb
    /// friction (13 per joint).
    pub fn theta(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.links.iter().flat_map(|l| l.parameters()).collect();
        t.extend(&self.armature);
        t.extend(&self.viscous);
        t.extend(&self.coulomb);
        t
    }

    /// The model with parameters `theta` (as [`Model::theta`] orders them).
    pub fn with_theta(&self, theta: &[f64]) -> Self {
        let n = self.dof();
        let links = self
            .links
            .iter()
            .enumerate()
            .map(|(b, l)| {
                let p: [f64; BODY_PARAMETERS] =
                    core::array::from_fn(|j| theta[b * BODY_PARAMETERS + j]);
                l.with_parameters(&p)
            })
            .collect();
        let at = |k: usize| theta[(10 + k) * n..(11 + k) * n].to_vec();
        Self {
            links,
            armature: at(0),
            viscous: at(1),
            coulomb: at(2),
        }
    }

    /// Each parameter's name: `link.m`, ..., `joint.armature`, `joint.viscous`,
    /// `joint.coulomb`, with the body named by its link and the joint by its name.
    pub fn names(bodies: &[String], joints: &[String]) -> Vec<String> {
        let mut out: Vec<String> = bodies
            .iter()
            .flat_map(|b| BODY_PARAMETER_NAMES.iter().map(move |p| format!("{b}.{p}")))
            .collect();
        for what in ["armature", "viscous", "coulomb"] {
            out.extend(joints.iter().map(|j| format!("{j}.{what}")));
        }
        out
    }
}

/// One base parameter: a determined standard parameter with the combination of the others it
/// absorbs, `value = theta_lead + sum coefficient theta_other`.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseParameter {
    /// The standard parameter that leads it (its index in `theta`).
    pub lead: usize,
    /// The other parameters it absorbs, with their coefficients.
    pub absorbed: Vec<(usize, f64)>,
    /// Its least-squares value.
    pub value: f64,
    /// Its standard error.
    pub std_error: f64,
    /// The RMS torque per unit of it over the regression rows (its column's RMS) [N m per unit]:
    /// `|value| x sensitivity` is how much of the torque it carries.
    pub sensitivity: f64,
}

/// What an identification found.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The model it started from.
    pub nominal: Model,
    /// The unconstrained least squares (the nominal moved along determined directions).
    pub least_squares: Model,
    /// The physically consistent estimate.
    pub identified: Model,
    /// Which parameters were estimated (the others are held at the nominal).
    pub free: Vec<bool>,
    /// The standard error of each parameter of the least squares (0 where held).
    pub std_error: Vec<f64>,
    /// How far each parameter lies in the determined subspace (1: the data fix it alone, 0: held
    /// at the nominal).
    pub determined: Vec<f64>,
    /// The number of determined directions.
    pub rank: usize,
    /// The condition number of the column-scaled regressor on them.
    pub condition: f64,
    /// The base parameters.
    pub base: Vec<BaseParameter>,
    /// Regression rows (samples times joints).
    pub rows: usize,
    /// The fit's residual RMS [N m], over all rows.
    pub residual_rms: f64,
    /// The RMS of the (filtered) torque over all rows [N m].
    pub torque_rms: f64,
    /// How the consistent fit ended (the solver's own words) and its iterations.
    pub consistent_fit: String,
    /// Whether the consistent fit converged (or was not needed); when not, the front ends say
    /// so beside the figures.
    pub fit_converged: bool,
}

/// The parameters per joint beyond the bodies'.
const JOINT_PARAMETERS: usize = 3;

/// The filtered regression rows of one log: calls `row(sample, joint, x, y)` for each row
/// `x theta = y` (`x` has 13 n entries). Samples with a non-finite value or a time that does not
/// increase are skipped as the loop skips them.
// (Samples and joints index several signals at once.)
#[allow(clippy::needless_range_loop)]
fn rows_of(
    arm: &DynArm,
    log: &Log,
    options: &Options,
    mut row: impl FnMut(usize, usize, &[f64], f64),
) {
    let joints = arm.dof();
    let p = (BODY_PARAMETERS + JOINT_PARAMETERS) * joints;
    let qd_all = log.velocities();
    let (mut q, mut qd) = (vec![0.0; joints], vec![0.0; joints]);
    // Y_p and Y_H of the last used sample, and the filtered rows, joint-major (joints x p).
    let mut last: Option<(usize, Vec<f64>, Vec<f64>)> = None;
    let (mut xf, mut yf) = (vec![0.0; joints * p], vec![0.0; joints]);
    let (mut yp, mut yh) = (vec![0.0; joints * p], vec![0.0; joints * p]);
    for n in 0..log.len() {
        for j in 0..joints {
            (q[j], qd[j]) = (log.q[j][n], qd_all[j][n]);
        }
        let tau_ok = (0..joints).all(|j| log.tau[j][n].is_finite());
        if !(q.iter().chain(qd.iter()).all(|x| x.is_finite()) && tau_ok && log.t[n].is_finite()) {
            continue;
        }
        if let Some((prev, ..)) = &last {
            if log.t[n] <= log.t[*prev] {
                continue;
            }
        }
        arm.body_regressors(&q, &qd, p, &mut yp, &mut yh)
            .expect("a chain of the log's joint count");
        for j in 0..joints {
            let (rp, rh) = (&mut yp[j * p..(j + 1) * p], &mut yh[j * p..(j + 1) * p]);
            let base = BODY_PARAMETERS * joints;
            for i in 0..joints {
                let on = if i == j { 1.0 } else { 0.0 };
                rp[base + i] = on * qd[j];
                rh[base + i] = 0.0;
                rp[base + joints + i] = 0.0;
                rh[base + joints + i] = on * qd[j];
                rp[base + 2 * joints + i] = 0.0;
                rh[base + 2 * joints + i] = on * (qd[j] / options.coulomb_velocity).tanh();
            }
        }
        if let Some((prev, lp, lh)) = &last {
            let h = log.t[n] - log.t[*prev];
            let a = if options.k > 0.0 {
                (-h / options.k).exp()
            } else {
                0.0
            };
            for j in 0..joints {
                let range = j * p..(j + 1) * p;
                for c in range.clone() {
                    let u = (yp[c] - lp[c]) / h + 0.5 * (yh[c] + lh[c]);
                    xf[c] = a * xf[c] + (1.0 - a) * u;
                }
                yf[j] = a * yf[j] + (1.0 - a) * log.tau[j][*prev];
                row(n, j, &xf[range], yf[j]);
            }
        }
        // This sample's regressors become the last ones; their old buffers are overwritten next.
        match &mut last {
            Some((prev, lp, lh)) => {
                *prev = n;
                std::mem::swap(lp, &mut yp);
                std::mem::swap(lh, &mut yh);
            }
            None => last = Some((n, yp.clone(), yh.clone())),
        }
    }
}

/// The normal equations of the logs' rows: `A = X^T X`, `b = X^T y`, `y^T y`, rows.
struct Normal {
    a: DMatrix<f64>,
    b: DVector<f64>,
    yy: f64,
    rows: usize,
}

fn normal_equations(arm: &DynArm, logs: &[&Log], options: &Options) -> Normal {
    let p = (BODY_PARAMETERS + JOINT_PARAMETERS) * arm.dof();
    const CHUNK: usize = 1024;
    let mut out = Normal {
        a: DMatrix::zeros(p, p),
        b: DVector::zeros(p),
        yy: 0.0,
        rows: 0,
    };
    let mut x = DMatrix::<f64>::zeros(CHUNK, p);
    let mut y = DVector::<f64>::zeros(CHUNK);
    let mut filled = 0;
    let flush = |x: &DMatrix<f64>, y: &DVector<f64>, filled: usize, out: &mut Normal| {
        let (xs, ys) = (x.rows(0, filled), y.rows(0, filled));
        out.a += xs.tr_mul(&xs);
        out.b += xs.tr_mul(&ys);
        out.yy += ys.norm_squared();
        out.rows += filled;
    };
    for log in logs {
        rows_of(arm, log, options, |_, _, xr, yr| {
            for (c, v) in xr.iter().enumerate() {
                x[(filled, c)] = *v;
            }
            y[filled] = yr;
            filled += 1;
            if filled == CHUNK {
                flush(&x, &y, filled, &mut out);
                filled = 0;
            }
        });
    }
    flush(&x, &y, filled, &mut out);
    out
}

/// Identifies `arm`'s model from `logs` (each with the arm's joints), from its nominal model.
pub fn identify(
    arm: &UrdfArm,
    gravity: nalgebra::Vector3<f64>,
    logs: &[&Log],
    options: &Options,
) -> Result<Identification, IdentifyError> {
    options.check()?;
    let n = arm.dof();
    for log in logs {
        if log.q.len() != n {
            return fail(format!("a log has {} joints, the arm {n}", log.q.len()));
        }
    }
    let fastest = logs
        .iter()
        .flat_map(|log| log.velocities())
        .flatten()
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if fastest < AT_REST {
        return fail(format!(
            "the arm does not move in the logs (no joint reaches {AT_REST} rad/s; the fastest \
             {fastest:.1e}): at rest only gravity's moments show and a bias in the torque would \
             be fitted as mass; identify needs a motion that excites every joint \
             (docs/identify.md)"
        ));
    }
    let bodies =
        bodies(&arm.links, gravity).map_err(|e| IdentifyError(format!("{}: {e}", arm.name)))?;
    let normal = normal_equations(&bodies, logs, options);
    if !(normal.yy.is_finite()
        && normal
            .a
            .iter()
            .chain(normal.b.iter())
            .all(|v| v.is_finite()))
    {
        let largest = logs
            .iter()
            .flat_map(|log| log.tau.iter().flatten())
            .filter(|v| v.is_finite())
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        return fail(format!(
            "the fit's sums of squares overflow: the torque reaches {largest:.3e} N m (or the \
             velocities are as large); a wrong `tau_scale`?"
        ));
    }
    let nominal = Model::nominal(arm);
    solve(nominal, normal, options)
}

fn solve(
    nominal: Model,
    normal: Normal,
    options: &Options,
) -> Result<Identification, IdentifyError> {
    let n = nominal.dof();
    let total = (BODY_PARAMETERS + JOINT_PARAMETERS) * n;
    let bodies = BODY_PARAMETERS * n;
    let free: Vec<bool> = (0..total)
        .map(|c| {
            c < bodies
                || (c < bodies + n && options.armature)
                || (c >= bodies + n && options.friction)
        })
        .collect();
    let fi: Vec<usize> = (0..total).filter(|&c| free[c]).collect();
    let nf = fi.len();
    if normal.rows <= nf {
        return fail(format!(
            "{} regression rows for {nf} parameters: the logs are too short",
            normal.rows
        ));
    }
    let theta_nom = DVector::from_vec(nominal.theta());
    // Free block; the held parameters' torque moved to the right-hand side.
    let a = DMatrix::from_fn(nf, nf, |r, c| normal.a[(fi[r], fi[c])]);
    let mut b = DVector::from_fn(nf, |r, _| normal.b[fi[r]]);
    for (r, &cr) in fi.iter().enumerate() {
        for c in (0..total).filter(|c| !free[*c]) {
            b[r] -= normal.a[(cr, c)] * theta_nom[c];
        }
    }
    // Column scaling: unit norms (columns that are zero in every row keep 1).
    let norms: Vec<f64> = (0..nf).map(|c| a[(c, c)].sqrt()).collect();
    let typical = {
        let mut v: Vec<f64> = norms.iter().copied().filter(|x| *x > 0.0).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(1.0)
    };
    let d: Vec<f64> = norms
        .iter()
        .map(|&x| if x > 1e-12 * typical { x } else { typical })
        .collect();
    let a_s = DMatrix::from_fn(nf, nf, |r, c| a[(r, c)] / (d[r] * d[c]));
    let b_s = DVector::from_fn(nf, |r, _| b[r] / d[r]);
    let eig = SymmetricEigen::new(a_s.clone());
    let lmax = eig.eigenvalues.max();
    if !(lmax.is_finite() && lmax > 0.0) {
        return fail("the logs do not excite the arm: every regressor column is zero (no motion?)");
    }
    let kept: Vec<usize> = (0..nf)
        .filter(|&i| eig.eigenvalues[i] > RANK_TOLERANCE * RANK_TOLERANCE * lmax)
        .collect();
    let rank = kept.len();
    let lmin = kept
        .iter()
        .map(|&i| eig.eigenvalues[i])
        .fold(f64::INFINITY, f64::min);
    let condition = (lmax / lmin).sqrt();
    let v_r = DMatrix::from_fn(nf, rank, |r, c| eig.eigenvectors[(r, kept[c])]);
    let lam: Vec<f64> = kept.iter().map(|&i| eig.eigenvalues[i]).collect();
    // Unconstrained: z = z_nom + V_r Lambda^-1 V_r^T (b - A z_nom), in scaled units.
    let z_nom = DVector::from_fn(nf, |r, _| theta_nom[fi[r]] * d[r]);
    let g = v_r.tr_mul(&(&b_s - &a_s * &z_nom));
    let step = &v_r * DVector::from_fn(rank, |i, _| g[i] / lam[i]);
    let z_ls = &z_nom + step;
    let mut theta_ls = theta_nom.clone();
    for (r, &c) in fi.iter().enumerate() {
        theta_ls[c] = z_ls[r] / d[r];
    }
    // Residual and standard errors (rows are filtered, hence correlated: the errors are a
    // lower bound).
    let rss = {
        let t = DVector::from_fn(total, |c, _| theta_ls[c]);
        (normal.yy - 2.0 * t.dot(&normal.b) + t.dot(&(&normal.a * &t))).max(0.0)
    };
    let dof_resid = (normal.rows - rank) as f64;
    let sigma2 = rss / dof_resid;
    let mut std_error = vec![0.0; total];
    let mut determined = vec![0.0; total];
    for (r, &c) in fi.iter().enumerate() {
        let var: f64 = (0..rank).map(|i| v_r[(r, i)].powi(2) / lam[i]).sum();
        std_error[c] = (sigma2 * var).sqrt() / d[r];
        determined[c] = (0..rank).map(|i| v_r[(r, i)].powi(2)).sum();
    }
    // Base parameters: a rank-revealing QR of Lambda^1/2 V_r^T (the same column relations as
    // the scaled regressor).
    let factor = DMatrix::from_fn(rank, nf, |i, c| lam[i].sqrt() * v_r[(c, i)]);
    let qr = factor.clone().col_piv_qr();
    // The scaled columns in pivot order: factor P = Q R.
    let order = {
        let mut row = DMatrix::from_fn(1, nf, |_, c| c as f64);
        qr.p().permute_columns(&mut row);
        row.iter().map(|x| *x as usize).collect::<Vec<_>>()
    };
    let r_full = qr.r();
    let r11 = r_full.view((0, 0), (rank, rank)).into_owned();
    let r12 = r_full.view((0, rank), (rank, nf - rank)).into_owned();
    let beta = r11
        .clone()
        .solve_upper_triangular(&r12)
        .unwrap_or_else(|| DMatrix::zeros(rank, nf - rank));
    let r11_inv = r11
        .clone()
        .solve_upper_triangular(&DMatrix::identity(rank, rank))
        .unwrap_or_else(|| DMatrix::zeros(rank, rank));
    let cov = &r11_inv * r11_inv.transpose();
    let base = (0..rank)
        .map(|i| {
            let lead = order[i];
            let absorbed: Vec<(usize, f64)> = (0..nf - rank)
                .filter(|&k| beta[(i, k)].abs() > 1e-9)
                .map(|k| {
                    let other = order[rank + k];
                    // In unscaled units: z_lead + beta z_other = d_lead (theta_lead + beta
                    // d_other / d_lead theta_other).
                    (fi[other], beta[(i, k)] * d[other] / d[lead])
                })
                .collect();
            let value =
                theta_ls[fi[lead]] + absorbed.iter().map(|&(c, w)| w * theta_ls[c]).sum::<f64>();
            BaseParameter {
                lead: fi[lead],
                absorbed,
                value,
                std_error: (sigma2 * cov[(i, i)]).sqrt() / d[lead],
                sensitivity: norms[lead] / (normal.rows as f64).sqrt(),
            }
        })
        .collect();
    // The consistent fit.
    let gamma = PRIOR * lmax;
    let data = DMatrix::from_fn(rank, nf, |i, c| lam[i].sqrt() * v_r[(c, i)] * d[c]);
    let prior = DVector::from_fn(nf, |r, _| gamma.sqrt() * d[r]);
    let joint_free: Vec<usize> = fi.iter().copied().filter(|&c| c >= bodies).collect();
    let mut x0 = Vec::with_capacity(10 * n + joint_free.len());
    for bdy in 0..n {
        let body = |t: &DVector<f64>| pseudo_inertia(&t.as_slice()[bdy * 10..bdy * 10 + 10]);
        // From the unconstrained estimate where it is physical, else from the nominal, else from
        // the nearest physical body to the nominal (a CAD inertia that breaks the triangle
        // inequality, a massless link).
        let start = log_cholesky_of(&body(&theta_ls))
            .or_else(|| log_cholesky_of(&body(&theta_nom)))
            .or_else(|| log_cholesky_of(&nearest_definite(&body(&theta_nom))))
            .ok_or_else(|| {
                IdentifyError(format!("body {bdy}: its nominal inertial is not finite"))
            })?;
        x0.extend(start);
    }
    for &c in &joint_free {
        x0.push(theta_ls[c].max(theta_nom[c]).max(0.0).sqrt().max(1e-6));
    }
    let problem = Consistent {
        x: DVector::from_vec(x0),
        data,
        prior,
        theta_ls: theta_ls.clone(),
        theta_nom: theta_nom.clone(),
        free: fi.clone(),
        bodies: n,
        total,
    };
    let physical = (0..n).all(|bdy| {
        let j = pseudo_inertia(&theta_ls.as_slice()[bdy * 10..bdy * 10 + 10]);
        j.symmetric_eigen().eigenvalues.min() >= 0.0
    }) && joint_free.iter().all(|&c| theta_ls[c] >= 0.0);
    let (theta, fit, fit_converged) = if physical {
        (
            theta_ls.clone(),
            "not needed: the least squares is physical".to_string(),
            true,
        )
    } else {
        // (A body whose best fit lies on the boundary, a flat one, has its optimum at infinity
        // in log-Cholesky coordinates: the relative tolerance stops the fit there.)
        let (problem, report) = LevenbergMarquardt::new()
            .with_ftol(1e-10)
            .with_patience(50)
            .minimize(problem);
        let (words, converged) = fit_words(&report.termination, report.number_of_evaluations);
        (problem.theta(&problem.x), words, converged)
    };
    if !theta.iter().all(|v| v.is_finite()) {
        return fail(format!(
            "the consistent fit failed ({fit}); the unconstrained estimate is not physical"
        ));
    }
    Ok(Identification {
        least_squares: nominal.with_theta(theta_ls.as_slice()),
        identified: nominal.with_theta(theta.as_slice()),
        nominal,
        free,
        std_error,
        determined,
        rank,
        condition,
        base,
        rows: normal.rows,
        residual_rms: (rss / normal.rows as f64).sqrt(),
        torque_rms: (normal.yy / normal.rows as f64).sqrt(),
        consistent_fit: fit,
        fit_converged,
    })
}

/// The rigid bodies `links` (no rotor inertia, no friction: the identification keeps them apart)
/// as an arm sized at run time, whose body regressors and momentum the fit reads.
fn bodies(links: &[Link], gravity: nalgebra::Vector3<f64>) -> Result<DynArm, IdentifyError> {
    DynArm::chain(links, gravity.into()).map_err(|e| IdentifyError(e.to_string()))
}

#[cfg(test)]
mod tests {
    use levenberg_marquardt::TerminationReason as End;

    #[test]
    fn how_the_fit_ended_says_what_it_means_for_the_model() {
        let (patience, converged) = super::fit_words(&End::LostPatience, 4600);
        assert!(!converged);
        assert!(
            patience.contains("budget of 4600 evaluations before converging")
                && patience.contains("validation errors")
                && !patience.contains("LostPatience"),
            "{patience}"
        );
        let done = End::Converged {
            ftol: true,
            xtol: false,
        };
        let (words, converged) = super::fit_words(&done, 12);
        assert!(converged && words.starts_with("converged after 12 evaluations"));
    }
}
