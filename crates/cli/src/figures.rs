//! The figures, drawn with plotters into SVG and PNG. Text is rendered by plotters' pure-Rust
//! `ab_glyph` path with the DejaVu Sans font shipped in `assets/fonts`, so nothing depends on
//! the machine's font libraries.
//!
//! Each scenario gets the paper's figure set (Figs. 4 to 8 of section V):
//! `fig4-disturbance` (the disturbance `d`), `fig5-lumped-estimate` (`eps` and the USDE's
//! `eps_hat`), `fig6-disturbance-estimate` (`d` and the MUDE, NDO and GMO `d_hat`, with errors),
//! `fig7-tracking` (`q` against `q_d`) and `fig8-tracking-error` (`e = q - q_d`).

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use usde_sim::{ControllerKind, RunResult};

use std::path::Path;

use crate::jobs::ScenarioResult;
use crate::output::write_file;

const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// At most this many min-max buckets per drawn line (the CSV keeps every sample).
const BUCKETS: usize = 1500;
const TRUTH: RGBColor = RGBColor(0, 0, 0);

/// Registers the shipped font with plotters; call once before drawing.
pub fn register_font() -> Result<()> {
    plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU)
        .map_err(|_| anyhow!("the shipped font assets/fonts/DejaVuSans.ttf is not a valid font"))
}

/// One colour per controller, the same in every figure.
fn color(kind: ControllerKind) -> RGBColor {
    match kind {
        ControllerKind::Pd => RGBColor(127, 127, 127),
        ControllerKind::Ndo => RGBColor(230, 126, 34),
        ControllerKind::Usde => RGBColor(31, 119, 180),
        ControllerKind::Mude => RGBColor(44, 160, 44),
        ControllerKind::Gmo => RGBColor(148, 103, 189),
    }
}

pub struct Series {
    label: String,
    color: RGBColor,
    /// Dash length and gap [px], or a solid line.
    dash: Option<(u32, u32)>,
    points: Vec<(f64, f64)>,
    /// A shaded band `(x, low, high)` under the line (empty for none).
    band: Vec<(f64, f64, f64)>,
}

pub struct Panel {
    title: String,
    y_label: String,
    /// The y-range is set by the points at `t >= range_from` (earlier ones are clipped).
    range_from: f64,
    series: Vec<Series>,
}

/// One figure, as data.
pub struct Figure {
    /// File name without extension.
    pub stem: String,
    x_label: String,
    title: String,
    cols: usize,
    panels: Vec<Panel>,
}

/// Min-max decimation: keeps the extremes of each bucket, so peaks survive.
fn decimate(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    decimate_to(t, y, BUCKETS)
}

/// As [`decimate`], into `buckets` buckets.
fn decimate_to(t: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    if n <= 2 * buckets {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], y[a]));
        if b != a {
            out.push((t[b], y[b]));
        }
    }
    out
}

fn series(label: impl Into<String>, color: RGBColor, t: &[f64], y: &[f64]) -> Series {
    Series {
        label: label.into(),
        color,
        dash: None,
        points: decimate(t, y),
        band: Vec::new(),
    }
}

/// Each controller's line pattern, so that lines on top of each other can still be told apart.
fn dash(kind: ControllerKind) -> Option<(u32, u32)> {
    match kind {
        ControllerKind::Pd => None,
        ControllerKind::Ndo => Some((10, 5)),
        ControllerKind::Usde => None,
        ControllerKind::Mude => Some((5, 4)),
        ControllerKind::Gmo => Some((2, 3)),
    }
}

/// At most this many buckets for a dashed line: each of its segments is dashed on its own, so a
/// noisy signal at full resolution would make megabytes of SVG.
const DASHED_BUCKETS: usize = 250;

/// A controller's line: its colour and dash pattern.
fn line(kind: ControllerKind, label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    match dash(kind) {
        None => series(label, color(kind), t, y),
        Some(d) => Series {
            label: label.into(),
            color: color(kind),
            dash: Some(d),
            points: decimate_to(t, y, DASHED_BUCKETS),
            band: Vec::new(),
        },
    }
}

/// The truth: a dashed black line, drawn after (on top of) the estimates.
fn truth(label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    Series {
        dash: Some((6, 4)),
        ..series(label, TRUTH, t, y)
    }
}

