//! `usde tune`: one scenario field chosen by Brent's method (argmin) over a bounded interval,
//! in log scale when the interval is positive. Each evaluation is a run of one controller at a
//! value of the field (`usde_sim::sweep::scenario_at`); the objective is its tracking RMSE over
//! the last half of the run (`--objective late`, the default: the start-up transient, which `k`
//! hardly changes, does not flatten it) or over the whole run (`whole`), mean over the joints,
//! plus a weight times its torque chatter. A flat objective is declared, not hidden: the
//! objective's spread over the evaluations is printed, and the choice is the value of least
//! chatter among those within `--flat-tolerance` (1 %) of the best. With `--seeds N`, each of these is
//! the mean over the sensor seeds `0..N` (the runs of one value share them, so noise does not
//! move the choice from one value to the next). The trade-off of Remark 2 (tracking
//! error, estimation error and chatter against the field) is drawn from a log-spaced scan and the
//! optimizer's own evaluations, with the choice marked. Writes `tune.csv` and `tune.svg`/`.png`.

use std::cell::RefCell;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::brent::BrentOpt;
use usde_sim::sweep::{self, Axis, Point};
use usde_sim::{Budget, Kind, Scenario};

use crate::figures;
use crate::output::Staging;
use usde_cli::args::TuneObjective as Objective;

/// One evaluation.
#[derive(Debug, Clone, Copy)]
struct Eval {
    value: f64,
    objective: f64,
    rmse_e: f64,
    /// Tracking RMSE over the last half of the run, mean over joints [rad].
    late_rmse_e: f64,
    rms_est_err: f64,
    chatter: f64,
}

/// RMS of the tracking error over the last half of the run, mean over the joints [rad].
fn late_rmse(trace: &usde_sim::Trace) -> f64 {
    let t_end = trace.t.last().copied().unwrap_or(0.0);
    let start = trace.t.partition_point(|&t| t < t_end / 2.0);
    let per_joint = (0..trace.joints).map(|j| {
        let e = &trace.error(j)[start..];
        (e.iter().map(|x| x * x).sum::<f64>() / e.len().max(1) as f64).sqrt()
    });
    per_joint.sum::<f64>() / trace.joints as f64
}

/// RMS over `[1 s, end]` of the torque's change between samples, mean over the joints [N m].
fn chatter(t: &[f64], tau: &[Vec<f64>]) -> f64 {
    let start = t
        .partition_point(|&x| x < usde_sim::metrics::ESTIMATION_WINDOW_START)
        .max(1);
    let per_joint = tau.iter().map(|x| {
        let d: Vec<f64> = (start..x.len()).map(|i| x[i] - x[i - 1]).collect();
        (d.iter().map(|v| v * v).sum::<f64>() / d.len().max(1) as f64).sqrt()
    });
    per_joint.sum::<f64>() / tau.len() as f64
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

struct Problem<'a> {
    source: &'a str,
    text: &'a str,
    read: &'a dyn Fn(&str) -> Result<String, String>,
    param: &'a str,
    kind: Kind,
    objective: Objective,
    chatter_weight: f64,
    log_scale: bool,
    /// Sensor seeds `0..N` per value, or the scenario's own seed.
    seeds: Option<u64>,
    budget: &'a Budget,
    evals: &'a RefCell<Vec<Eval>>,
}

