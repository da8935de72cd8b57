//! What each command's figures show: the paper's set per scenario, the estimate of a log, a
//! sweep's metric against its axis, a tuning's objective and rt-bench's histograms.

use plotters::prelude::*;
use usde_core::estimator::Quantity;
use usde_sim::{Kind, RunResult};

use crate::jobs::ScenarioResult;

use super::*;

/// The figures of one scenario, from the runs it has. Controllers are drawn in a fixed order
/// (PD, NDO, USDE, MUDE, GMO), each with its colour and, in the tracking and observer figures,
/// its markers; the truth is a dashed black line drawn last, on top. `only`, if given, limits the
/// controllers drawn.
pub fn figures(r: &ScenarioResult, only: Option<&[Kind]>) -> Vec<Figure> {
    let name = r.scenario.name();
    let joints = r.runs[0].trace.joints;
    let duration = r.scenario.duration();
    // Error panels take their range from t >= 1 s (when the run is long enough), so that the
    // start-up transient does not flatten the rest (it is clipped, not hidden: the tracking
    // figure shows it).
    let settled = if duration > 2.0 * usde_sim::metrics::ESTIMATION_WINDOW_START {
        usde_sim::metrics::ESTIMATION_WINDOW_START
    } else {
        0.0
    };
    let mut runs: Vec<&RunResult> = r
        .runs
        .iter()
        .filter(|run| only.map_or(true, |o| o.contains(&run.controller)))
        // A run cut short is in its CSV and the tables, not in figures scaled by its blow-up.
        .filter(|run| run.metrics.is_some())
        .collect();
    runs.sort_by_key(|run| run.controller);
    let mut figs = Vec::new();
    if runs.is_empty() {
        return figs;
    }

    // Fig. 4: the disturbance, from the USDE run if there is one (it depends on the torque).
    let base = runs
        .iter()
        .find(|run| run.controller.quantity() == Quantity::LumpedDynamics)
        .copied()
        .unwrap_or(runs[0]);
    figs.push(Figure::over_time(
        "fig4-disturbance",
        format!(
            "{name}: disturbance d (eqs. 28-30, plus additive), {} run",
            base.controller.label()
        ),
        1,
        (0..joints)
            .map(|j| {
                Panel::new(
                    format!("joint {}", j + 1),
                    format!("d{} [N m]", j + 1),
                    0.0,
                    vec![series(
                        format!("d{}", j + 1),
                        TRUTH,
                        &base.trace.t,
                        &base.trace.d[j],
                    )],
                )
            })
            .collect(),
    ));

    // Fig. 5: eps and the USDE's estimate (the estimator of the lumped dynamics).
    let lumped = runs
        .iter()
        .find(|run| run.controller.quantity() == Quantity::LumpedDynamics);
    if let Some(u) = lumped {
        let tr = &u.trace;
        let k = u.controller;
        let mut panels = Vec::new();
        for j in 0..joints {
            panels.push(Panel::new(
                format!("joint {}: eps = d - H and USDE estimate", j + 1),
                format!("eps{} [N m]", j + 1),
                0.0,
                vec![
                    series(
                        format!("{} eps_hat", k.label()),
                        color(k),
                        &tr.t,
                        &tr.estimate[j],
                    ),
                    truth("eps (true)", &tr.t, &tr.eps[j]),
                ],
            ));
            panels.push(Panel::new(
                format!("joint {}: estimation error", j + 1),
                "eps_hat - eps [N m]".into(),
                settled,
                vec![series(
                    k.label(),
                    color(k),
                    &tr.t,
                    &difference(&tr.estimate[j], &tr.eps[j]),
                )],
            ));
        }
        let title = format!("{name}: lumped dynamics eps and its USDE estimate (eq. 9)");
        figs.push(Figure::over_time("fig5-lumped-estimate", title, 2, panels));
    }

    // Fig. 6: d and the disturbance observers.
    let observers: Vec<&RunResult> = runs
        .iter()
        .filter(|run| run.controller.quantity() == Quantity::Disturbance)
        .copied()
        .collect();
    if let Some(first) = observers.first() {
        let mut panels = Vec::new();
        for j in 0..joints {
            let mut est = Vec::new();
            let mut err = Vec::new();
            for run in &observers {
                let (k, tr) = (run.controller, &run.trace);
                est.push(line(
                    k,
                    format!("{} d_hat", k.label()),
                    &tr.t,
                    &tr.estimate[j],
                ));
                err.push(line(
                    k,
                    k.label(),
                    &tr.t,
                    &difference(&tr.estimate[j], &tr.d[j]),
                ));
            }
            est.push(truth(
                format!("d (true, {} run)", first.controller.label()),
                &first.trace.t,
                &first.trace.d[j],
            ));
            panels.push(Panel::new(
                format!("joint {}: d and its estimates", j + 1),
                format!("d{} [N m]", j + 1),
                0.0,
                est,
            ));
            panels.push(Panel::new(
                format!("joint {}: estimation errors", j + 1),
                "d_hat - d [N m]".into(),
                settled,
                err,
            ));
        }
        let title = format!("{name}: disturbance d and its MUDE (eq. 20), NDO and GMO estimates");
        figs.push(Figure::over_time(
            "fig6-disturbance-estimate",
            title,
            2,
            panels,
        ));
    }

    // Figs. 7 and 8: tracking; fig. 8 beside each joint's errors the last half without PD
    // (whose error would set the scale), so that the estimators can be compared.
    let estimators: Vec<&RunResult> = runs
        .iter()
        .filter(|run| run.controller.quantity() != Quantity::Nothing)
        .copied()
        .collect();
    let late = duration / 2.0;
    let mut tracking = Vec::new();
    let mut errors = Vec::new();
    for j in 0..joints {
        let t0 = &runs[0].trace;
        let mut q = Vec::new();
        let mut e = Vec::new();
        for run in &runs {
            let (k, tr) = (run.controller, &run.trace);
            q.push(line(k, k.label(), &tr.t, &tr.q[j]));
            e.push(line(k, k.label(), &tr.t, &tr.error(j)));
        }
        q.push(truth("q_d", &t0.t, &t0.q_d[j]));
        tracking.push(Panel::new(
            format!("joint {}", j + 1),
            format!("q{} [rad]", j + 1),
            0.0,
            q,
        ));
        errors.push(Panel::new(
            format!("joint {}", j + 1),
            format!("e{} = q{} - q_d{} [rad]", j + 1, j + 1, j + 1),
            settled,
            e,
        ));
        if !estimators.is_empty() {
            let zoom = estimators
                .iter()
                .map(|run| {
                    let (k, tr) = (run.controller, &run.trace);
                    let from = tr.t.partition_point(|&t| t < late);
                    line(k, k.label(), &tr.t[from..], &tr.error(j)[from..])
                })
                .collect();
            errors.push(Panel::new(
                format!("joint {}: last half, without PD", j + 1),
                format!("e{} [rad]", j + 1),
                0.0,
                zoom,
            ));
        }
    }
    let title = format!("{name}: tracking, q against q_d");
    figs.push(Figure::over_time("fig7-tracking", title, 1, tracking));
    figs.push(Figure::over_time(
        "fig8-tracking-error",
        format!("{name}: tracking errors (right: the last half, without PD)"),
        if estimators.is_empty() { 1 } else { 2 },
        errors,
    ));
    figs
}

