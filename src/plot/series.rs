//! Line charts: several named (x, y) series on one chart, with optional vertical marker
//! lines (e.g. predicted singular φ, waypoint times), and grids of such charts.
//!
//! ```no_run
//! use redres::plot::{self, LineChart, Series, VMarker};
//! let t: Vec<f64> = (0..=100).map(|i| i as f64).collect();
//! let chart = LineChart::new("Manipulability along the path", "t (s)", "ω (mm³)")
//!     .with_series(Series::line("ω", t.iter().map(|&x| (x, 1e4 + 10.0 * x)).collect()))
//!     .with_marker(VMarker::new(50.0, "waypoint"));
//! plot::save(&chart, std::path::Path::new("plots/omega")).unwrap();
//! ```

use super::{
    bold_grid_style, draw_err, grid_style, palette, text_style, Figure, DEFAULT_SIZE,
    LABEL_FONT_PX, LEGEND_FONT_PX, LINE_WIDTH, NOTE_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::chart::SeriesAnno;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::clip::{decimate, join_pieces, segments, Rect2};
pub use super::grid::ChartGrid;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A polyline; non-finite points break it into pieces.
    Line,
    /// Filled circles.
    Points,
    /// Both.
    LineAndPoints,
}

/// One named series of (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub name: String,
    /// The points, in drawing order. A point with a non-finite coordinate is skipped and
    /// breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Line, points or both.
    pub style: SeriesStyle,
    /// Colour; `None` takes the next colour of the palette.
    pub color: Option<RGBColor>,
    /// Line width (or point radius), px.
    pub width: u32,
}

impl Series {
    /// A line series in the next palette colour.
    #[must_use]
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.into(),
            points,
            style: SeriesStyle::Line,
            color: None,
            width: LINE_WIDTH,
        }
    }

    /// A point series in the next palette colour.
    #[must_use]
    pub fn points(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Series {
            style: SeriesStyle::Points,
            width: 5,
            ..Series::line(name, points)
        }
    }

    /// The same series in `color`.
    #[must_use]
    pub fn with_color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }

    /// The same series with line width (or point radius) `width` px.
    #[must_use]
    pub fn with_width(mut self, width: u32) -> Self {
        self.width = width.max(1);
        self
    }
}

/// A vertical line across the plot at `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct VMarker {
    /// Position on the x axis.
    pub x: f64,
    /// Legend text; markers sharing a label share one legend entry (empty: none).
    pub label: String,
    /// Colour; `None` is dark grey.
    pub color: Option<RGBColor>,
    /// Dashed (default) or solid.
    pub dashed: bool,
    /// Vertical extent in data units; `None` spans the whole y range.
    pub y_span: Option<(f64, f64)>,
    /// Text written beside the top of the line (e.g. its value), if any.
    pub note: Option<String>,
}

impl VMarker {
    /// A dashed dark-grey marker.
    #[must_use]
    pub fn new(x: f64, label: impl Into<String>) -> Self {
        VMarker {
            x,
            label: label.into(),
            color: None,
            dashed: true,
            y_span: None,
            note: None,
        }
    }

    /// The same marker spanning only y ∈ [lo, hi].
    #[must_use]
    pub fn with_y_span(mut self, lo: f64, hi: f64) -> Self {
        self.y_span = Some((lo, hi));
        self
    }

    /// The same marker with `note` written beside its top end.
    #[must_use]
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }

    /// The same marker in `color`.
    #[must_use]
    pub fn with_color(mut self, color: RGBColor) -> Self {
        self.color = Some(color);
        self
    }

    /// The same marker drawn solid.
    #[must_use]
    pub fn solid(mut self) -> Self {
        self.dashed = false;
        self
    }
}

/// A chart of several [`Series`] with [`VMarker`]s, labelled axes and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart {
    /// Title above the plot (empty: none).
    pub title: String,
    /// x-axis description, with unit, e.g. `"φ (rad)"`.
    pub x_label: String,
    /// y-axis description, with unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Vertical markers, drawn under the series.
    pub markers: Vec<VMarker>,
    /// x range; `None` fits the data and markers.
    pub x_range: Option<(f64, f64)>,
    /// y range; `None` fits the data with a 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// Legend position; `None` hides the legend.
    pub legend: Option<SeriesLabelPosition>,
    /// Size in pixels when drawn alone.
    pub size: (u32, u32),
}