impl Problem<'_> {
    fn scenario(&self, value: f64, seed: Option<u64>) -> Result<Scenario> {
        let axes = [Axis {
            path: self.param.to_string(),
            values: vec![value],
        }];
        let point = Point {
            index: 0,
            values: vec![value],
            seed,
        };
        let s = sweep::scenario_at(self.source, self.text, self.read, &axes, &point)?;
        s.check_budget(self.budget)?;
        if !s.controllers().contains(&self.kind) {
            bail!(
                "{}: `controllers` does not list `{}`",
                self.source,
                self.kind.name()
            );
        }
        Ok(s)
    }

    /// The seeds each value runs with.
    fn seeds(&self) -> Vec<Option<u64>> {
        match self.seeds {
            Some(n) => (0..n).map(Some).collect(),
            None => vec![None],
        }
    }

    fn evaluate(&self, value: f64) -> Result<Eval> {
        let (mut rmse_e, mut rms_est_err, mut chatter_sum) = (0.0, 0.0, 0.0);
        let mut late = 0.0;
        let seeds = self.seeds();
        for &seed in &seeds {
            let s = self.scenario(value, seed)?;
            let r = s.run_kept(self.kind, &|_| {});
            let Some(m) = &r.metrics else {
                let seed = seed.map_or(String::new(), |s| format!(", seed {s}"));
                return Err(anyhow!("{} = {value}{seed}: {}", self.param, r.status));
            };
            rmse_e += mean(&m.rmse_e);
            late += late_rmse(&r.trace);
            rms_est_err += m.rms_est_err.as_deref().map_or(f64::NAN, mean);
            chatter_sum += chatter(&r.trace.t, &r.trace.tau);
        }
        let n = seeds.len() as f64;
        let (rmse_e, rms_est_err, chatter) = (rmse_e / n, rms_est_err / n, chatter_sum / n);
        let late_rmse_e = late / n;
        let tracking = match self.objective {
            Objective::Late => late_rmse_e,
            Objective::Whole => rmse_e,
        };
        let e = Eval {
            value,
            objective: tracking + self.chatter_weight * chatter,
            rmse_e,
            late_rmse_e,
            rms_est_err,
            chatter,
        };
        self.evals.borrow_mut().push(e);
        Ok(e)
    }
}

impl CostFunction for Problem<'_> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, x: &f64) -> Result<f64, argmin::core::Error> {
        let value = if self.log_scale { x.exp() } else { *x };
        self.evaluate(value)
            .map(|e| e.objective)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))
    }
}

/// Parses `LO..HI`.
fn range(text: &str) -> Result<(f64, f64)> {
    let (lo, hi) = text
        .split_once("..")
        .ok_or_else(|| anyhow!("--range {text}: expected LO..HI"))?;
    let parse = |s: &str| -> Result<f64> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| anyhow!("--range {text}: `{}` is not a finite number", s.trim()))
    };
    let (lo, hi) = (parse(lo)?, parse(hi)?);
    if lo >= hi {
        bail!("--range {text}: LO must be below HI");
    }
    Ok((lo, hi))
}

/// What `usde tune` was asked.
pub struct Request<'a> {
    pub file: &'a Path,
    pub param: &'a str,
    pub range: &'a str,
    pub kind: Kind,
    pub objective: Objective,
    pub flat_tolerance: f64,
    pub chatter_weight: f64,
    pub seeds: Option<u64>,
    pub out: &'a Path,
    pub budget: &'a Budget,
}

