//! What the URDF crate's tests share.

use nalgebra::{DMatrix, DVector};
use usde_core::dynamic::DynArm;

/// The largest |a - b| (NaN is infinitely far: `f64::max` would skip it).
#[allow(dead_code)]
pub fn far(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| {
        let d = (x - y).abs();
        if d.is_nan() {
            f64::INFINITY
        } else {
            m.max(d)
        }
    })
}

/// `q''` of the rigid-body plant under `tau`: `M^-1 (tau - C q' - G)`.
#[allow(dead_code)]
pub fn acceleration(
    arm: &DynArm,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    tau: &DVector<f64>,
) -> DVector<f64> {
    let n = arm.dof();
    let (mut m, mut c, mut g, mut inv) = (
        vec![0.0; n * n],
        vec![0.0; n * n],
        vec![0.0; n],
        vec![0.0; n],
    );
    arm.dynamics(
        q.as_slice(),
        qd.as_slice(),
        &vec![0.0; n],
        &mut m,
        &mut c,
        &mut g,
        &mut inv,
    )
    .unwrap();
    let m = DMatrix::from_row_slice(n, n, &m);
    let bias = DVector::from_column_slice(&inv); // C q' + G at q'' = 0
    m.cholesky().unwrap().solve(&(tau - bias))
}
