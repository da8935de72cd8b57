//! What a set of runs writes: one CSV per run, `metrics.json` (its schema in docs/outputs.md),
//! `metrics.md`, and the figures of each scenario.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use anyhow::Result;
use serde::Serialize;

use crate::figures::{self, html};
use crate::jobs::{parallel, ScenarioResult, Task};
use crate::output::{self, Staging};

#[derive(Serialize)]
struct MetricsFile<'a> {
    /// Raised when a field is renamed or changes meaning: 3 added each run's `status` and made
    /// a diverged run's metrics `null`; 2 named the parameters `filter_constant_s`,
    /// `feedback_gain` and `eta_per_s` (1 had `k_s`, `gains_k`, `eta`).
    format_version: u32,
    scenarios: BTreeMap<&'a str, ScenarioMetrics<'a>>,
}

/// The `format_version` of `metrics.json`.
pub const METRICS_FORMAT_VERSION: u32 = 3;

#[derive(Serialize)]
struct ScenarioMetrics<'a> {
    controllers: BTreeMap<&'static str, ControllerMetrics<'a>>,
    /// What the runs used (units in the names).
    parameters: usde_sim::Parameters,
}

/// One run in `metrics.json`: how it ended and, if it went to the end, its metrics.
#[derive(Serialize)]
struct ControllerMetrics<'a> {
    /// `ok`, `runaway` (ran to the end past a runaway limit) or `diverged` (stopped: no
    /// metrics).
    status: &'static str,
    /// When it went wrong \[s\], `null` if it did not.
    status_t_s: Option<f64>,
    /// The joint (1-based, as in the tables) that went wrong, `null` if none did.
    status_joint: Option<usize>,
    /// What happened, in words (`ok` if nothing did).
    status_message: String,
    /// The metrics of [`usde_sim::Metrics`]; `null` for a run that diverged.
    rmse_e: Option<&'a [f64]>,
    max_abs_e_late: Option<&'a [f64]>,
    rms_est_err: Option<&'a [f64]>,
    rms_truth: Option<&'a [f64]>,
}

impl<'a> ControllerMetrics<'a> {
    fn of(run: &'a usde_sim::RunResult) -> Self {
        let m = run.metrics.as_ref();
        Self {
            status: run.status.name(),
            status_t_s: run.status.time(),
            status_joint: run.status.joint().map(|j| j + 1),
            status_message: run.status.to_string(),
            rmse_e: m.map(|m| &m.rmse_e[..]),
            max_abs_e_late: m.map(|m| &m.max_abs_e_late[..]),
            rms_est_err: m.and_then(|m| m.rms_est_err.as_deref()),
            rms_truth: m.and_then(|m| m.rms_truth.as_deref()),
        }
    }
}

/// Which rows of each run the CSVs get.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Csv {
    /// No CSVs.
    Off,
    /// A row every so many seconds of simulated time ([`usde_sim::Trace::rows`]).
    Every(f64),
    /// Every output sample.
    Full,
}

/// What to write besides metrics.json and metrics.md.
pub struct Choice<'a> {
    /// The per-run CSVs.
    pub csv: Csv,
    /// The figures.
    pub figures: bool,
    /// If given, the controllers the figures draw.
    pub only: Option<&'a [usde_sim::Kind]>,
}

