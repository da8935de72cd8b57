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
mod render;

pub use drawn::*;
pub use render::{register_font, render};

use plotters::prelude::*;
use usde_core::estimator::Quantity;
use usde_sim::Kind;

pub(super) const TRUTH: RGBColor = RGBColor(0, 0, 0);

/// The controllers' colours, in the order of [`Kind::ALL`] (then around again).
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(127, 127, 127),
    RGBColor(230, 126, 34),
    RGBColor(31, 119, 180),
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

pub(super) fn series(label: impl Into<String>, color: RGBColor, t: &[f64], y: &[f64]) -> Series {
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
