//! The figures, drawn with plotters into SVG and PNG. Text is rendered by plotters' pure-Rust
//! `ab_glyph` path with the DejaVu Sans font shipped in `assets/fonts`, so nothing depends on
//! the machine's font libraries.
//!
//! Each scenario gets the paper's figure set (Figs. 4 to 8 of section V):
//! `fig4-disturbance` (the disturbance `d`), `fig5-lumped-estimate` (`eps` and the USDE's
//! `eps_hat`), `fig6-disturbance-estimate` (`d` and the MUDE, NDO and GMO `d_hat`, with errors),
//! `fig7-tracking` (`q` against `q_d`) and `fig8-tracking-error` (`e = q - q_d`).

use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use usde_sim::{Kind, RunResult};

use std::path::Path;

use crate::jobs::ScenarioResult;
use crate::output::write_file;

const FONT: &str = "sans-serif";
static DEJAVU: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
const TRUTH: RGBColor = RGBColor(0, 0, 0);

/// Registers the shipped font with plotters; call once before drawing.
pub fn register_font() -> Result<()> {
    plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU)
        .map_err(|_| anyhow!("the shipped font assets/fonts/DejaVuSans.ttf is not a valid font"))
}

/// One colour per controller, the same in every figure.
fn color(kind: Kind) -> RGBColor {
    match kind {
        Kind::Pd => RGBColor(127, 127, 127),
        Kind::Ndo => RGBColor(230, 126, 34),
        Kind::Usde => RGBColor(31, 119, 180),
        Kind::Mude => RGBColor(44, 160, 44),
        Kind::Gmo => RGBColor(148, 103, 189),
    }
}

pub struct Series {
    label: String,
    color: RGBColor,
    /// Dash length and gap [px], or a solid line.
    dash: Option<(u32, u32)>,
    /// Markers on the line, and where.
    marker: Option<(Marker, Place)>,
    points: Vec<(f64, f64)>,
    /// A shaded band `(x, low, high)` under the line (empty for none).
    band: Vec<(f64, f64, f64)>,
}

/// A marker shape: it tells lines apart without colour, and lines on top of each other show
/// every marker.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Marker {
    Triangle,
    Circle,
    Square,
    Cross,
}

/// Where a line's markers sit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    /// At [`MARKERS`] evenly spread x positions, shifted by this fraction of their spacing
    /// (so that lines on top of each other put theirs in different places).
    Spread(f64),
    /// On every point (a sweep's grid values), or spread as above past [`MAX_POINT_MARKERS`].
    Points,
}

/// Markers per line in the time plots.
const MARKERS: usize = 12;

/// A line with more points than this gets spread markers instead of one on every point.
const MAX_POINT_MARKERS: usize = 60;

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
    /// A log-scale x axis (for positive values spanning decades).
    log_x: bool,
    /// A log-scale y axis (for counts spanning decades; the y range then starts at the
    /// smallest positive value).
    log_y: bool,
    title: String,
    cols: usize,
    panels: Vec<Panel>,
}

/// Min-max decimation into `buckets` buckets of equal sample count: keeps the extremes of each
/// bucket in time order, so peaks survive. With a bucket per pixel column the drawn line looks
/// the same as the full one.
fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= 2 * buckets.max(1) {
        return points.to_vec();
    }
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for bucket in points.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in bucket.iter().enumerate() {
            if p.1 < bucket[lo].1 {
                lo = i;
            }
            if p.1 > bucket[hi].1 {
                hi = i;
            }
        }
        out.push(bucket[lo.min(hi)]);
        if lo != hi {
            out.push(bucket[lo.max(hi)]);
        }
    }
    out
}

fn series(label: impl Into<String>, color: RGBColor, t: &[f64], y: &[f64]) -> Series {
    Series {
        label: label.into(),
        color,
        dash: None,
        marker: None,
        points: t.iter().copied().zip(y.iter().copied()).collect(),
        band: Vec::new(),
    }
}