/// Writes the outputs of `results` that `choice` asks for into `staging`.
pub fn write(staging: &mut Staging, results: &[ScenarioResult], choice: &Choice) -> Result<()> {
    // CSVs and figures are independent: plan their paths, then write them on every core.
    let mut tasks: Vec<Task<Result<()>>> = Vec::new();
    for r in results {
        let name = r.scenario.name();
        if choice.csv != Csv::Off {
            let every = match choice.csv {
                Csv::Every(seconds) => Some(seconds),
                Csv::Off | Csv::Full => None,
            };
            for run in &r.runs {
                let path = staging.path(&format!("{name}/{}.csv", run.controller.name()))?;
                tasks.push(Box::new(move || {
                    output::write_file(&path, |w| run.trace.write_csv(w, every))
                }));
            }
        }
        let figs = if choice.figures {
            figures::figures(r, choice.only)
        } else {
            Vec::new()
        };
        if choice.figures {
            let csvs: Vec<String> = if choice.csv == Csv::Off {
                Vec::new()
            } else {
                r.runs
                    .iter()
                    .map(|run| format!("{}.csv", run.controller.name()))
                    .collect()
            };
            let html = scenario_page(r, &figs, &csvs);
            let path = staging.path(&format!("{name}/index.html"))?;
            tasks.push(Box::new(move || {
                output::write_file(&path, |w| w.write_all(html.as_bytes()))
            }));
        }
        for fig in figs {
            let svg = staging.path(&format!("{name}/{}.svg", fig.stem))?;
            let png = staging.path(&format!("{name}/{}.png", fig.stem))?;
            tasks.push(Box::new(move || figures::render(&fig, &svg, &png)));
        }
    }
    for done in parallel(tasks) {
        done?;
    }
    let file = MetricsFile {
        format_version: METRICS_FORMAT_VERSION,
        scenarios: results
            .iter()
            .map(|r| {
                (
                    r.scenario.name(),
                    ScenarioMetrics {
                        controllers: r
                            .runs
                            .iter()
                            .map(|run| (run.controller.name(), ControllerMetrics::of(run)))
                            .collect(),
                        parameters: r.scenario.parameters(),
                    },
                )
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&file)?;
    staging.write_with("metrics.json", |w| w.write_all(json.as_bytes()))?;
    let md = markdown(results);
    staging.write_with("metrics.md", |w| w.write_all(md.as_bytes()))?;
    if choice.figures {
        let html = index_page(results);
        staging.write_with("index.html", |w| w.write_all(html.as_bytes()))?;
    }
    Ok(())
}

/// The metrics of `results` as one table: a row per scenario, controller and joint.
fn metrics_table(results: &[ScenarioResult], with_scenario: bool) -> html::Table {
    let mut header: Vec<String> = Vec::new();
    if with_scenario {
        header.push("scenario".into());
    }
    header.extend(
        [
            "controller",
            "joint",
            "rmse_e [rad]",
            "max_abs_e_late [rad]",
            "rms_est_err [N m]",
            "relative [%]",
        ]
        .map(String::from),
    );
    header.push("status".into());
    let mut rows = Vec::new();
    for r in results {
        for run in &r.runs {
            let status = run.status.to_string();
            let Some(m) = &run.metrics else {
                let mut row = Vec::new();
                if with_scenario {
                    row.push(r.scenario.name().to_string());
                }
                row.extend([run.controller.label().to_string(), "-".into()]);
                row.extend((0..4).map(|_| "-".to_string()));
                row.push(status);
                rows.push(row);
                continue;
            };
            for j in 0..m.rmse_e.len() {
                let mut row = Vec::new();
                if with_scenario {
                    row.push(r.scenario.name().to_string());
                }
                let est = m.rms_est_err.as_ref().map(|e| e[j]);
                let rel = match (&m.rms_est_err, &m.rms_truth) {
                    (Some(e), Some(t)) => relative(e[j], t[j]),
                    _ => None,
                };
                row.extend([
                    run.controller.label().to_string(),
                    (j + 1).to_string(),
                    format!("{:.4e}", m.rmse_e[j]),
                    format!("{:.4e}", m.max_abs_e_late[j]),
                    est.map_or("-".into(), |x| format!("{x:.4e}")),
                    rel.map_or("-".into(), |x| format!("{x:.2}")),
                    status.clone(),
                ]);
                rows.push(row);
            }
        }
    }
    html::Table {
        title: "Metrics".into(),
        header,
        rows,
        note: "rmse_e: RMS tracking error over the run; max_abs_e_late: largest |e| over the last \
               half; rms_est_err: RMS estimation error over [1 s, end] (the USDE against eps = d - H, \
               the others against d); relative: that error over the RMS of the estimated quantity; \
               status: ok, or how the run went wrong (a diverged run has no metrics; its CSV holds \
               what it recorded). Click a column to sort."
            .into(),
    }
}

/// A scenario's page: its metrics, every figure interactive, what was run, its CSVs.
fn scenario_page(r: &ScenarioResult, figs: &[figures::Figure], csvs: &[String]) -> String {
    let mut links: Vec<(String, String)> = vec![("all scenarios".into(), "../index.html".into())];
    links.extend(csvs.iter().map(|c| (format!("{c} (full data)"), c.clone())));
    links.push(("metrics.json".into(), "../metrics.json".into()));
    let parameters = serde_json::to_string_pretty(&r.scenario.parameters()).unwrap_or_default();
    let source = format!(
        "# {} as given\n{}\n# its parameters as run (metrics.json)\n{parameters}",
        r.scenario.source(),
        r.scenario.toml().trim_end()
    );
    let view = r.scenario.plant_urdf().map(|(arm, path)| {
        let runs: Vec<figures::view3d::Run> = r
            .runs
            .iter()
            .map(|run| figures::view3d::Run::of(run.controller.label(), &run.trace))
            .collect();
        let reference = r.runs.first().map(|run| figures::view3d::Run {
            label: "q_d",
            t: &run.trace.t,
            q: &run.trace.q_d,
        });
        figures::view3d::data(&arm.scene, &path, &runs, reference.as_ref())
    });
    html::page(&html::Page {
        title: format!("usde: {}", r.scenario.name()),
        intro: r.scenario.description().to_string(),
        links,
        tables: vec![metrics_table(std::slice::from_ref(r), false)],
        figures: figs,
        source: Some(("The scenario as run".into(), source)),
        markdown: None,
        view,
    })
}

/// The folder's page: every scenario's metrics and a link to its page.
fn index_page(results: &[ScenarioResult]) -> String {
    let mut links: Vec<(String, String)> = results
        .iter()
        .map(|r| {
            (
                r.scenario.name().to_string(),
                format!("{}/index.html", r.scenario.name()),
            )
        })
        .collect();
    links.push(("metrics.json".into(), "metrics.json".into()));
    links.push(("metrics.md".into(), "metrics.md".into()));
    html::page(&html::Page {
        title: "usde results".into(),
        intro: format!(
            "{} scenario(s): open one for its figures, or sort the metrics of all here.",
            results.len()
        ),
        links,
        tables: vec![metrics_table(results, true)],
        figures: &[],
        source: None,
        markdown: None,
        view: None,
    })
}

/// `100 error / truth` [%], or `None` where it means nothing: a truth of zero (nothing to
/// estimate: the error is then in `rms_est_err` alone) or not a number.
fn relative(error: f64, truth: f64) -> Option<f64> {
    let r = 100.0 * error / truth;
    (truth > 0.0 && r.is_finite()).then_some(r)
}

/// `text` as a Markdown table cell: its `|` escaped.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

/// `x` in at most four significant decimals, for the terminal: `5`, `0.0123`, `1.234e-5`.
fn short(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e5).contains(&x.abs()) {
        return format!("{x:.3e}");
    }
    let s = format!("{x:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn joined(v: &[f64], fmt: impl Fn(f64) -> String) -> String {
    v.iter().map(|&x| fmt(x)).collect::<Vec<_>>().join(", ")
}

/// The metrics as Markdown tables, one per scenario.
pub fn markdown(results: &[ScenarioResult]) -> String {
    let mut s = String::from("# usde metrics\n\n");
    s.push_str(
        "Per joint. `rmse_e`: RMS tracking error over the run [rad]; `max_abs_e_late`: largest \
         |e| over the last half [rad]; `rms_est_err`: RMS estimation error over [1 s, end] \
         [N m] (USDE against `eps = d - H`, the others against `d`); `relative`: that error over \
         the RMS of the estimated quantity (n/a where that is zero); `status`: ok, or how the run \
         went wrong (a diverged run has no metrics; its CSV holds what it recorded).\n\n",
    );
    for r in results {
        let p = r.scenario.parameters();
        let timing = match (p.period_s, p.step_s) {
            (Some(ts), _) => format!(
                "sampled at {ts} s, {} plant sub-steps",
                p.substeps.unwrap_or(1)
            ),
            (None, Some(h)) => format!("continuous, RK4 step {h} s"),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "## {}\n\n{}\n\nRun with: {}; k = {} s, sigma = {} 1/s, K = [{}], eta = [{}]; {timing}; {} s, {}{}.\n",
            r.scenario.name(),
            r.scenario.description(),
            p.model,
            p.filter_constant_s,
            p.sigma_per_s,
            joined(&p.feedback_gain, |x| x.to_string()),
            joined(&p.eta_per_s, |x| x.to_string()),
            p.duration_s,
            p.scalar,
            match (p.quantization_rad, p.noise_std_rad) {
                (Some(q), Some(n)) => format!(", encoder step {q:.3e} rad, noise {n} rad, seed {}", p.seed.unwrap_or(0)),
                (None, Some(n)) if n > 0.0 => format!(", noise {n} rad, seed {}", p.seed.unwrap_or(0)),
                _ => String::new(),
            }
        );
        s.push_str("| controller | rmse_e | max_abs_e_late | rms_est_err | relative | status |\n");
        s.push_str("|---|---|---|---|---|---|\n");
        for run in &r.runs {
            let Some(m) = &run.metrics else {
                let _ = writeln!(
                    s,
                    "| {} | - | - | - | - | {} |",
                    run.controller.label(),
                    cell(&run.status.to_string())
                );
                continue;
            };
            let sci = |x: f64| format!("{x:.3e}");
            let (err, rel) = match (&m.rms_est_err, &m.rms_truth) {
                (Some(e), Some(t)) => (
                    joined(e, sci),
                    e.iter()
                        .zip(t)
                        .map(|(e, t)| {
                            relative(*e, *t).map_or("n/a".into(), |x| format!("{x:.1} %"))
                        })
                        .collect::<Vec<_>>()
                        .join(", "),
                ),
                _ => ("n/a".into(), "n/a".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                run.controller.label(),
                joined(&m.rmse_e, sci),
                joined(&m.max_abs_e_late, sci),
                err,
                rel,
                cell(&run.status.to_string())
            );
        }
        s.push('\n');
    }
    s
}

/// A short plain-text table for the terminal.
pub fn summary(results: &[ScenarioResult]) -> String {
    let mut s = String::new();
    for r in results {
        let p = r.scenario.parameters();
        let _ = writeln!(
            s,
            "{} (k = {} s, K = [{}], eta = [{}] 1/s, sigma = {} 1/s)",
            r.scenario.name(),
            p.filter_constant_s,
            joined(&p.feedback_gain, short),
            joined(&p.eta_per_s, short),
            p.sigma_per_s
        );
        let rows: Vec<(&str, String, String)> = r
            .runs
            .iter()
            .map(|run| {
                let Some(m) = &run.metrics else {
                    return (run.controller.label(), "-".into(), "-".into());
                };
                let e = joined(&m.rmse_e, |x| format!("{x:.2e}"));
                let est = m
                    .rms_est_err
                    .as_ref()
                    .map(|v| joined(v, |x| format!("{x:.2e}")))
                    .unwrap_or_else(|| "-".into());
                (run.controller.label(), e, est)
            })
            .collect();
        // Columns as wide as their widest cell (7 joints make 60 characters).
        let (h1, h2) = ("rmse_e [rad]", "rms_est_err [N m]");
        let w0 = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(6);
        let w1 = rows
            .iter()
            .map(|r| r.1.len())
            .max()
            .unwrap_or(0)
            .max(h1.len());
        let w2 = rows
            .iter()
            .map(|r| r.2.len())
            .max()
            .unwrap_or(0)
            .max(h2.len());
        let _ = writeln!(s, "  {:<w0$} {:>w1$}  {:>w2$}", "", h1, h2);
        for ((label, e, est), run) in rows.iter().zip(&r.runs) {
            let status = if run.status.is_ok() {
                String::new()
            } else {
                format!("  {}", run.status)
            };
            let _ = writeln!(s, "  {label:<w0$} {e:>w1$}  {est:>w2$}{status}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_is_none_where_there_is_nothing_to_be_relative_to() {
        assert_eq!(relative(1.0, 2.0), Some(50.0));
        // A plant with no disturbance: d = 0 over the window (it was `inf %` and `NaN %`).
        assert_eq!(relative(1e-3, 0.0), None);
        assert_eq!(relative(0.0, 0.0), None);
        assert_eq!(relative(f64::NAN, 1.0), None);
    }

    #[test]
    fn numbers_for_the_terminal_are_short() {
        assert_eq!(short(5.0), "5");
        assert_eq!(short(0.0123), "0.0123");
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(1.2345e-5), "1.234e-5");
        assert_eq!(short(0.0), "0");
        assert_eq!(cell("a | b"), "a \\| b");
    }
}