fn difference(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// The figures of one scenario, from the runs it has. Controllers are drawn in a fixed order
/// (PD, NDO, USDE, MUDE, GMO), each with its colour and, in the tracking figures, its dash
/// pattern; the truth is a dashed black line drawn last, on top. `only`, if given, limits the
/// controllers drawn.
pub fn figures(r: &ScenarioResult, only: Option<&[ControllerKind]>) -> Vec<Figure> {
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
        .collect();
    runs.sort_by_key(|run| run.controller);
    let mut figs = Vec::new();
    if runs.is_empty() {
        return figs;
    }

    // Fig. 4: the disturbance, from the USDE run if there is one (it depends on the torque).
    let base = runs
        .iter()
        .find(|run| run.controller == ControllerKind::Usde)
        .copied()
        .unwrap_or(runs[0]);
    figs.push(Figure {
        stem: "fig4-disturbance".into(),
        x_label: "t [s]".into(),
        title: format!(
            "{name}: disturbance d (eqs. 28-30, plus additive), {} run",
            base.controller.label()
        ),
        cols: 1,
        panels: (0..joints)
            .map(|j| Panel {
                title: format!("joint {}", j + 1),
                y_label: format!("d{} [N m]", j + 1),
                range_from: 0.0,
                series: vec![series(
                    format!("d{}", j + 1),
                    TRUTH,
                    &base.trace.t,
                    &base.trace.d[j],
                )],
            })
            .collect(),
    });

    // Fig. 5: eps and the USDE's estimate.
    if let Some(u) = runs
        .iter()
        .find(|run| run.controller == ControllerKind::Usde)
    {
        let tr = &u.trace;
        let k = ControllerKind::Usde;
        let mut panels = Vec::new();
        for j in 0..joints {
            panels.push(Panel {
                title: format!("joint {}: eps = d - H and USDE estimate", j + 1),
                y_label: format!("eps{} [N m]", j + 1),
                range_from: 0.0,
                series: vec![
                    series("USDE eps_hat", color(k), &tr.t, &tr.estimate[j]),
                    truth("eps (true)", &tr.t, &tr.eps[j]),
                ],
            });
            panels.push(Panel {
                title: format!("joint {}: estimation error", j + 1),
                y_label: "eps_hat - eps [N m]".into(),
                range_from: settled,
                series: vec![series(
                    "USDE",
                    color(k),
                    &tr.t,
                    &difference(&tr.estimate[j], &tr.eps[j]),
                )],
            });
        }
        figs.push(Figure {
            stem: "fig5-lumped-estimate".into(),
            x_label: "t [s]".into(),
            title: format!("{name}: lumped dynamics eps and its USDE estimate (eq. 9)"),
            cols: 2,
            panels,
        });
    }

    // Fig. 6: d and the disturbance observers.
    let observers: Vec<&RunResult> = runs
        .iter()
        .filter(|run| {
            matches!(
                run.controller,
                ControllerKind::Mude | ControllerKind::Ndo | ControllerKind::Gmo
            )
        })
        .copied()
        .collect();
    if let Some(first) = observers.first() {
        let mut panels = Vec::new();
        for j in 0..joints {
            let mut est = Vec::new();
            let mut err = Vec::new();
            for run in &observers {
                let (k, tr) = (run.controller, &run.trace);
                // Solid lines here: estimates are noisy, and a dashed noisy line is neither
                // readable nor small (each of its segments is dashed on its own).
                est.push(series(
                    format!("{} d_hat", k.label()),
                    color(k),
                    &tr.t,
                    &tr.estimate[j],
                ));
                err.push(series(
                    k.label(),
                    color(k),
                    &tr.t,
                    &difference(&tr.estimate[j], &tr.d[j]),
                ));
            }
            est.push(truth(
                format!("d (true, {} run)", first.controller.label()),
                &first.trace.t,
                &first.trace.d[j],
            ));
            panels.push(Panel {
                title: format!("joint {}: d and its estimates", j + 1),
                y_label: format!("d{} [N m]", j + 1),
                range_from: 0.0,
                series: est,
            });
            panels.push(Panel {
                title: format!("joint {}: estimation errors", j + 1),
                y_label: "d_hat - d [N m]".into(),
                range_from: settled,
                series: err,
            });
        }
        figs.push(Figure {
            stem: "fig6-disturbance-estimate".into(),
            x_label: "t [s]".into(),
            title: format!("{name}: disturbance d and its MUDE (eq. 20), NDO and GMO estimates"),
            cols: 2,
            panels,
        });
    }

    // Figs. 7 and 8: tracking; fig. 8 beside each joint's errors the last half without PD
    // (whose error would set the scale), so that the estimators can be compared.
    let estimators: Vec<&RunResult> = runs
        .iter()
        .filter(|run| run.controller != ControllerKind::Pd)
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
        q.push(truth("q_d", &t0.t, &t0.q_ref[j]));
        tracking.push(Panel {
            title: format!("joint {}", j + 1),
            y_label: format!("q{} [rad]", j + 1),
            range_from: 0.0,
            series: q,
        });
        errors.push(Panel {
            title: format!("joint {}", j + 1),
            y_label: format!("e{} = q{} - q_d{} [rad]", j + 1, j + 1, j + 1),
            range_from: settled,
            series: e,
        });
        if !estimators.is_empty() {
            let zoom = estimators
                .iter()
                .map(|run| {
                    let (k, tr) = (run.controller, &run.trace);
                    let from = tr.t.partition_point(|&t| t < late);
                    line(k, k.label(), &tr.t[from..], &tr.error(j)[from..])
                })
                .collect();
            errors.push(Panel {
                title: format!("joint {}: last half, without PD", j + 1),
                y_label: format!("e{} [rad]", j + 1),
                range_from: 0.0,
                series: zoom,
            });
        }
    }
    figs.push(Figure {
        stem: "fig7-tracking".into(),
        x_label: "t [s]".into(),
        title: format!("{name}: tracking, q against q_d"),
        cols: 1,
        panels: tracking,
    });
    figs.push(Figure {
        stem: "fig8-tracking-error".into(),
        x_label: "t [s]".into(),
        title: format!("{name}: tracking errors (right: the last half, without PD)"),
        cols: if estimators.is_empty() { 1 } else { 2 },
        panels: errors,
    });
    figs
}

