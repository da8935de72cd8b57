//! The identified (or any) model's torque along a log, through the same filter as the
//! regression: what the validation compares with the measured torque.

use super::*;

/// The measured and the model's torque along a log, filtered alike (the regression's two
/// sides): `measured[j][i]`, `predicted[j][i]` at `t[i]`, computed from the model's own
/// dynamics (`M q'`, `H = G - C^T q'`, rotor inertia, friction), not from the regressor.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The times of the rows \[s\].
    pub t: Vec<f64>,
    /// The filtered applied torque.
    pub measured: Vec<Vec<f64>>,
    /// The filtered torque of the model.
    pub predicted: Vec<Vec<f64>>,
}

impl Prediction {
    /// The RMS of `predicted - measured` per joint.
    pub fn rms(&self) -> Vec<f64> {
        self.measured
            .iter()
            .zip(&self.predicted)
            .map(|(m, p)| {
                let s: f64 = m.iter().zip(p).map(|(a, b)| (a - b).powi(2)).sum();
                (s / m.len().max(1) as f64).sqrt()
            })
            .collect()
    }
}

/// [`Prediction`] of `model` along `log`.
pub fn predict(
    model: &Model,
    gravity: nalgebra::Vector3<f64>,
    log: &Log,
    options: &Options,
) -> Result<Prediction, IdentifyError> {
    options.check()?;
    let n = model.dof();
    if log.q.len() != n {
        return fail(format!("the log has {} joints, the model {n}", log.q.len()));
    }
    Ok(predict_terms(
        &bodies(&model.links, gravity)?,
        model,
        log,
        options,
    ))
}

#[allow(clippy::needless_range_loop)]
fn predict_terms(arm: &DynArm, model: &Model, log: &Log, options: &Options) -> Prediction {
    let n_joints = arm.dof();
    let qd_all = log.velocities();
    let mut out = Prediction {
        t: Vec::new(),
        measured: vec![Vec::new(); n_joints],
        predicted: vec![Vec::new(); n_joints],
    };
    let (mut q, mut qd) = (vec![0.0; n_joints], vec![0.0; n_joints]);
    let (mut p, mut h) = (vec![0.0; n_joints], vec![0.0; n_joints]);
    let mut last: Option<(usize, Vec<f64>, Vec<f64>)> = None;
    let (mut mf, mut pf) = (vec![0.0; n_joints], vec![0.0; n_joints]);
    for n in 0..log.len() {
        for j in 0..n_joints {
            (q[j], qd[j]) = (log.q[j][n], qd_all[j][n]);
        }
        let finite = q.iter().chain(qd.iter()).all(|x| x.is_finite())
            && (0..n_joints).all(|j| log.tau[j][n].is_finite())
            && log.t[n].is_finite();
        if !finite
            || last
                .as_ref()
                .is_some_and(|(prev, ..)| log.t[n] <= log.t[*prev])
        {
            continue;
        }
        arm.momentum(&q, &qd, &mut p)
            .and_then(|()| arm.h(&q, &qd, &mut h))
            .expect("a chain of the log's joint count");
        for j in 0..n_joints {
            p[j] += model.armature[j] * qd[j];
            h[j] += model.viscous[j] * qd[j]
                + model.coulomb[j] * (qd[j] / options.coulomb_velocity).tanh();
        }
        if let Some((prev, lp, lh)) = &last {
            let dt = log.t[n] - log.t[*prev];
            let a = if options.k > 0.0 {
                (-dt / options.k).exp()
            } else {
                0.0
            };
            out.t.push(log.t[n]);
            for j in 0..n_joints {
                let u = (p[j] - lp[j]) / dt + 0.5 * (h[j] + lh[j]);
                pf[j] = a * pf[j] + (1.0 - a) * u;
                mf[j] = a * mf[j] + (1.0 - a) * log.tau[j][*prev];
                out.measured[j].push(mf[j]);
                out.predicted[j].push(pf[j]);
            }
        }
        match &mut last {
            Some((prev, lp, lh)) => {
                *prev = n;
                std::mem::swap(lp, &mut p);
                std::mem::swap(lh, &mut h);
            }
            None => last = Some((n, p.clone(), h.clone())),
        }
    }
    out
}