/// The figure of `usde estimate`: one panel per joint with the estimate along the log and, if
/// given, the threshold `±threshold` dashed.
pub fn estimate_figure(
    title: String,
    quantity: &str,
    t: &[f64],
    estimate: &[Vec<f64>],
    threshold: Option<f64>,
) -> Figure {
    one_column_per_joint("estimate", title, estimate, |j, e| {
        let mut series = vec![series(format!("{quantity}{}", j + 1), SINGLE, t, e)];
        if let (Some(th), Some(&t0), Some(&t1)) = (threshold, t.first(), t.last()) {
            for (label, y) in [(format!("±{th}"), th), (String::new(), -th)] {
                let red = RGBColor(200, 40, 40);
                series.push(Series::line(label, red, vec![(t0, y), (t1, y)]).dashed());
            }
        }
        Panel::joint(j, format!("{quantity}{} [N m]", j + 1), series)
    })
}

/// A figure over time of one panel per joint, in one column: `panel(j, x_j)` for each joint's
/// signal `x_j`.
fn one_column_per_joint(
    stem: &str,
    title: String,
    signals: &[Vec<f64>],
    panel: impl Fn(usize, &[f64]) -> Panel,
) -> Figure {
    let panels = signals
        .iter()
        .enumerate()
        .map(|(j, x)| panel(j, x))
        .collect();
    Figure::over_time(stem, title, 1, panels)
}