/// Axis tick text: at most four significant digits, and never `-0`.
fn tick(v: &f64) -> String {
    let v = if v.abs() < 1e-12 { 0.0 } else { *v };
    if v != 0.0 && v.abs() < 1e-3 {
        return format!("{v:.1e}");
    }
    let s = format!("{:.4}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn size(fig: &Figure) -> (u32, u32) {
    let rows = fig.panels.len().div_ceil(fig.cols) as u32;
    (if fig.cols == 1 { 1000 } else { 1400 }, 60 + 330 * rows)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {}: {e}", fig.stem);
    root.fill(&WHITE).map_err(e)?;
    let body = root.titled(&fig.title, (FONT, 22)).map_err(e)?;
    let rows = fig.panels.len().div_ceil(fig.cols);
    let areas = body.split_evenly((rows, fig.cols));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        let band_points: Vec<(f64, f64)> = panel
            .series
            .iter()
            .flat_map(|s| s.band.iter().flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)]))
            .collect();
        let all = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .chain(band_points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &(x, y) in all {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                if x >= panel.range_from {
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if x0 >= x1 {
            (x0, x1) = (0.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.06).max(1e-9);
        if y0 > y1 {
            (y0, y1) = (-1.0, 1.0);
        }
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 16))
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(fig.x_label.as_str())
            .y_label_formatter(&tick)
            .x_label_formatter(&tick)
            .y_desc(panel.y_label.as_str())
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(e)?;
        for s in &panel.series {
            if !s.band.is_empty() {
                let outline: Vec<(f64, f64)> = s
                    .band
                    .iter()
                    .map(|&(x, _, hi)| (x, hi))
                    .chain(s.band.iter().rev().map(|&(x, lo, _)| (x, lo)))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        outline,
                        s.color.mix(0.18).filled(),
                    )))
                    .map_err(e)?;
            }
            // One pixel: plotters joins thick polylines with unlimited miters, which spike far
            // out of the panel at the sharp reversals of noisy (min-max decimated) signals.
            let style = s.color.stroke_width(1);
            let legend_color = s.color;
            let drawn = if let Some((dash, gap)) = s.dash {
                chart
                    .draw_series(DashedLineSeries::new(
                        s.points.iter().copied(),
                        dash,
                        gap,
                        style,
                    ))
                    .map_err(e)?
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), style))
                    .map_err(e)?
            };
            if !s.label.is_empty() {
                let dash = s.dash;
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    // The legend's sample shows the dash pattern: three strokes, touching for
                    // a solid line.
                    let style = legend_color.stroke_width(2);
                    let (d, g) = match dash {
                        None => (8, 0),
                        Some((d, g)) => (d.clamp(1, 8) as i32, g.clamp(2, 6) as i32),
                    };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (d, 0)], style)
                        + PathElement::new(vec![(d + g, 0), (2 * d + g, 0)], style)
                        + PathElement::new(vec![(2 * (d + g), 0), (3 * d + 2 * g, 0)], style)
                });
            }
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Renders one figure to an SVG file and a PNG file.
pub fn render(fig: &Figure, svg_path: &Path, png_path: &Path) -> Result<()> {
    let (w, h) = size(fig);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, fig)?;
    }
    write_file(svg_path, |out| out.write_all(svg.as_bytes()))?;
    let root = BitMapBackend::new(png_path, (w, h)).into_drawing_area();
    draw(&root, fig)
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
    let color = RGBColor(31, 119, 180);
    let panels = estimate
        .iter()
        .enumerate()
        .map(|(j, e)| {
            let mut series = vec![series(format!("{quantity}{}", j + 1), color, t, e)];
            if let (Some(th), Some(&t0), Some(&t1)) = (threshold, t.first(), t.last()) {
                for (label, y) in [(format!("±{th}"), th), (String::new(), -th)] {
                    series.push(Series {
                        label,
                        color: RGBColor(200, 40, 40),
                        dash: Some((6, 4)),
                        points: vec![(t0, y), (t1, y)],
                        band: Vec::new(),
                    });
                }
            }
            Panel {
                title: format!("joint {}", j + 1),
                y_label: format!("{quantity}{} [N m]", j + 1),
                range_from: f64::NEG_INFINITY,
                series,
            }
        })
        .collect();
    Figure {
        stem: "estimate".into(),
        x_label: "t [s]".into(),
        title,
        cols: 1,
        panels,
    }
}

