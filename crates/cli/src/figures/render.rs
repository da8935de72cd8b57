//! How a [`Figure`] is drawn with plotters into SVG and PNG: the shipped font, axes and ticks
//! (linear or log), the legend, markers, and min-max decimation of long series.

use anyhow::{anyhow, Result};
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use std::path::Path;

use crate::output::write_file;

use super::*;

pub(super) const FONT: &str = "sans-serif";

pub(super) static DEJAVU: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// Registers the shipped font with plotters; call once before drawing.
pub fn register_font() -> Result<()> {
    plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU)
        .map_err(|_| anyhow!("the shipped font assets/fonts/DejaVuSans.ttf is not a valid font"))
}

/// Min-max decimation into `buckets` buckets of equal sample count: keeps the extremes of each
/// bucket in time order, so peaks survive, and a bucket's first point without a value (NaN), so
/// that a gap stays a gap. With a bucket per pixel column the drawn line looks the same as the
/// full one.
pub(super) fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    decimate_by(points.len(), buckets, |i| points[i])
}

/// [`decimate`] of the `n` points `at(0)..at(n - 1)`, read where they are (a series of a long
/// log is decimated from its columns, never copied whole).
pub(super) fn decimate_by(
    n: usize,
    buckets: usize,
    at: impl Fn(usize) -> (f64, f64),
) -> Vec<(f64, f64)> {
    if n <= 2 * buckets.max(1) {
        return (0..n).map(at).collect();
    }
    let size = n.div_ceil(buckets);
    let mut out = Vec::with_capacity(3 * buckets + 3);
    for start in (0..n).step_by(size) {
        let end = (start + size).min(n);
        let (mut lo, mut hi, mut gap) = (None::<usize>, None::<usize>, None);
        for i in start..end {
            let y = at(i).1;
            if y.is_nan() {
                gap.get_or_insert(i);
                continue;
            }
            if lo.is_none_or(|l| y < at(l).1) {
                lo = Some(i);
            }
            if hi.is_none_or(|h| y > at(h).1) {
                hi = Some(i);
            }
        }
        let mut kept: Vec<usize> = [lo, hi, gap].into_iter().flatten().collect();
        kept.sort_unstable();
        kept.dedup();
        out.extend(kept.into_iter().map(&at));
    }
    out
}