/// `usde detect`'s figure: per joint, the residual, its band `±b(t)` (dashed) and each contact
/// as a shaded span (onset to end) at the height of the panel's largest residual.
pub fn detect_figure(
    title: String,
    t: &[f64],
    residual: &[Vec<f64>],
    band: &[Vec<f64>],
    contacts: &[(f64, f64)],
) -> Figure {
    one_column_per_joint("detect", title, residual, |j, r| {
        let red = RGBColor(200, 40, 40);
        let mut series = vec![series(format!("r{}", j + 1), SINGLE, t, r)];
        let b = &band[j];
        series.push(super::series("band ±b", red, t, b).dashed());
        let n = t.len().min(b.len());
        series.push(super::series_of("", red, n, |i| (t[i], -b[i])).dashed());
        let h =
            r.iter().chain(&band[j]).fold(
                0.0f64,
                |m, x| {
                    if x.is_finite() {
                        m.max(x.abs())
                    } else {
                        m
                    }
                },
            );
        for (i, &(a, b)) in contacts.iter().enumerate() {
            let label = if i == 0 { "contact" } else { "" };
            let orange = RGBColor(255, 127, 14);
            let span = Series::line(label, orange, vec![(a, h), (b, h)]);
            series.push(Series {
                band: vec![(a, -h, h), (b, -h, h)],
                ..span
            });
        }
        Panel::joint(j, format!("r{} [N m]", j + 1), series)
    })
}

/// `usde identify`'s validation figure: per joint, the measured torque (dashed, drawn last)
/// against the nominal and the identified model's, all filtered alike.
pub fn identify_figure(
    title: String,
    joints: &[String],
    nominal: &usde_sim::identify::Prediction,
    identified: &usde_sim::identify::Prediction,
) -> Figure {
    let panels = joints
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let mut measured = series(
                "measured",
                RGBColor(0, 0, 0),
                &nominal.t,
                &nominal.measured[j],
            );
            measured.dash = Some((6, 4));
            Panel::new(
                name.clone(),
                "tau [N m]".into(),
                f64::NEG_INFINITY,
                vec![
                    series(
                        "nominal URDF",
                        RGBColor(230, 120, 20),
                        &nominal.t,
                        &nominal.predicted[j],
                    ),
                    series(
                        "identified",
                        SINGLE,
                        &identified.t,
                        &identified.predicted[j],
                    ),
                    measured,
                ],
            )
        })
        .collect();
    Figure {
        stem: "validation".into(),
        x_label: "t [s]".into(),
        log_x: false,
        log_y: false,
        title,
        cols: 1,
        panels,
    }
}

/// One line of a sweep figure: the mean of a metric against a swept value, with its band (the
/// smallest and largest over seeds and the other axes), over the runs that tracked.
pub struct SweepLine {
    pub controller: Kind,
    /// `(value, mean, low, high)`, by value.
    pub points: Vec<(f64, f64, f64, f64)>,
    /// The values where some run ran away or diverged (not in `points`).
    pub unstable: Vec<f64>,
}

/// A sweep metric's panel title and y label with its unit (`linear`: the arm has a prismatic
/// joint, so a tracking error is in m there and an estimate in N).
pub fn metric_label(metric: &str, linear: bool) -> (String, String) {
    let (e, tau) = if linear {
        ("rad or m", "N m or N")
    } else {
        ("rad", "N m")
    };
    let (title, y, unit) = match metric {
        "rmse_e" => ("RMS tracking error over the run", "RMS e", e),
        "max_abs_e_late" => ("largest |e| over the last half", "max |e|", e),
        "rms_est_err" => (
            "RMS estimation error over [1 s, end]",
            "RMS estimation error",
            tau,
        ),
        "rms_truth" => (
            "RMS of the estimated quantity over [1 s, end]",
            "RMS truth",
            tau,
        ),
        other => (other, other, ""),
    };
    let y = if unit.is_empty() {
        y.to_string()
    } else {
        format!("{y} [{unit}]")
    };
    (format!("{metric}: {title}"), y)
}

/// The figure of one swept axis: a panel per metric (named, with its unit, by
/// [`metric_label`]), a line per controller.
pub fn sweep_figure(
    axis: &str,
    log_x: bool,
    linear: bool,
    panels: Vec<(&str, Vec<SweepLine>)>,
) -> Figure {
    Figure {
        stem: format!("sweep-{}", axis.replace(['[', ']'], "").replace('.', "-")),
        x_label: axis.to_string(),
        log_x,
        log_y: false,
        title: format!("sweep over {axis}: mean over joints, band over seeds and other axes"),
        cols: 1,
        panels: panels
            .into_iter()
            .map(|(metric, lines)| {
                let (title, y_label) = metric_label(metric, linear);
                Panel::new(
                    title,
                    y_label,
                    f64::NEG_INFINITY,
                    lines
                        .into_iter()
                        .map(|l| Series {
                            label: l.controller.label().to_string(),
                            color: color(l.controller),
                            dash: None,
                            marker: marker(l.controller).map(|(m, _)| (m, Place::Points)),
                            points: l.points.iter().map(|p| (p.0, p.1)).collect(),
                            band: l.points.iter().map(|p| (p.0, p.2, p.3)).collect(),
                            unstable: l.unstable,
                        })
                        .collect(),
                )
            })
            .collect(),
    }
}

