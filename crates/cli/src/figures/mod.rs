//! The figures, drawn with plotters into SVG and PNG. Text is rendered by plotters' pure-Rust
//! `ab_glyph` path with the DejaVu Sans font shipped in `assets/fonts`, so nothing depends on
//! the machine's font libraries.
//!
//! Each scenario gets the paper's figure set (Figs. 4 to 8 of section V):
//! `fig4-disturbance` (the disturbance `d`), `fig5-lumped-estimate` (`eps` and the USDE's
//! `eps_hat`), `fig6-disturbance-estimate` (`d` and the MUDE, NDO and GMO `d_hat`, with errors),
//! `fig7-tracking` (`q` against `q_d`) and `fig8-tracking-error` (`e = q - q_d`).
//!
//! `drawn.rs` says what each command's figures show (panels, series, labels); `render.rs` how a
//! [`Figure`] becomes SVG and PNG (axes, ticks, legend, markers, decimation). This module holds
//! the figure as data and each controller's colour and marker.

mod drawn;
mod encode;
pub mod html;
mod render;
pub mod view3d;

pub use drawn::*;
pub use render::{register_font, render};

use plotters::prelude::*;
use usde_core::estimator::Quantity;
use usde_sim::Kind;

pub(super) const TRUTH: RGBColor = RGBColor(0, 0, 0);

/// The colour of a figure with one series (the palette's blue, the USDE's).
pub(super) const SINGLE: RGBColor = RGBColor(31, 119, 180);

/// The controllers' colours, in the order of [`Kind::ALL`] (then around again).
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(127, 127, 127),
    RGBColor(230, 126, 34),
    SINGLE,
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
];

/// One colour per controller, the same in every figure (by its place in [`Kind::ALL`], so a new
/// kind gets one without an edit here).
pub(super) fn color(kind: Kind) -> RGBColor {
    PALETTE[kind.index() % PALETTE.len()]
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
    /// The x values where a run of this line ran away or diverged (kept out of its points and
    /// band): a red cross at the top of the panel each, and a legend entry saying so.
    unstable: Vec<f64>,
}

/// A marker shape: it tells lines apart without colour, and lines on top of each other show
/// every marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Marker {
    Triangle,
    Circle,
    Square,
    Cross,
}

/// Where a line's markers sit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Place {
    /// At [`MARKERS`] evenly spread x positions, shifted by this fraction of their spacing
    /// (so that lines on top of each other put theirs in different places).
    Spread(f64),
    /// On every point (a sweep's grid values), or spread as above past [`MAX_POINT_MARKERS`].
    Points,
}

/// Markers per line in the time plots.
pub(super) const MARKERS: usize = 12;

/// A line with more points than this gets spread markers instead of one on every point.
pub(super) const MAX_POINT_MARKERS: usize = 60;

pub struct Panel {
    title: String,
    y_label: String,
    /// The y-range is set by the points at `t >= range_from`. Earlier points off that range
    /// are not drawn (no line runs flat along the frame), and the caption says how far they go.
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

impl Panel {
    /// A panel of `series`, its y-range set by the points at `t >= range_from`.
    pub(super) fn new(
        title: String,
        y_label: String,
        range_from: f64,
        series: Vec<Series>,
    ) -> Self {
        Panel {
            title,
            y_label,
            range_from,
            series,
        }
    }

    /// Joint `j`'s panel (0-based; titled from 1) of `series`, its range from every point.
    pub(super) fn joint(j: usize, y_label: String, series: Vec<Series>) -> Self {
        Panel::new(
            format!("joint {}", j + 1),
            y_label,
            f64::NEG_INFINITY,
            series,
        )
    }
}

impl Figure {
    /// A figure over time (`t [s]`, linear axes) of `panels` in `cols` columns.
    pub(super) fn over_time(stem: &str, title: String, cols: usize, panels: Vec<Panel>) -> Self {
        Figure {
            stem: stem.into(),
            x_label: "t [s]".into(),
            log_x: false,
            log_y: false,
            title,
            cols,
            panels,
        }
    }
}

impl Series {
    /// A solid line through `points`: no markers, band or unstable runs.
    pub(super) fn line(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Series {
            label: label.into(),
            color,
            dash: None,
            marker: None,
            points,
            band: Vec::new(),
            unstable: Vec::new(),
        }
    }