/// Each controller's marker and its place among the others' (PD's line has none), so that
/// lines on top of each other can still be told apart.
fn marker(kind: Kind) -> Option<(Marker, Place)> {
    let (m, rank) = match kind {
        Kind::Pd => return None,
        Kind::Ndo => (Marker::Triangle, 0.0),
        Kind::Usde => (Marker::Circle, 1.0),
        Kind::Mude => (Marker::Square, 2.0),
        Kind::Gmo => (Marker::Cross, 3.0),
    };
    Some((m, Place::Spread((rank + 0.5) / 4.0)))
}

/// At most this many buckets for a dashed line: each of its segments is dashed on its own, so a
/// noisy signal at full resolution would make megabytes of SVG.
const DASHED_BUCKETS: usize = 250;

/// A controller's line: its colour and markers.
fn line(kind: Kind, label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    Series {
        marker: marker(kind),
        ..series(label, color(kind), t, y)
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
        .collect();
    runs.sort_by_key(|run| run.controller);
    let mut figs = Vec::new();
    if runs.is_empty() {
        return figs;
    }

    // Fig. 4: the disturbance, from the USDE run if there is one (it depends on the torque).
    let base = runs
        .iter()
        .find(|run| run.controller == Kind::Usde)
        .copied()
        .unwrap_or(runs[0]);
    figs.push(Figure {
        stem: "fig4-disturbance".into(),
        x_label: "t [s]".into(),
        log_x: false,
        log_y: false,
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
    if let Some(u) = runs.iter().find(|run| run.controller == Kind::Usde) {
        let tr = &u.trace;
        let k = Kind::Usde;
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
            log_x: false,
            log_y: false,
            title: format!("{name}: lumped dynamics eps and its USDE estimate (eq. 9)"),
            cols: 2,
            panels,
        });
    }

    // Fig. 6: d and the disturbance observers.
    let observers: Vec<&RunResult> = runs
        .iter()
        .filter(|run| matches!(run.controller, Kind::Mude | Kind::Ndo | Kind::Gmo))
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
            log_x: false,
            log_y: false,
            title: format!("{name}: disturbance d and its MUDE (eq. 20), NDO and GMO estimates"),
            cols: 2,
            panels,
        });
    }

    // Figs. 7 and 8: tracking; fig. 8 beside each joint's errors the last half without PD
    // (whose error would set the scale), so that the estimators can be compared.
    let estimators: Vec<&RunResult> = runs
        .iter()
        .filter(|run| run.controller != Kind::Pd)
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
        log_x: false,
        log_y: false,
        title: format!("{name}: tracking, q against q_d"),
        cols: 1,
        panels: tracking,
    });
    figs.push(Figure {
        stem: "fig8-tracking-error".into(),
        x_label: "t [s]".into(),
        log_x: false,
        log_y: false,
        title: format!("{name}: tracking errors (right: the last half, without PD)"),
        cols: if estimators.is_empty() { 1 } else { 2 },
        panels: errors,
    });
    figs
}

