//! The metrics of a run, per joint: `rmse_e` over the whole run, `max_abs_e_late` over the
//! last half, and `rms_est_err` (estimate minus the true quantity it estimates: `eps` for the
//! USDE, `d` for the MUDE, NDO and GMO; none for PD) over `[1 s, end]`.

use serde::Serialize;
use usde_core::estimator::Quantity;

use crate::trace::Trace;

/// Start of the window of `rms_est_err` \[s\].
pub const ESTIMATION_WINDOW_START: f64 = 1.0;

/// The metrics of one run, per joint.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// RMS of the tracking error `e = q - q_d` over the whole run \[rad\].
    pub rmse_e: Vec<f64>,
    /// Largest `|e|` over the last half of the run \[rad\].
    pub max_abs_e_late: Vec<f64>,
    /// RMS of the estimation error over `[1 s, end]`, or `None` without an estimator [N m].
    pub rms_est_err: Option<Vec<f64>>,
    /// RMS of the estimated quantity itself over the same window, to read `rms_est_err`
    /// relative to it [N m].
    pub rms_truth: Option<Vec<f64>>,
}

fn rms(xs: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for x in xs {
        sum += x * x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

impl Metrics {
    /// The metrics of `trace` for an estimator of kind `quantity`.
    pub fn of(trace: &Trace, quantity: Quantity) -> Self {
        let t_end = trace.t.last().copied().unwrap_or(0.0);
        let late = trace.t.partition_point(|&t| t < t_end / 2.0);
        let window = trace.t.partition_point(|&t| t < ESTIMATION_WINDOW_START);
        let joints = 0..trace.joints;
        let rmse_e = joints
            .clone()
            .map(|j| rms(trace.error(j).into_iter()))
            .collect();
        let max_abs_e_late = joints
            .clone()
            .map(|j| {
                trace.error(j)[late..]
                    .iter()
                    .fold(0.0_f64, |m, e| m.max(e.abs()))
            })
            .collect();
        let truth = trace.truth(quantity);
        let rms_est_err = truth.map(|truth| {
            joints
                .clone()
                .map(|j| {
                    rms(trace.estimate[j][window..]
                        .iter()
                        .zip(&truth[j][window..])
                        .map(|(e, x)| e - x))
                })
                .collect()
        });
        let rms_truth = truth.map(|truth| {
            joints
                .clone()
                .map(|j| rms(truth[j][window..].iter().copied()))
                .collect()
        });
        Self {
            rmse_e,
            max_abs_e_late,
            rms_est_err,
            rms_truth,
        }
    }
}