    /// The same line dashed (6 px on, 4 off).
    pub(super) fn dashed(self) -> Self {
        Series {
            dash: Some((6, 4)),
            ..self
        }
    }
}

/// The line `y(t)`.
pub(super) fn series(label: impl Into<String>, color: RGBColor, t: &[f64], y: &[f64]) -> Series {
    series_of(label, color, t.len().min(y.len()), |i| (t[i], y[i]))
}

/// The line through the `n` points `at(i)`, decimated as it is made (computed points, such as
/// `-b(t)`, need no array of their own).
pub(super) fn series_of(
    label: impl Into<String>,
    color: RGBColor,
    n: usize,
    at: impl Fn(usize) -> (f64, f64),
) -> Series {
    Series::line(label, color, render::decimate_by(n, SERIES_BUCKETS, at))
}

/// Buckets a long series is decimated to when it is made ([`render::decimate_by`]): far more
/// than a figure's pixel columns or the page's chart columns, so that what is drawn does not
/// change, while a series of a 10^7-row log holds some 60,000 points, not 10^7.
pub(super) const SERIES_BUCKETS: usize = 20_000;

/// Each controller's marker and its place among the others' (PD's line has none), so that
/// lines on top of each other can still be told apart.
pub(super) fn marker(kind: Kind) -> Option<(Marker, Place)> {
    const SHAPES: [Marker; 4] = [
        Marker::Triangle,
        Marker::Circle,
        Marker::Square,
        Marker::Cross,
    ];
    let estimating: Vec<Kind> = Kind::ALL
        .into_iter()
        .filter(|k| k.quantity() != Quantity::Nothing)
        .collect();
    let rank = estimating.iter().position(|k| *k == kind)?;
    let place = (rank as f64 + 0.5) / estimating.len() as f64;
    Some((SHAPES[rank % SHAPES.len()], Place::Spread(place)))
}

/// At most this many buckets for a dashed line: each of its segments is dashed on its own, so a
/// noisy signal at full resolution would make megabytes of SVG.
pub(super) const DASHED_BUCKETS: usize = 250;

/// A controller's line: its colour and markers.
pub(super) fn line(kind: Kind, label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    Series {
        marker: marker(kind),
        ..series(label, color(kind), t, y)
    }
}

/// The truth: a dashed black line, drawn after (on top of) the estimates.
pub(super) fn truth(label: impl Into<String>, t: &[f64], y: &[f64]) -> Series {
    Series {
        dash: Some((6, 4)),
        ..series(label, TRUTH, t, y)
    }
}

pub(super) fn difference(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

#[cfg(test)]
mod tests {
    use super::render::*;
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
        // A gap stays a gap: a bucket with a NaN keeps one, in time order.
        let mut gap = points.clone();
        gap[555].1 = f64::NAN;
        let out = decimate(&gap, 100);
        assert_eq!(out.iter().filter(|p| p.1.is_nan()).count(), 1);
        assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
        // A series of a long log is decimated as it is made: its extremes kept, its size
        // bounded.
        let t: Vec<f64> = (0..1_000_000).map(|i| i as f64 * 1e-3).collect();
        let y: Vec<f64> = t.iter().map(|t| (t * 7.0).sin() * t).collect();
        let s = series("long", SINGLE, &t, &y);
        assert!(s.points.len() <= 3 * SERIES_BUCKETS, "{}", s.points.len());
        let max = y.iter().copied().fold(f64::MIN, f64::max);
        assert!(s.points.iter().any(|p| p.1 == max));
        assert_eq!(
            series("short", SINGLE, &t[..5000], &y[..5000]).points.len(),
            5000
        );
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

    fn panel(range_from: f64, series: Vec<Series>) -> Panel {
        Panel {
            title: "joint 1".into(),
            y_label: "e1 [rad]".into(),
            range_from,
            series,
        }
    }

    fn time() -> Vec<f64> {
        (0..=400).map(|i| i as f64 * 0.01).collect()
    }

    /// A start-up transient before `range_from` is not drawn along the frame: the line stops
    /// where it leaves the range and the caption says how far it went (and NaN is no value).
    #[test]
    fn what_the_range_cuts_is_not_drawn_and_the_caption_says_how_far_it_goes() {
        let t = time();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.5 {
                    -3.0 * (1.0 - t)
                } else {
                    0.1 * t.sin()
                }
            })
            .collect();
        let p = panel(1.0, vec![line(Kind::Usde, "USDE", &t, &y)]);
        let (_, range) = panel_ranges(&p, false);
        assert!(range.start > -0.2 && range.end < 0.2, "{range:?}");
        let runs = inside(&p.series[0].points, &range);
        assert_eq!(runs.len(), 1);
        assert!(runs[0].iter().all(|p| range.contains(&p.1)));
        assert_eq!(
            runs[0][0].0, 0.5,
            "the line starts where it enters the range"
        );
        assert_eq!(
            cut_note(&p, &range).as_deref(),
            Some("before t = 1 s, off the scale: down to -3")
        );
        // Nothing cut, nothing said.
        let whole = panel(f64::NEG_INFINITY, vec![line(Kind::Usde, "USDE", &t, &y)]);
        let (_, range) = panel_ranges(&whole, false);
        assert_eq!(cut_note(&whole, &range), None);
        assert_eq!(inside(&whole.series[0].points, &range).len(), 1);
        // A NaN ends a stretch: it is neither drawn nor joined across.
        let mut gap = y.clone();
        gap[200] = f64::NAN;
        assert_eq!(
            inside(&line(Kind::Usde, "", &t, &gap).points, &range).len(),
            2
        );
    }

