//! Estimation from a log, without closing a loop: a recorded `t`, `q`, `tau` (and `q'` or not)
//! is fed tick by tick to the same sampled loop a drive runs, with the estimator alone
//! ([`usde_core::dynamic::DynObserver`]) and the torque of each interval as the applied torque,
//! and its estimate (`eps_hat` of the USDE, `d_hat` of the MUDE, GMO and NDO) and its
//! external-torque residual are collected. A log written by the sampled simulator therefore gives back that loop's own
//! estimate. A bad sample (NaN, a non-increasing time) is skipped the way the loop skips it: its
//! status is kept and the estimate holds.
//!
//! The log itself, and the layouts it may come in, are [`crate::log`]'s.

use usde_core::control_loop::{Status, Velocity};
use usde_core::dynamic::{Config, DynArm, DynObserver};

pub use crate::log::{Log, LogError};

/// The estimate along a log.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// `estimate[j][i]`: joint `j` after row `i`.
    pub estimate: Vec<Vec<f64>>,
    /// `residual[j][i]`: the estimated external torque ([`usde_core::estimator::Estimator::residual`]:
    /// `d_hat`, or the USDE's `eps_hat + H_f`) of joint `j` after row `i`.
    pub residual: Vec<Vec<f64>>,
    /// The loop's status at each row (`Status::Ok` when the sample was used).
    pub status: Vec<Status>,
    /// The nominal period the loop ran at: the log's median interval \[s\].
    pub period: f64,
}

/// Runs the estimator of `config` alone ([`DynObserver`]: no controller, so no gain, runaway
/// limit or friction check) over `log` and collects its estimate and residual. The nominal
/// period is the log's median interval; the first row's interval is taken as that period. If
/// the log has no velocities, `config.velocity` must differentiate positions (else an error).
pub fn estimate(arm: &DynArm, config: &Config, log: &Log) -> Result<Estimate, LogError> {
    observe(arm, config, log, true)
}

/// [`estimate`]'s residual alone (what collision detection reads): the estimate and the status
/// per row are not kept, so that a long log costs one array per joint.
pub fn residual(arm: &DynArm, config: &Config, log: &Log) -> Result<Vec<Vec<f64>>, LogError> {
    observe(arm, config, log, false).map(|e| e.residual)
}

/// The estimator along `log`; the estimate and the status per row kept if `all`.
fn observe(arm: &DynArm, config: &Config, log: &Log, all: bool) -> Result<Estimate, LogError> {
    let n = arm.dof();
    if log.q.len() != n {
        return Err(LogError(format!(
            "the log has {} joints, the arm {n}",
            log.q.len()
        )));
    }
    if log.qd.is_none() && matches!(config.velocity, Velocity::Measured) {
        return Err(LogError(
            "the log has no velocity columns (dq1.. or qd1..): differentiate the positions instead"
                .into(),
        ));
    }
    let period = {
        let mut intervals: Vec<f64> = log
            .t
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|d| *d > 0.0)
            .collect();
        if intervals.is_empty() {
            return Err(LogError("the log's time never increases".into()));
        }
        let middle = intervals.len() / 2;
        *intervals.select_nth_unstable_by(middle, f64::total_cmp).1
    };
    let cfg = Config {
        period,
        ..config.clone()
    };
    let mut observer = DynObserver::new(arm, &cfg).map_err(|e| LogError(e.to_string()))?;
    let (mut q, mut qd, mut applied, mut est, mut res) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    let kept = if all { log.len() } else { 0 };
    let mut out = Estimate {
        estimate: crate::columns(n, kept),
        residual: crate::columns(n, log.len()),
        status: Vec::with_capacity(kept),
        period,
    };
    let error = |e: usde_core::error::Error| LogError(e.to_string());
    // The period a drive would measure: since the last row with a time (a NaN or infinite
    // time is a row skipped, not a clock).
    let mut last_time: Option<f64> = None;
    let (mut used, mut first_skipped) = (0, None);
    for i in 0..log.len() {
        for j in 0..n {
            q[j] = log.q[j][i];
            qd[j] = log.qd.as_ref().map_or(0.0, |v| v[j][i]);
            applied[j] = if i == 0 { 0.0 } else { log.tau[j][i - 1] };
        }
        // The first row with a time is the first tick (at the nominal period); a row without
        // one gets no period, and is skipped.
        let dt = if log.t[i].is_finite() {
            last_time.replace(log.t[i]).map_or(period, |t| log.t[i] - t)
        } else {
            f64::NAN
        };
        let status = observer.step(&q, &qd, dt, &applied).map_err(error)?;
        observer.residual(&mut res).map_err(error)?;
        for (column, x) in out.residual.iter_mut().zip(&res) {
            column.push(*x);
        }
        if status.is_ok() {
            used += 1;
        } else if first_skipped.is_none() {
            first_skipped = Some((i, status));
        }
        if all {
            observer.estimate(&mut est).map_err(error)?;
            for (column, x) in out.estimate.iter_mut().zip(&est) {
                column.push(*x);
            }
            out.status.push(status);
        }
    }
    // An estimate of no used sample is no answer: said, not written out empty.
    if used < 2 {
        let (first, status) = first_skipped.unwrap_or((0, Default::default()));
        return Err(LogError(format!(
            "the estimator skipped every row (the first, {} {}: {status}); nothing to estimate \
             from",
            log.row,
            log.lines.get(first).copied().unwrap_or(first + 1),
        )));
    }
    Ok(out)
}

/// An interval where `|estimate|` of a joint exceeds a threshold (a contact, a collision).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Joint (0-based).
    pub joint: usize,
    /// First and last time above the threshold \[s\].
    pub start: f64,
    pub end: f64,
    /// The largest `|estimate|` in it.
    pub peak: f64,
}

/// The intervals where `|estimate[j]|` exceeds `threshold`, per joint in time order.
pub fn above(t: &[f64], estimate: &[Vec<f64>], threshold: f64) -> Vec<Interval> {
    let mut out = Vec::new();
    for (joint, e) in estimate.iter().enumerate() {
        let mut open: Option<Interval> = None;
        for (i, &x) in e.iter().enumerate() {
            if x.abs() > threshold {
                let iv = open.get_or_insert(Interval {
                    joint,
                    start: t[i],
                    end: t[i],
                    peak: 0.0,
                });
                iv.end = t[i];
                iv.peak = iv.peak.max(x.abs());
            } else if let Some(iv) = open.take() {
                out.push(iv);
            }
        }
        out.extend(open);
    }
    out
}