/// The trade-off figure of `usde tune`: each panel a quantity against the tuned field, the
/// choice marked by a dashed vertical line.
pub fn tune_figure(
    param: &str,
    kind: Kind,
    chosen: f64,
    log_x: bool,
    panels: Vec<(String, Vec<(f64, f64)>)>,
) -> Figure {
    Figure {
        stem: "tune".into(),
        x_label: param.to_string(),
        log_x,
        log_y: false,
        title: format!("{}: choosing {param} (the choice dashed)", kind.label()),
        cols: 1,
        panels: panels
            .into_iter()
            .map(|(title, points)| {
                let finite = points.iter().map(|p| p.1).filter(|y| y.is_finite());
                let lo = finite.clone().fold(f64::INFINITY, f64::min);
                let hi = finite.fold(f64::NEG_INFINITY, f64::max);
                let mut series = vec![Series {
                    label: kind.label().to_string(),
                    color: color(kind),
                    dash: None,
                    marker: marker(kind).map(|(m, _)| (m, Place::Points)),
                    points: points.into_iter().filter(|p| p.1.is_finite()).collect(),
                    band: Vec::new(),
                    unstable: Vec::new(),
                }];
                if lo <= hi {
                    series.push(
                        Series::line(
                            format!("{param} = {chosen:.4}"),
                            RGBColor(200, 40, 40),
                            vec![(chosen, lo), (chosen, hi)],
                        )
                        .dashed(),
                    );
                }
                // "quantity, how averaged [unit]" labels its axis "quantity [unit]".
                let y_label = match (title.split_once(", "), title.rfind(" [")) {
                    (Some((quantity, _)), Some(i)) if !quantity.contains(" [") => {
                        format!("{quantity}{}", &title[i..])
                    }
                    _ => title.clone(),
                };
                Panel::new(title.clone(), y_label, f64::NEG_INFINITY, series)
            })
            .collect(),
    }
}

/// One histogram panel of [`histogram_figure`]: `(bin lower edge, bin upper edge, count)`, and
/// dashed vertical lines at named values (percentiles, a budget).
pub struct HistogramPanel {
    pub title: String,
    pub bins: Vec<(f64, f64, u64)>,
    pub marks: Vec<(String, f64)>,
}

/// Histograms on log-log axes (x: the value, y: the count), drawn as step outlines that drop to
/// the floor (0.5) across empty bins, so that a gap in a tail shows.
pub fn histogram_figure(
    stem: &str,
    title: String,
    x_label: &str,
    panels: Vec<HistogramPanel>,
) -> Figure {
    // The bins in blue; the marks (percentiles, the budget) each in its own colour.
    let blue = SINGLE;
    let (grey, red) = (RGBColor(90, 90, 90), RGBColor(200, 40, 40));
    let marks = [
        grey,
        PALETTE[3],
        RGBColor(255, 127, 14),
        PALETTE[4],
        red,
        TRUTH,
    ];
    let panels = panels
        .into_iter()
        .map(|p| {
            let floor = 0.5;
            let mut outline = Vec::with_capacity(2 * p.bins.len() + 2);
            if let Some(&(lo, _, _)) = p.bins.first() {
                outline.push((lo, floor));
            }
            for &(lo, hi, c) in &p.bins {
                let y = if c == 0 { floor } else { c as f64 };
                outline.push((lo, y));
                outline.push((hi, y));
            }
            if let Some(&(_, hi, _)) = p.bins.last() {
                outline.push((hi, floor));
            }
            let top = p.bins.iter().map(|b| b.2).max().unwrap_or(1).max(1) as f64;
            let mut series = vec![Series::line("ticks per bin", blue, outline)];
            for (i, (label, x)) in p.marks.into_iter().enumerate() {
                series.push(
                    Series::line(label, marks[i % marks.len()], vec![(x, floor), (x, top)])
                        .dashed(),
                );
            }
            Panel::new(p.title, "ticks".into(), f64::NEG_INFINITY, series)
        })
        .collect();
    Figure {
        stem: stem.into(),
        x_label: x_label.into(),
        log_x: true,
        log_y: true,
        title,
        cols: 1,
        panels,
    }
}