    /// Values up to 1e308 (a log scaled by 1e308), equal values and lone points give finite
    /// ranges that are never empty, and the panel is drawn (the tick search on an infinitely
    /// wide range never ended).
    #[test]
    fn extreme_values_give_a_finite_range_and_a_drawing() {
        let t = time();
        let cases: Vec<Vec<f64>> = vec![
            t.iter()
                .map(|&t| if t < 2.0 { -1e308 } else { 1.7e308 })
                .collect(),
            t.iter().map(|&t| 1e300 * (t - 2.0)).collect(),
            vec![1e200; t.len()],
            vec![5e-320; t.len()],
            t.iter()
                .map(|&t| if t < 1.0 { f64::INFINITY } else { t })
                .collect(),
        ];
        for y in &cases {
            for (x, log) in [
                (t.clone(), false),
                (t.clone(), true),
                (vec![3e160; t.len()], false),
            ] {
                let p = panel(0.0, vec![line(Kind::Usde, "USDE", &x, y)]);
                let (xr, yr) = panel_ranges(&p, log);
                for r in [&xr, &yr] {
                    assert!(
                        r.start.is_finite() && r.end.is_finite() && r.start < r.end,
                        "{r:?}"
                    );
                    assert!((r.end - r.start).is_finite(), "{r:?}");
                }
                let mut fig = Figure::over_time("extreme", "extreme".into(), 1, vec![p]);
                fig.log_y = log;
                register_font().unwrap();
                let mut svg = String::new();
                {
                    let root = plotters::prelude::SVGBackend::with_string(&mut svg, (400, 300))
                        .into_drawing_area();
                    draw(&root, &fig).unwrap();
                }
                assert!(svg.contains("<svg"));
            }
        }
    }

    /// Lines within a pixel of each other are named so in the legend (the later one "= the
    /// earlier"); a line a little further off is not; the truth keeps its label.
    #[test]
    fn lines_on_top_of_each_other_say_so_in_the_legend() {
        let t = time();
        let a: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let b: Vec<f64> = a.iter().map(|x| x + 0.003).collect();
        let c: Vec<f64> = a.iter().map(|x| x + 0.05).collect();
        let p = panel(
            0.0,
            vec![
                line(Kind::Usde, "USDE", &t, &a),
                line(Kind::Mude, "MUDE", &t, &b),
                line(Kind::Gmo, "GMO", &t, &c),
                truth("d (true)", &t, &a),
            ],
        );
        let (_, range) = panel_ranges(&p, false);
        assert_eq!(
            legend_labels(&p, &range),
            ["USDE", "MUDE = USDE", "GMO", "d (true)"]
        );
        // Before `range_from` they may differ (the clipped transient).
        let mut early = b.clone();
        early[10] += 1.0;
        let q = panel(
            0.5,
            vec![
                line(Kind::Usde, "USDE", &t, &a),
                line(Kind::Mude, "MUDE", &t, &early),
            ],
        );
        assert_eq!(legend_labels(&q, &range)[1], "MUDE = USDE");
        // A NaN where the other has a number is a difference.
        early[300] = f64::NAN;
        let q = panel(
            0.5,
            vec![
                line(Kind::Usde, "USDE", &t, &a),
                line(Kind::Mude, "MUDE", &t, &early),
            ],
        );
        assert_eq!(legend_labels(&q, &range)[1], "MUDE");
    }

    /// A chattering estimate is drawn first, beneath the smooth ones, and the truth last.
    #[test]
    fn noisy_lines_are_drawn_beneath_and_the_truth_on_top() {
        let t = time();
        let smooth: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let noisy: Vec<f64> = smooth
            .iter()
            .enumerate()
            .map(|(i, x)| x + if i % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        let p = panel(
            0.0,
            vec![
                truth("d", &t, &smooth),
                line(Kind::Mude, "MUDE", &t, &smooth),
                line(Kind::Ndo, "NDO", &t, &noisy),
            ],
        );
        assert_eq!(draw_order(&p), [2, 1, 0]);
        assert!(roughness(&p.series[2].points) > 50.0 * roughness(&p.series[1].points));
    }
}