/// Axis tick text, one style per axis so that its ticks read alike: scientific (three
/// significant digits) when the axis lies within ±0.01 or reaches 1e5, or when a log axis
/// starts below 0.001; else decimals with at most four places. Never `-0`.
fn ticks(lo: f64, hi: f64, log: bool) -> impl Fn(&f64) -> String {
    let scale = lo.abs().max(hi.abs());
    let scientific = !(1e-2..1e5).contains(&scale) || (log && lo > 0.0 && lo < 1e-3);
    move |v: &f64| {
        let v = if v.abs() <= 1e-9 * scale { 0.0 } else { *v };
        if v == 0.0 {
            return "0".into();
        }
        if scientific {
            let s = format!("{v:.2e}");
            let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            return format!("{mantissa}e{exponent}");
        }
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Width of the legend column right of each panel [px].
const LEGEND_WIDTH: u32 = 190;

fn size(fig: &Figure) -> (u32, u32) {
    let rows = fig.panels.len().div_ceil(fig.cols) as u32;
    (if fig.cols == 1 { 1000 } else { 1500 }, 60 + 330 * rows)
}

/// The sample of a line in a legend: three strokes in its dash pattern (touching for a solid
/// line), starting at `(x, y)`.
fn legend_sample(
    x: i32,
    y: i32,
    color: RGBColor,
    dash: Option<(u32, u32)>,
) -> [PathElement<(i32, i32)>; 3] {
    let style = color.stroke_width(2);
    let (d, g) = match dash {
        None => (8, 0),
        Some((d, g)) => (d.clamp(1, 8) as i32, g.clamp(2, 6) as i32),
    };
    [0, 1, 2].map(|i| {
        let x0 = x + i * (d + g);
        PathElement::new(vec![(x0, y), (x0 + d, y)], style)
    })
}

/// Draws one marker at `at`, in the coordinates of `area` (the data's or the pixels').
fn draw_marker<DB, CT>(
    area: &DrawingArea<DB, CT>,
    marker: Marker,
    at: CT::From,
    color: RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend,
    CT: CoordTranslate,
    CT::From: Clone,
{
    let filled = color.filled();
    let stroke = color.stroke_width(2);
    match marker {
        Marker::Triangle => area.draw(&TriangleMarker::new(at, 5, filled)),
        Marker::Circle => area.draw(&Circle::new(at, 4, filled)),
        Marker::Square => {
            area.draw(&(EmptyElement::at(at) + Rectangle::new([(-4, -4), (4, 4)], filled)))
        }
        Marker::Cross => area.draw(&Cross::new(at, 4, stroke)),
    }
}

/// Where a line's markers go: `MARKERS` points spread evenly over the x range (each the line's
/// first point at or after its x), or every point of a line of at most `MAX_POINT_MARKERS`.
fn marker_points(points: &[(f64, f64)], place: Place) -> Vec<(f64, f64)> {
    match place {
        Place::Points if points.len() <= MAX_POINT_MARKERS => points.to_vec(),
        Place::Points => marker_points(points, Place::Spread(0.5)),
        Place::Spread(shift) => {
            let (Some(first), Some(last)) = (points.first(), points.last()) else {
                return Vec::new();
            };
            let span = last.0 - first.0;
            (0..MARKERS)
                .filter_map(|i| {
                    let x = first.0 + span * (i as f64 + shift) / MARKERS as f64;
                    points.get(points.partition_point(|p| p.0 < x)).copied()
                })
                .filter(|p| p.1.is_finite())
                .collect()
        }
    }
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
        // The legend sits in its own column, outside the data.
        let width = area.dim_in_pixel().0;
        let (plot, legend) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
        let (x, y) = panel_ranges(panel, fig.log_y);
        let log = |r: &std::ops::Range<f64>| {
            let (bold, light) = log_ticks(r.start, r.end);
            r.clone()
                .log_scale()
                .with_key_points(bold)
                .with_light_points(light)
        };
        match (fig.log_x && x.start > 0.0, fig.log_y && y.start > 0.0) {
            (true, true) => draw_panel(&plot, fig, panel, log(&x), &x, log(&y), &y)?,
            (true, false) => draw_panel(&plot, fig, panel, log(&x), &x, y.clone(), &y)?,
            (false, true) => draw_panel(&plot, fig, panel, x.clone(), &x, log(&y), &y)?,
            (false, false) => draw_panel(&plot, fig, panel, x.clone(), &x, y.clone(), &y)?,
        }
        let labelled = panel.series.iter().filter(|s| !s.label.is_empty());
        for (i, s) in labelled.enumerate() {
            let y = 40 + 20 * i as i32;
            for stroke in legend_sample(4, y, s.color, s.dash) {
                legend.draw(&stroke).map_err(e)?;
            }
            if let Some((m, _)) = s.marker {
                draw_marker(&legend, m, (17, y), s.color).map_err(e)?;
            }
            let text = (FONT, 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            legend
                .draw(&Text::new(s.label.as_str(), (40, y), text))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Ticks for a log axis over `[lo, hi]` (positive): labelled at 1, 2 and 5 times the powers
/// of ten, light grid lines at the other whole multiples.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    let first = lo.log10().floor() as i32;
    let last = hi.log10().ceil() as i32;
    for e in first..=last {
        for m in 1..10 {
            let v = f64::from(m) * 10f64.powi(e);
            // A relative tolerance keeps the ends that rounding puts just outside.
            if v < lo * (1.0 - 1e-9) || v > hi * (1.0 + 1e-9) {
                continue;
            }
            if matches!(m, 1 | 2 | 5) {
                bold.push(v);
            } else {
                light.push(v);
            }
        }
    }
    (bold, light)
}

/// The x range of a panel's points, and the y range of those at `t >= range_from` padded by 6 %
/// (on a log y axis: of the positive ones, from the smallest to 1.5 times the largest).
fn panel_ranges(panel: &Panel, log_y: bool) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let bands = panel
        .series
        .iter()
        .flat_map(|s| s.band.iter().flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)]));
    let all = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(bands);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all {
        if x.is_finite() && y.is_finite() {
            x0 = x0.min(x);
            x1 = x1.max(x);
            if x >= panel.range_from && (!log_y || y > 0.0) {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 >= x1 {
        (x0, x1) = (0.0, 1.0);
    }
    if log_y && y0 <= y1 {
        return (x0..x1, y0..(y1 * 1.5).max(y0 * 10.0));
    }
    let pad = ((y1 - y0) * 0.06).max(1e-9);
    if y0 > y1 {
        (y0, y1) = (-1.0, 1.0);
    }
    (x0..x1, (y0 - pad)..(y1 + pad))
}

/// One panel's chart: axes, mesh and lines (decimated to the plot's pixel columns), on a linear
/// or a log x axis.
#[allow(clippy::too_many_arguments)]
fn draw_panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    panel: &Panel,
    x: X,
    x_span: &std::ops::Range<f64>,
    y: Y,
    y_span: &std::ops::Range<f64>,
) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing {}: {e}", fig.stem);
    let y_ticks = ticks(y_span.start, y_span.end, fig.log_y);
    let x_ticks = ticks(x_span.start, x_span.end, fig.log_x);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x, y)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_label_formatter(&y_ticks)
        .x_label_formatter(&x_ticks)
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .light_line_style(RGBColor(235, 235, 235))
        .max_light_lines(2)
        .draw()
        .map_err(e)?;
    let columns = chart.plotting_area().dim_in_pixel().0 as usize;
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
        if let Some((dash, gap)) = s.dash {
            let points = decimate(&s.points, columns.min(DASHED_BUCKETS));
            chart
                .draw_series(DashedLineSeries::new(points, dash, gap, style))
                .map_err(e)?;
        } else {
            let points = decimate(&s.points, columns);
            chart
                .draw_series(LineSeries::new(points, style))
                .map_err(e)?;
        }
        if let Some((m, place)) = s.marker {
            for p in marker_points(&s.points, place) {
                draw_marker(chart.plotting_area(), m, p, s.color).map_err(e)?;
            }
        }
    }
    Ok(())
}