impl LineChart {
    /// An empty chart with a title and axis descriptions, default size 1200×800 and the
    /// legend at the upper right.
    #[must_use]
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            x_range: None,
            y_range: None,
            legend: Some(SeriesLabelPosition::UpperRight),
            size: DEFAULT_SIZE,
        }
    }

    /// Add a series.
    #[must_use]
    pub fn with_series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Add a vertical marker.
    #[must_use]
    pub fn with_marker(mut self, m: VMarker) -> Self {
        self.markers.push(m);
        self
    }

    /// Fix the x range.
    #[must_use]
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range.
    #[must_use]
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Move (or, with `None`, hide) the legend.
    #[must_use]
    pub fn with_legend(mut self, pos: Option<SeriesLabelPosition>) -> Self {
        self.legend = pos;
        self
    }

    /// Set the size in pixels.
    #[must_use]
    pub fn with_size(mut self, w: u32, h: u32) -> Self {
        self.size = (w, h);
        self
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let finite = |(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
        let pts = || {
            self.series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| finite(p))
        };
        let fix = |lo: f64, hi: f64, pad: f64| -> (f64, f64) {
            if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                (0.0, 1.0)
            } else if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
                (lo - 1.0, hi + 1.0)
            } else {
                let m = (hi - lo) * pad;
                (lo - m, hi + m)
            }
        };
        let x = match self.x_range {
            Some((lo, hi)) => fix(lo, hi, 0.0),
            None => {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for &(x, _) in pts() {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
                for m in self.markers.iter().filter(|m| m.x.is_finite()) {
                    lo = lo.min(m.x);
                    hi = hi.max(m.x);
                }
                fix(lo, hi, 0.0)
            }
        };
        let y = match self.y_range {
            Some((lo, hi)) => fix(lo, hi, 0.0),
            None => {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for &(px, py) in pts() {
                    if px >= x.0 && px <= x.1 {
                        lo = lo.min(py);
                        hi = hi.max(py);
                    }
                }
                fix(lo, hi, 0.05)
            }
        };
        (x, y)
    }

    /// Draw this chart on `area` (any backend).
    pub fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let (area_w, area_h) = area.dim_in_pixel();
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(16)
            .margin_right(32)
            .x_label_area_size(LABEL_FONT_PX + TICK_FONT_PX + 30)
            .y_label_area_size(LABEL_FONT_PX + TICK_FONT_PX * 4 + 20);
        if !self.title.is_empty() {
            builder.caption(&self.title, text_style(TITLE_FONT_PX));
        }
        let mut chart = builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style(text_style(TICK_FONT_PX))
            .axis_desc_style(text_style(LABEL_FONT_PX))
            .light_line_style(grid_style())
            .bold_line_style(bold_grid_style())
            .axis_style(BLACK.stroke_width(2))
            .x_labels((area_w / 120).clamp(3, 12) as usize)
            .y_labels((area_h / 70).clamp(3, 10) as usize)
            .draw()
            .map_err(draw_err)?;

        // Markers first, so data lines stay on top.
        let seen_labels = self.draw_markers(&mut chart, ((x0, x1), (y0, y1)))?;
        let (width_px, _) = chart.plotting_area().dim_in_pixel();
        let rect = Rect2 { x0, x1, y0, y1 };
        for (i, s) in self.series.iter().enumerate() {
            draw_series(&mut chart, s, i, rect, width_px)?;
        }

        if let Some(pos) = self.legend.clone() {
            let any = self.series.iter().any(|s| !s.name.is_empty()) || !seen_labels.is_empty();
            if any {
                chart
                    .configure_series_labels()
                    .position(pos)
                    .margin(12)
                    .legend_area_size(40)
                    .label_font(text_style(LEGEND_FONT_PX))
                    .background_style(WHITE.mix(0.9))
                    .border_style(BLACK.mix(0.5))
                    .draw()
                    .map_err(draw_err)?;
            }
        }
        Ok(())
    }
}

/// The chart type every line chart draws on.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