/// One line of a sweep figure: the mean of a metric against a swept value, with its band (the
/// smallest and largest over seeds and the other axes).
pub struct SweepLine {
    pub controller: ControllerKind,
    /// `(value, mean, low, high)`, by value.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// The figure of one swept axis: a panel per metric, a line per controller.
pub fn sweep_figure(axis: &str, panels: Vec<(String, Vec<SweepLine>)>) -> Figure {
    Figure {
        stem: format!("sweep-{}", axis.replace(['[', ']'], "").replace('.', "-")),
        x_label: axis.to_string(),
        title: format!("sweep over {axis}: mean over joints, band over seeds and other axes"),
        cols: 1,
        panels: panels
            .into_iter()
            .map(|(metric, lines)| Panel {
                title: metric.clone(),
                y_label: metric,
                range_from: f64::NEG_INFINITY,
                series: lines
                    .into_iter()
                    .map(|l| Series {
                        label: l.controller.label().to_string(),
                        color: color(l.controller),
                        dash: None,
                        points: l.points.iter().map(|p| (p.0, p.1)).collect(),
                        band: l.points.iter().map(|p| (p.0, p.2, p.3)).collect(),
                    })
                    .collect(),
            })
            .collect(),
    }
}

/// The trade-off figure of `usde tune`: each panel a quantity against the tuned field, the
/// choice marked by a dashed vertical line.
pub fn tune_figure(
    param: &str,
    kind: ControllerKind,
    chosen: f64,
    panels: Vec<(String, Vec<(f64, f64)>)>,
) -> Figure {
    Figure {
        stem: "tune".into(),
        x_label: param.to_string(),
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
                    points: points.into_iter().filter(|p| p.1.is_finite()).collect(),
                    band: Vec::new(),
                }];
                if lo <= hi {
                    series.push(Series {
                        label: format!("{param} = {chosen:.4}"),
                        color: RGBColor(200, 40, 40),
                        dash: Some((6, 4)),
                        points: vec![(chosen, lo), (chosen, hi)],
                        band: Vec::new(),
                    });
                }
                Panel {
                    title: title.clone(),
                    y_label: title.split(',').next().unwrap_or("").to_string(),
                    range_from: f64::NEG_INFINITY,
                    series,
                }
            })
            .collect(),
    }
}