/// Renders one figure to an SVG file and a PNG file. The PNG is encoded with adaptive row
/// filters: on these line drawings that makes it a third of plotters' own encoder's size.
pub fn render(fig: &Figure, svg_path: &Path, png_path: &Path) -> Result<()> {
    let (w, h) = size(fig);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        draw(&root, fig)?;
    }
    write_file(svg_path, |out| out.write_all(svg.as_bytes()))?;
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, fig)?;
    }
    write_file(png_path, |out| {
        let mut png = png::Encoder::new(out, w, h);
        png.set_color(png::ColorType::Rgb);
        png.set_depth(png::BitDepth::Eight);
        png.set_compression(png::Compression::Default);
        png.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = png.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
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
                        marker: None,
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
        log_x: false,
        log_y: false,
        title,
        cols: 1,
        panels,
    }
}

/// One line of a sweep figure: the mean of a metric against a swept value, with its band (the
/// smallest and largest over seeds and the other axes).
pub struct SweepLine {
    pub controller: Kind,
    /// `(value, mean, low, high)`, by value.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// The figure of one swept axis: a panel per metric, a line per controller.
pub fn sweep_figure(axis: &str, log_x: bool, panels: Vec<(String, Vec<SweepLine>)>) -> Figure {
    Figure {
        stem: format!("sweep-{}", axis.replace(['[', ']'], "").replace('.', "-")),
        x_label: axis.to_string(),
        log_x,
        log_y: false,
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
                        marker: marker(l.controller).map(|(m, _)| (m, Place::Points)),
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
                }];
                if lo <= hi {
                    series.push(Series {
                        label: format!("{param} = {chosen:.4}"),
                        color: RGBColor(200, 40, 40),
                        dash: Some((6, 4)),
                        marker: None,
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
    let blue = RGBColor(31, 119, 180);
    let marks = [
        RGBColor(90, 90, 90),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(200, 40, 40),
        RGBColor(0, 0, 0),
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
            let mut series = vec![Series {
                label: "ticks per bin".into(),
                color: blue,
                dash: None,
                marker: None,
                points: outline,
                band: Vec::new(),
            }];
            for (i, (label, x)) in p.marks.into_iter().enumerate() {
                series.push(Series {
                    label,
                    color: marks[i % marks.len()],
                    dash: Some((6, 4)),
                    marker: None,
                    points: vec![(x, floor), (x, top)],
                    band: Vec::new(),
                });
            }
            Panel {
                title: p.title,
                y_label: "ticks".into(),
                range_from: f64::NEG_INFINITY,
                series,
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_each_buckets_extremes_in_time_order() {
        let points: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64, ((i * 7919) % 101) as f64))
            .collect();
        let out = decimate(&points, 100);
        assert!(out.len() <= 200 && out.len() >= 100, "{}", out.len());
        assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
        for bucket in points.chunks(10) {
            let kept: Vec<_> = out
                .iter()
                .filter(|p| p.0 >= bucket[0].0 && p.0 <= bucket[9].0)
                .collect();
            let lo = bucket.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = bucket.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            assert!(kept.iter().any(|p| p.1 == lo) && kept.iter().any(|p| p.1 == hi));
        }
        // Few points are kept as they are.
        assert_eq!(decimate(&points[..150], 100), points[..150].to_vec());
    }

    #[test]
    fn an_axis_writes_its_ticks_in_one_style() {
        let small = ticks(-0.008, 0.0006, false);
        let text: Vec<String> = [-0.0075, -0.001, -5e-4, 0.0, 1e-15, 5e-4]
            .iter()
            .map(&small)
            .collect();
        assert_eq!(text, ["-7.5e-3", "-1e-3", "-5e-4", "0", "0", "5e-4"]);
        let plain = ticks(-0.15, 0.06, false);
        let text: Vec<String> = [-0.15, -0.0125, 0.0, 0.05, -0.0]
            .iter()
            .map(&plain)
            .collect();
        assert_eq!(text, ["-0.15", "-0.0125", "0", "0.05", "0"]);
        assert_eq!(ticks(0.0, 2e5, false)(&1.5e5), "1.5e5");
        assert_eq!(ticks(1e-4, 0.1, true)(&0.05), "5e-2");
        assert_eq!(ticks(0.003, 0.3, true)(&0.005), "0.005");
    }

    #[test]
    fn log_ticks_are_one_two_five_per_decade_within_the_range() {
        let (bold, light) = log_ticks(0.003, 0.3);
        assert_eq!(bold, [0.005, 0.01, 0.02, 0.05, 0.1, 0.2]);
        assert_eq!(light.len(), 6 + 6 + 1, "{light:?}");
        assert!(light[0] == 0.003 && (light[12] - 0.3).abs() < 1e-15);
        // The ends count when rounding puts them a hair outside.
        let (bold, _) = log_ticks(0.1 * (1.0 + 1e-12), 1.0 * (1.0 - 1e-12));
        assert_eq!(bold, [0.1, 0.2, 0.5, 1.0]);
    }

    #[test]
    fn markers_spread_over_the_line_and_shift_per_controller() {
        let points: Vec<(f64, f64)> = (0..=1200).map(|i| (i as f64 / 100.0, 0.0)).collect();
        let at = |k| match marker(k) {
            Some((_, place)) => marker_points(&points, place),
            None => Vec::new(),
        };
        let (ndo, usde) = (at(Kind::Ndo), at(Kind::Usde));
        assert_eq!((ndo.len(), usde.len()), (MARKERS, MARKERS));
        // The first sample at or after an eighth and three eighths of the spacing (1 s).
        assert_eq!((ndo[0].0, usde[0].0), (0.13, 0.38));
        assert!(ndo.iter().zip(&usde).all(|(a, b)| a.0 < b.0));
        assert!(at(Kind::Pd).is_empty());
        assert_eq!(
            marker_points(&points[..3], Place::Points),
            points[..3].to_vec()
        );
    }
}