impl LineChart {
    /// Draw the vertical markers within the x range; returns the legend labels used.
    fn draw_markers<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> std::result::Result<Vec<&str>, String> {
        let mut seen_labels: Vec<&str> = Vec::new();
        for m in self
            .markers
            .iter()
            .filter(|m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
        {
            let color = m.color.unwrap_or(RGBColor(60, 60, 60));
            let style = color.stroke_width(2);
            let (lo, hi) = match m.y_span {
                Some((a, b)) if a.is_finite() && b.is_finite() => (a.max(y0), b.min(y1)),
                _ => (y0, y1),
            };
            let pts = vec![(m.x, lo), (m.x, hi)];
            let anno = if m.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 12, 8, style))
                    .map_err(draw_err)?
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(draw_err)?
            };
            if !m.label.is_empty() && !seen_labels.contains(&m.label.as_str()) {
                seen_labels.push(m.label.as_str());
                let dashed = m.dashed;
                anno.label(m.label.as_str()).legend(move |(x, y)| {
                    let gap = if dashed { 8 } else { 0 };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (12, 0)], style)
                        + PathElement::new(vec![(12 + gap, 0), (32, 0)], style)
                });
            }
            if let Some(note) = &m.note {
                // Right of the line, or left of it near the right edge.
                let right_edge = m.x > x0 + 0.75 * (x1 - x0);
                let (pos, dx) = if right_edge {
                    (Pos::new(HPos::Right, VPos::Bottom), -6)
                } else {
                    (Pos::new(HPos::Left, VPos::Bottom), 6)
                };
                let font = text_style(NOTE_FONT_PX).color(&color).pos(pos);
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((m.x, hi)) + Text::new(note.clone(), (dx, -4), font),
                    ))
                    .map_err(draw_err)?;
            }
        }
        Ok(seen_labels)
    }
}

/// Draw series `s` (the `i`-th, for its default colour), clipped to `rect`, on a plot
/// area `width_px` wide.
fn draw_series<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    s: &Series,
    i: usize,
    rect: Rect2,
    width_px: u32,
) -> std::result::Result<(), String> {
    let (x0, x1) = (rect.x0, rect.x1);
    let color = s.color.unwrap_or_else(|| palette(i));
    let line_style = color.stroke_width(s.width);
    let mut labelled = s.name.is_empty();
    let draw_points = matches!(s.style, SeriesStyle::Points | SeriesStyle::LineAndPoints);
    if matches!(s.style, SeriesStyle::Line | SeriesStyle::LineAndPoints) {
        // Decimate to ≤ 4 points per pixel column (keeps spikes), clip to the
        // plot rectangle, and draw segment by segment (plotters' wide-stroke
        // polygoniser breaks on dense back-and-forth paths).
        let mut pieces: Vec<[(f64, f64); 2]> = Vec::new();
        for seg in segments(&s.points) {
            let dec = decimate(&seg, x0, x1, width_px.max(1));
            for w in dec.windows(2) {
                if let Some(c) = rect.clip(w[0], w[1]) {
                    pieces.push(c);
                }
            }
        }
        // Vector output strokes polylines itself: join the clipped pieces back
        // into runs. Raster output needs the pieces, with round joins.
        let vector = std::any::type_name::<DB>().contains("SVGBackend");
        let paths: Vec<Vec<(f64, f64)>> = if vector {
            join_pieces(&pieces)
        } else {
            if s.width >= 3 {
                // Round joins: a dot of the line's width at every vertex.
                let r = s.width / 2;
                chart
                    .draw_series(
                        pieces
                            .iter()
                            .map(|[a, _]| *a)
                            .chain(pieces.last().map(|[_, b]| *b))
                            .map(|p| Circle::new(p, r, color.filled())),
                    )
                    .map_err(draw_err)?;
            }
            pieces.iter().map(|[a, b]| vec![*a, *b]).collect()
        };
        let anno = chart
            .draw_series(paths.into_iter().map(|p| PathElement::new(p, line_style)))
            .map_err(draw_err)?;
        if !labelled {
            labelled = true;
            set_legend(anno, &s.name, line_style, s.style);
        }
    }
    if draw_points {
        let radius = if s.style == SeriesStyle::Points {
            s.width
        } else {
            s.width + 2
        };
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&(x, y)| rect.contains((x, y)))
            .collect();
        let anno = chart
            .draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, radius, color.filled())),
            )
            .map_err(draw_err)?;
        if !labelled {
            set_legend(anno, &s.name, line_style, s.style);
        }
    }
    Ok(())
}

/// Legend entry for a series: a line sample, with a dot when points are drawn.
fn set_legend<'a, DB: DrawingBackend + 'a>(
    anno: &mut SeriesAnno<'a, DB>,
    name: &str,
    style: ShapeStyle,
    series_style: SeriesStyle,
) {
    let radius = if series_style == SeriesStyle::Line {
        0
    } else {
        6
    };
    let end = if series_style == SeriesStyle::Points {
        16
    } else {
        32
    };
    let start = if series_style == SeriesStyle::Points {
        16
    } else {
        0
    };
    anno.label(name).legend(move |(x, y)| {
        EmptyElement::at((x, y))
            + PathElement::new(vec![(start, 0), (end, 0)], style)
            + Circle::new((16, 0), radius, style.filled())
    });
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        self.draw_on(root)
    }
}