/// Runs the search and writes its outputs; returns the summary.
pub fn run(r: &Request) -> Result<String> {
    let (lo, hi) = range(r.range)?;
    if !(r.chatter_weight.is_finite() && r.chatter_weight >= 0.0) {
        bail!("--chatter-weight: must be finite and not negative");
    }
    if !(r.flat_tolerance.is_finite() && r.flat_tolerance >= 0.0) {
        bail!("--flat-tolerance: must be finite and not negative");
    }
    let text = usde_urdf::read_text(r.file)
        .with_context(|| format!("cannot read scenario {}", r.file.display()))?;
    let source = r.file.display().to_string();
    let read = usde_sim::files_beside(&r.file.display().to_string());
    let log_scale = lo > 0.0;
    let evals = RefCell::new(Vec::new());
    let problem = Problem {
        source: &source,
        text: &text,
        read: &read,
        param: r.param,
        kind: r.kind,
        objective: r.objective,
        chatter_weight: r.chatter_weight,
        log_scale,
        seeds: r.seeds,
        budget: r.budget,
        evals: &evals,
    };
    // Both ends are valid scenarios before the search starts (a bad field is named here).
    let mut noisy = false;
    for seed in problem.seeds() {
        noisy |= problem.scenario(lo, seed)?.draws_noise();
        noisy |= problem.scenario(hi, seed)?.draws_noise();
    }
    if let (Some(n), false) = (r.seeds, noisy) {
        bail!(
            "--seeds {n}: {source} draws no random number (`sensor.noise_std` is 0), so every seed \
             would run the same; drop --seeds, or give the sensor noise"
        );
    }
    // The trade-off scan: 12 values, log-spaced when the range is positive.
    let scan = sweep::parse_axis(&format!(
        "{}={}:{lo}:{hi}:12",
        r.param,
        if log_scale { "log" } else { "lin" }
    ))?;
    for v in &scan.values {
        problem.evaluate(*v)?;
    }
    let (a, b) = if log_scale {
        (lo.ln(), hi.ln())
    } else {
        (lo, hi)
    };
    // Stop at a thousandth of the (log) interval: the objective is flat near its minimum,
    // where the encoder noise decides the last digits.
    let result = Executor::new(
        problem,
        BrentOpt::new(a, b).set_tolerance(1e-8, 1e-3 * (b - a)),
    )
    .configure(|s| s.max_iters(40))
    .run()
    .map_err(|e| anyhow!("{e}"))?;
    let best = result
        .state()
        .get_best_param()
        .copied()
        .ok_or_else(|| anyhow!("the search found no value"))?;
    let best = if log_scale { best.exp() } else { best };
    let mut evals = evals.into_inner();
    // The best evaluation seen (the optimizer's, or a scan point if better); the choice is the
    // least chatter within the flat tolerance of it (a flat objective does not pick the digits).
    let best_eval = *evals
        .iter()
        .min_by(|x, y| x.objective.total_cmp(&y.objective))
        .ok_or_else(|| anyhow!("no evaluation"))?;
    let within = best_eval.objective * (1.0 + r.flat_tolerance);
    let chosen = *evals
        .iter()
        .filter(|e| e.objective <= within)
        .min_by(|x, y| x.chatter.total_cmp(&y.chatter))
        .unwrap_or(&best_eval);
    let worst = evals
        .iter()
        .map(|e| e.objective)
        .fold(best_eval.objective, f64::max);
    let spread = worst / best_eval.objective - 1.0;
    evals.sort_by(|x, y| x.value.total_cmp(&y.value));
    evals.dedup_by(|x, y| x.value == y.value);

    figures::register_font()?;
    let mut staging = Staging::create(r.out)?;
    staging.write_with("tune.csv", |w| {
        writeln!(
            w,
            "{},objective,rmse_e,rms_est_err,chatter,late_rmse_e,chosen",
            r.param
        )?;
        for e in &evals {
            writeln!(
                w,
                "{},{},{},{},{},{},{}",
                e.value,
                e.objective,
                e.rmse_e,
                e.rms_est_err,
                e.chatter,
                e.late_rmse_e,
                u8::from(e.value == chosen.value)
            )?;
        }
        Ok(())
    })?;
    let col = |f: fn(&Eval) -> f64| evals.iter().map(|e| (e.value, f(e))).collect::<Vec<_>>();
    let fig = figures::tune_figure(
        r.param,
        r.kind,
        chosen.value,
        log_scale,
        vec![
            (
                "tracking RMSE over the last half, mean over joints [rad]".into(),
                col(|e| e.late_rmse_e),
            ),
            (
                "tracking RMSE over the whole run, mean over joints [rad]".into(),
                col(|e| e.rmse_e),
            ),
            (
                "estimation RMS error, mean over joints [N m]".into(),
                col(|e| e.rms_est_err),
            ),
            (
                "torque chatter, RMS of its change per sample [N m]".into(),
                col(|e| e.chatter),
            ),
        ],
    );
    let (svg, png) = (staging.path("tune.svg")?, staging.path("tune.png")?);
    figures::render(&fig, &svg, &png)?;
    figures::html::write_index(
        &mut staging,
        format!("usde tune: {}", r.param),
        format!(
            "{} = {:.4} chosen; every metric over the values tried.",
            r.param, chosen.value
        ),
        std::slice::from_ref(&fig),
        None,
        None,
    )?;
    let written = staging.commit()?;
    let objective = match r.objective {
        Objective::Late => "late-window tracking RMSE",
        Objective::Whole => "whole-run tracking RMSE",
    };
    Ok(format!(
        "{} = {:.4} for {} (tracking RMSE {:.4e} rad, over the last half {:.4e} rad, estimation RMS error {:.4e} N m, chatter {:.4e} N m; Brent's last {best:.6}); {} values{}; the objective ({objective}{}) spreads {:.2} % over them; chosen: the least chatter within {} % of the best ({:.4}); wrote {written} files to {}",
        r.param,
        chosen.value,
        r.kind.name(),
        chosen.rmse_e,
        chosen.late_rmse_e,
        chosen.rms_est_err,
        chosen.chatter,
        evals.len(),
        r.seeds.map_or(String::new(), |n| format!(" x {n} seeds")),
        if r.chatter_weight > 0.0 { format!(" + {} x chatter", r.chatter_weight) } else { String::new() },
        100.0 * spread,
        100.0 * r.flat_tolerance,
        best_eval.value,
        r.out.display()
    ))
}
