//! The clearance of a collision-checked run over time: `{name}_clearance.png` / `.svg`.
//! The plan's least clearance per sample (mm, the signed distance of the link capsules to
//! the obstacles and between non-adjacent links), the `min_clearance` it must keep, the
//! contact line (0 mm) and, optionally, another plan's clearance for comparison (e.g. the
//! obstacle-free plan of the same path, measured against the same obstacles).

use super::figures::{knot_markers, File};
use super::{LineChart, Series};
use crate::error::Result;
use plotters::style::RGBColor;

/// One clearance curve: legend text and (t s, clearance mm) points.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceCurve {
    /// Legend text.
    pub label: String,
    /// (t in s, least clearance in mm) per sample.
    pub points: Vec<(f64, f64)>,
}

/// The chart: `curves` (the plan first), the `min_clearance` line (red), the contact line
/// (0 mm, grey) and the waypoint markers at `knots`. The legend is below the data.
#[must_use]
pub fn clearance_chart(
    name: &str,
    curves: &[ClearanceCurve],
    min_clearance: f64,
    knots: &[f64],
) -> LineChart {
    let (t0, t1) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), t| {
            (a.min(t), b.max(t))
        });
    let mut chart = LineChart::new(
        format!("{name}: least clearance of the arm along the path"),
        "t (s)",
        "clearance (mm)",
    );
    let palette = [RGBColor(31, 119, 180), RGBColor(255, 127, 14)];
    for (k, c) in curves.iter().enumerate() {
        let mut s = Series::line(c.label.clone(), c.points.clone());
        if let Some(&color) = palette.get(k) {
            s = s.with_color(color);
        }
        chart = chart.with_series(s);
    }
    if t0.is_finite() && t1.is_finite() {
        chart = chart
            .with_series(
                Series::line(
                    format!("min_clearance = {min_clearance} mm"),
                    vec![(t0, min_clearance), (t1, min_clearance)],
                )
                .with_color(RGBColor(214, 39, 40)),
            )
            .with_series(
                Series::line("contact (0 mm)", vec![(t0, 0.0), (t1, 0.0)])
                    .with_color(RGBColor(110, 110, 110))
                    .with_width(1),
            );
    }
    for m in knot_markers(knots) {
        chart = chart.with_marker(m);
    }
    chart
}

/// `{name}_clearance.png` and `.svg` of [`clearance_chart`], drawn in parallel.
pub fn clearance_files(
    name: &str,
    curves: &[ClearanceCurve],
    min_clearance: f64,
    knots: &[f64],
) -> Result<Vec<File>> {
    let chart = clearance_chart(name, curves, min_clearance, knots);
    super::png_and_svg(&format!("{name}_clearance"), &chart)
}

#[cfg(test)]
mod tests {
    use super::{clearance_chart, ClearanceCurve};

    #[test]
    fn the_chart_has_the_curves_the_minimum_and_the_contact_line() {
        let c = ClearanceCurve {
            label: "plan".into(),
            points: vec![(0.0, 3.0), (1.0, 1.5), (2.0, 4.0)],
        };
        let chart = clearance_chart("x", &[c], 1.0, &[0.0, 2.0]);
        assert_eq!(chart.series.len(), 3);
        assert_eq!(chart.series[1].points, vec![(0.0, 1.0), (2.0, 1.0)]);
        assert_eq!(chart.series[2].points, vec![(0.0, 0.0), (2.0, 0.0)]);
        assert_eq!(chart.y_label, "clearance (mm)");
        assert_eq!(chart.markers.len(), 2);
    }
}