/// Axis tick text, one style per axis so that its ticks read alike: scientific (three
/// significant digits) when the axis lies within ±0.01 or reaches 1e5, or when a log axis
/// starts below 0.001; else decimals with at most four places. Never `-0`.
pub(super) fn ticks(lo: f64, hi: f64, log: bool) -> impl Fn(&f64) -> String {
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
pub(super) const LEGEND_WIDTH: u32 = 190;

pub(super) fn size(fig: &Figure) -> (u32, u32) {
    let rows = fig.panels.len().div_ceil(fig.cols) as u32;
    (if fig.cols == 1 { 1000 } else { 1500 }, 60 + 330 * rows)
}

/// The sample of a line in a legend: three strokes in its dash pattern (touching for a solid
/// line), starting at `(x, y)`.
pub(super) fn legend_sample(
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
pub(super) fn draw_marker<DB, CT>(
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
pub(super) fn marker_points(points: &[(f64, f64)], place: Place) -> Vec<(f64, f64)> {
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

/// The colour of the crosses that mark where a sweep's run ran away or diverged.
pub(super) const UNSTABLE: RGBColor = RGBColor(214, 39, 40);

/// Two lines closer than this fraction of the panel's y range everywhere are drawn on top of
/// each other (it is about a pixel of a panel).
pub(super) const COINCIDE: f64 = 0.005;

/// Whether two lines have the same x values and are within `tol` of each other at every one
/// from `from` on (non-finite values must match).
pub(super) fn coincide(a: &[(f64, f64)], b: &[(f64, f64)], from: f64, tol: f64) -> bool {
    a.len() == b.len()
        && !a.is_empty()
        && a.iter().zip(b).all(|(p, q)| {
            p.0 == q.0
                && (p.0 < from
                    || (p.1 - q.1).abs() <= tol
                    || (!p.1.is_finite() && !q.1.is_finite()))
        })
}

/// Each line's legend text: its label, and for a line that lies on an earlier one within
/// [`COINCIDE`] of the y range `y` (so that only one of them can be seen), "label = earlier".
/// The truth (dashed) is left as it is.
pub(super) fn legend_labels(panel: &Panel, y: &std::ops::Range<f64>) -> Vec<String> {
    let tol = COINCIDE * (y.end - y.start);
    let series = &panel.series;
    (0..series.len())
        .map(|i| {
            let s = &series[i];
            if s.label.is_empty() || s.dash.is_some() {
                return s.label.clone();
            }
            let same: Vec<&str> = series[..i]
                .iter()
                .filter(|o| o.dash.is_none() && !o.label.is_empty())
                .filter(|o| coincide(&o.points, &s.points, panel.range_from, tol))
                .map(|o| o.label.as_str())
                .collect();
            match same.first() {
                Some(first) => format!("{} = {first}", s.label),
                None => s.label.clone(),
            }
        })
        .collect()
}

/// How much a line moves from one point to the next, on average: the noisy lines are drawn
/// first, beneath the smooth ones.
pub(super) fn roughness(points: &[(f64, f64)]) -> f64 {
    let steps = points
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .filter(|d| d.is_finite());
    let (sum, n) = steps.fold((0.0, 0usize), |(s, n), d| (s + d, n + 1));
    if n == 0 {
        0.0
    } else {
        sum / n as f64
    }
}

/// The order a panel's lines are drawn in: solid lines from the roughest to the smoothest (so a
/// chattering estimate lies beneath the others), then the dashed ones (the truth) on top.
pub(super) fn draw_order(panel: &Panel) -> Vec<usize> {
    let mut order: Vec<usize> = (0..panel.series.len()).collect();
    let rough: Vec<f64> = panel.series.iter().map(|s| roughness(&s.points)).collect();
    order.sort_by(|&a, &b| {
        let (sa, sb) = (&panel.series[a], &panel.series[b]);
        sa.dash
            .is_some()
            .cmp(&sb.dash.is_some())
            .then(rough[b].total_cmp(&rough[a]))
    });
    order
}

/// The stretches of a line inside the y range `y`: a point off it ends a stretch, so that the
/// drawn line stops at the frame instead of running along it.
pub(super) fn inside(points: &[(f64, f64)], y: &std::ops::Range<f64>) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut run = Vec::new();
    for &p in points {
        if p.1 >= y.start && p.1 <= y.end {
            run.push(p);
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// The caption's note on what the y range leaves out: the points before `range_from` off the
/// range, as how far they reach ("before t = 1 s, off the scale: down to -0.31, up to 0.2").
pub(super) fn cut_note(panel: &Panel, y: &std::ops::Range<f64>) -> Option<String> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(x, v) in &s.points {
            if x < panel.range_from && v.is_finite() && !(y.start..=y.end).contains(&v) {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    if lo > hi {
        return None;
    }
    let text = ticks(lo.min(0.0), hi.max(0.0), false);
    let mut reach = Vec::new();
    if lo < y.start {
        reach.push(format!("down to {}", text(&lo)));
    }
    if hi > y.end {
        reach.push(format!("up to {}", text(&hi)));
    }
    Some(format!(
        "before t = {} s, off the scale: {}",
        panel.range_from,
        reach.join(", ")
    ))
}

pub(super) fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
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
        // (text, colour, a line sample in this dash pattern (or none), marker)
        let mut entries = Vec::new();
        for (s, label) in panel.series.iter().zip(legend_labels(panel, &y)) {
            if !label.is_empty() {
                entries.push((label, s.color, Some(s.dash), s.marker.map(|m| m.0)));
            }
        }
        for s in panel.series.iter().filter(|s| !s.unstable.is_empty()) {
            let text = format!("{}: ran away", s.label);
            entries.push((text, UNSTABLE, None, Some(Marker::Cross)));
        }
        for (i, (label, color, line, marker)) in entries.into_iter().enumerate() {
            let y = 40 + 20 * i as i32;
            if let Some(dash) = line {
                for stroke in legend_sample(4, y, color, dash) {
                    legend.draw(&stroke).map_err(e)?;
                }
            }
            if let Some(m) = marker {
                draw_marker(&legend, m, (17, y), color).map_err(e)?;
            }
            let text = (FONT, 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            legend
                .draw(&Text::new(label.as_str(), (40, y), text))
                .map_err(e)?;
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Ticks for a log axis over `[lo, hi]` (positive): labelled at 1, 2 and 5 times the powers
/// of ten, light grid lines at the other whole multiples.
pub(super) fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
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

/// The largest magnitude a panel's range takes in: a value beyond it is off the scale, as a
/// point outside the range is. Every difference of two values within it is finite, so that the
/// ticks can be counted (a range reaching 1e308 is infinitely wide and the tick search never
/// ends).
pub(super) const LARGEST: f64 = 1e150;

/// The x range of a panel's points, and the y range of those at `t >= range_from` padded by 6 %
/// (on a log y axis: of the positive ones, from the smallest to 1.5 times the largest). Only
/// values within [`LARGEST`] count; a range is never empty nor narrower than a billionth of its
/// magnitude.
pub(super) fn panel_ranges(
    panel: &Panel,
    log_y: bool,
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let bands = panel
        .series
        .iter()
        .flat_map(|s| s.band.iter().flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)]));
    let all = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(bands);
    let within = |v: f64| v.abs() <= LARGEST;
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all {
        if within(x) && within(y) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            if x >= panel.range_from && (!log_y || y > 0.0) {
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    let widen = |lo: f64, hi: f64| {
        let w = 1e-9 * lo.abs().max(hi.abs());
        (lo - w, hi + w)
    };
    if x0 > x1 {
        (x0, x1) = (0.0, 1.0);
    } else if x0 == x1 {
        (x0, x1) = widen(x0 - 0.5, x1 + 0.5);
    }
    if log_y && y0 <= y1 {
        return (x0..x1, y0..(y1 * 1.5).max(y0 * 10.0));
    }
    if y0 > y1 {
        (y0, y1) = (-1.0, 1.0);
    }
    let pad = ((y1 - y0) * 0.06).max(1e-9);
    let (y0, y1) = widen(y0 - pad, y1 + pad);
    (x0..x1, y0..y1)
}

/// One panel's chart: axes, mesh and lines (decimated to the plot's pixel columns), on a linear
/// or a log x axis.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_panel<DB, X, Y>(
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
    let caption = match cut_note(panel, y_span) {
        Some(note) => format!("{} ({note})", panel.title),
        None => panel.title.clone(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(&caption, (FONT, 16))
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
    for i in draw_order(panel) {
        let s = &panel.series[i];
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
        for run in inside(&s.points, y_span) {
            if let Some((dash, gap)) = s.dash {
                let points = decimate(&run, columns.min(DASHED_BUCKETS));
                chart
                    .draw_series(DashedLineSeries::new(points, dash, gap, style))
                    .map_err(e)?;
            } else {
                let points = decimate(&run, columns);
                chart
                    .draw_series(LineSeries::new(points, style))
                    .map_err(e)?;
            }
        }
        if let Some((m, place)) = s.marker {
            for p in marker_points(&s.points, place) {
                if y_span.contains(&p.1) {
                    draw_marker(chart.plotting_area(), m, p, s.color).map_err(e)?;
                }
            }
        }
        let top = y_span.end - 0.04 * (y_span.end - y_span.start);
        for &x in &s.unstable {
            draw_marker(chart.plotting_area(), Marker::Cross, (x, top), UNSTABLE).map_err(e)?;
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
