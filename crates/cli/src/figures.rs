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
    dashed: bool,
    points: Vec<(f64, f64)>,
    /// A shaded band `(x, low, high)` under the line (empty for none).
    band: Vec<(f64, f64, f64)>,
}

pub struct Panel {
    title: String,
    y_label: String,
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
    let n = t.len().min(y.len());
    if n <= 2 * BUCKETS {
        return t.iter().copied().zip(y.iter().copied()).collect();
    }
    let size = n.div_ceil(BUCKETS);
    let mut out = Vec::with_capacity(2 * BUCKETS + 2);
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
        dashed: false,
        points: decimate(t, y),
        band: Vec::new(),
    }
}

fn difference(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

fn find<'a>(r: &'a ScenarioResult<'_>, kind: ControllerKind) -> Option<&'a RunResult> {
    r.runs.iter().find(|run| run.controller == kind)
}

/// The figures of one scenario, from the runs it has.
pub fn figures(r: &ScenarioResult) -> Vec<Figure> {
    let name = r.scenario.name();
    let joints = r.runs[0].trace.joints;
    let mut figs = Vec::new();

    // Fig. 4: the disturbance, from the USDE run if there is one (it depends on the torque).
    let base = find(r, ControllerKind::Usde).unwrap_or(&r.runs[0]);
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
    if let Some(u) = find(r, ControllerKind::Usde) {
        let tr = &u.trace;
        let mut panels = Vec::new();
        for j in 0..joints {
            panels.push(Panel {
                title: format!("joint {}: eps = d - H and USDE estimate", j + 1),
                y_label: format!("eps{} [N m]", j + 1),
                series: vec![
                    series("eps (true)", TRUTH, &tr.t, &tr.eps[j]),
                    series(
                        "USDE eps_hat",
                        color(ControllerKind::Usde),
                        &tr.t,
                        &tr.estimate[j],
                    ),
                ],
            });
            panels.push(Panel {
                title: format!("joint {}: estimation error", j + 1),
                y_label: "eps_hat - eps [N m]".into(),
                series: vec![series(
                    "USDE",
                    color(ControllerKind::Usde),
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
    let observers: Vec<&RunResult> = [
        ControllerKind::Mude,
        ControllerKind::Ndo,
        ControllerKind::Gmo,
    ]
    .into_iter()
    .filter_map(|k| find(r, k))
    .collect();
    if let Some(first) = observers.first() {
        let mut panels = Vec::new();
        for j in 0..joints {
            let mut est = vec![series(
                "d (true, MUDE run)",
                TRUTH,
                &first.trace.t,
                &first.trace.d[j],
            )];
            let mut err = Vec::new();
            for run in &observers {
                let (k, tr) = (run.controller, &run.trace);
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
            panels.push(Panel {
                title: format!("joint {}: d and its estimates", j + 1),
                y_label: format!("d{} [N m]", j + 1),
                series: est,
            });
            panels.push(Panel {
                title: format!("joint {}: estimation errors", j + 1),
                y_label: "d_hat - d [N m]".into(),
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

    // Figs. 7 and 8: tracking.
    let mut tracking = Vec::new();
    let mut errors = Vec::new();
    for j in 0..joints {
        let t0 = &r.runs[0].trace;
        let mut s = vec![Series {
            dashed: true,
            ..series("q_d", TRUTH, &t0.t, &t0.q_ref[j])
        }];
        let mut e = Vec::new();
        for run in &r.runs {
            let (k, tr) = (run.controller, &run.trace);
            s.push(series(k.label(), color(k), &tr.t, &tr.q[j]));
            e.push(series(k.label(), color(k), &tr.t, &tr.error(j)));
        }
        tracking.push(Panel {
            title: format!("joint {}", j + 1),
            y_label: format!("q{} [rad]", j + 1),
            series: s,
        });
        errors.push(Panel {
            title: format!("joint {}", j + 1),
            y_label: format!("e{} = q{} - q_d{} [rad]", j + 1, j + 1, j + 1),
            series: e,
        });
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
        title: format!("{name}: tracking errors"),
        cols: 1,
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
                y0 = y0.min(y);
                y1 = y1.max(y);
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
            let drawn = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, style))
                    .map_err(e)?
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), style))
                    .map_err(e)?
            };
            if !s.label.is_empty() {
                drawn.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], legend_color.stroke_width(2))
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
                        dashed: true,
                        points: vec![(t0, y), (t1, y)],
                        band: Vec::new(),
                    });
                }
            }
            Panel {
                title: format!("joint {}", j + 1),
                y_label: format!("{quantity}{} [N m]", j + 1),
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
                series: lines
                    .into_iter()
                    .map(|l| Series {
                        label: l.controller.label().to_string(),
                        color: color(l.controller),
                        dashed: false,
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
                    dashed: false,
                    points: points.into_iter().filter(|p| p.1.is_finite()).collect(),
                    band: Vec::new(),
                }];
                if lo <= hi {
                    series.push(Series {
                        label: format!("{param} = {chosen:.4}"),
                        color: RGBColor(200, 40, 40),
                        dashed: true,
                        points: vec![(chosen, lo), (chosen, hi)],
                        band: Vec::new(),
                    });
                }
                Panel {
                    title: title.clone(),
                    y_label: title.split(',').next().unwrap_or("").to_string(),
                    series,
                }
            })
            .collect(),
    }
}
