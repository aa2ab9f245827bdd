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
    LABEL_FONT_PX, LINE_WIDTH, NOTE_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::clip::{decimate, join_pieces, segments, Rect2};
pub use super::grid::ChartGrid;
use super::legend::{self, Entry, Glyph, Legend};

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
    /// Where the legend goes (always outside the data area); `None` hides it.
    pub legend: Option<Legend>,
    /// Size in pixels when drawn alone.
    pub size: (u32, u32),
}

impl LineChart {
    /// An empty chart with a title and axis descriptions, default size 1200×800 and the
    /// legend in a strip below the chart.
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
            legend: Some(Legend::Below),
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
    pub fn with_legend(mut self, pos: Option<Legend>) -> Self {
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

    /// The legend entries: named series (in order), then one per distinct marker label.
    #[must_use]
    pub fn legend_entries(&self) -> Vec<Entry> {
        let mut out = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            if s.name.is_empty() {
                continue;
            }
            let color = s.color.unwrap_or_else(|| palette(i));
            let glyph = match s.style {
                SeriesStyle::Line => Glyph::Line {
                    color,
                    width: s.width,
                    dashed: false,
                },
                SeriesStyle::Points => Glyph::Dot {
                    color,
                    radius: s.width,
                },
                SeriesStyle::LineAndPoints => Glyph::LineDot {
                    color,
                    width: s.width,
                    radius: s.width + 2,
                },
            };
            out.push(Entry::new(s.name.clone(), glyph));
        }
        let mut seen: Vec<&str> = Vec::new();
        for m in &self.markers {
            if !m.label.is_empty() && !seen.contains(&m.label.as_str()) {
                seen.push(m.label.as_str());
                out.push(Entry::new(
                    m.label.clone(),
                    Glyph::Line {
                        color: m.color.unwrap_or(MARKER_GREY),
                        width: 2,
                        dashed: m.dashed,
                    },
                ));
            }
        }
        out
    }

    /// Draw this chart on `area` (any backend), its legend (if any) outside the data area.
    pub fn draw_on<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let entries = match self.legend {
            Some(_) => self.legend_entries(),
            None => Vec::new(),
        };
        let (w, h) = area.dim_in_pixel();
        match self.legend {
            Some(Legend::Below) if !entries.is_empty() => {
                let strip = legend::strip_height(area, &entries)?;
                let (top, bottom) = area.split_vertically(h.saturating_sub(strip));
                self.draw_chart(&top)?;
                legend::draw_below(&bottom, &entries)
            }
            Some(Legend::Right) if !entries.is_empty() => {
                let col = legend::column_width(area, &entries)?;
                let (left, right) = area.split_horizontally(w.saturating_sub(col));
                self.draw_chart(&left)?;
                let top = if self.title.is_empty() {
                    16
                } else {
                    16 + TITLE_FONT_PX as i32 + 12
                };
                legend::draw_right(&right, &entries, top)
            }
            _ => self.draw_chart(area),
        }
    }

    /// Draw the axes, markers and series (no legend) on `area`.
    pub(super) fn draw_chart<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let (area_w, area_h) = area.dim_in_pixel();
        // The title first, then (when markers carry notes) room for the notes above the
        // plot, so they meet neither the title nor the data.
        let area = if self.title.is_empty() {
            area.clone()
        } else {
            area.margin(12, 0, 0, 0)
                .titled(&self.title, text_style(TITLE_FONT_PX))
                .map_err(draw_err)?
        };
        let notes = self.markers.iter().any(|m| m.note.is_some());
        let mut builder = ChartBuilder::on(&area);
        builder
            .margin(16)
            .margin_right(32)
            .margin_top(if notes { 16 + NOTE_FONT_PX + 8 } else { 16 })
            .x_label_area_size(LABEL_FONT_PX + TICK_FONT_PX + 30)
            .y_label_area_size(LABEL_FONT_PX + TICK_FONT_PX * 4 + 20);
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
        self.draw_markers(&mut chart, ((x0, x1), (y0, y1)))?;
        let (width_px, _) = chart.plotting_area().dim_in_pixel();
        let rect = Rect2 { x0, x1, y0, y1 };
        for (i, s) in self.series.iter().enumerate() {
            draw_series(&mut chart, s, i, rect, width_px)?;
        }
        Ok(())
    }
}

/// Colour of markers without their own.
const MARKER_GREY: RGBColor = RGBColor(60, 60, 60);

/// The chart type every line chart draws on.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

impl LineChart {
    /// Draw the vertical markers within the x range (with their notes).
    fn draw_markers<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut Chart<'a, DB>,
        ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    ) -> std::result::Result<(), String> {
        let shown: Vec<&VMarker> = self
            .markers
            .iter()
            .filter(|m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
            .collect();
        let spans: Vec<(f64, f64)> = shown
            .iter()
            .map(|m| match m.y_span {
                Some((a, b)) if a.is_finite() && b.is_finite() => (a.max(y0), b.min(y1)),
                _ => (y0, y1),
            })
            .collect();
        // Each note right of its line, or left of it where it would pass the right edge of
        // the plot; a note that would overlap one already placed is left out (the last
        // marker's first, then from the first on), its line still drawn.
        let right_px = chart.plotting_area().get_pixel_range().0.end;
        let mut notes: Vec<Option<(i32, i32, bool)>> = Vec::with_capacity(shown.len());
        for (m, &(_, hi)) in shown.iter().zip(&spans) {
            notes.push(match &m.note {
                Some(note) => {
                    let (w, _) = chart
                        .plotting_area()
                        .estimate_text_size(note, &text_style(NOTE_FONT_PX))
                        .map_err(draw_err)?;
                    let w = i32::try_from(w).unwrap_or(i32::MAX / 4);
                    let line = chart.backend_coord(&(m.x, hi)).0;
                    if line + 6 + w > right_px {
                        Some((line - 6 - w, line - 6, false))
                    } else {
                        Some((line + 6, line + 6 + w, true))
                    }
                }
                None => None,
            });
        }
        let mut keep = vec![false; shown.len()];
        let mut placed: Vec<(i32, i32)> = Vec::new();
        let order = shown
            .len()
            .checked_sub(1)
            .into_iter()
            .chain(0..shown.len().saturating_sub(1));
        for i in order {
            if let Some((a, b, _)) = notes[i] {
                if placed.iter().all(|&(c, d)| b + 8 <= c || d + 8 <= a) {
                    placed.push((a, b));
                    keep[i] = true;
                }
            }
        }
        for (i, (m, &(lo, hi))) in shown.iter().zip(&spans).enumerate() {
            let color = m.color.unwrap_or(MARKER_GREY);
            let style = color.stroke_width(2);
            let pts = vec![(m.x, lo), (m.x, hi)];
            if m.dashed {
                chart
                    .draw_series(DashedLineSeries::new(pts, 12, 8, style))
                    .map_err(draw_err)?;
            } else {
                chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(draw_err)?;
            }
            if let (true, Some(note), Some((_, _, right))) = (keep[i], &m.note, notes[i]) {
                let (pos, dx) = if right {
                    (Pos::new(HPos::Left, VPos::Bottom), 6)
                } else {
                    (Pos::new(HPos::Right, VPos::Bottom), -6)
                };
                let font = text_style(NOTE_FONT_PX).color(&color).pos(pos);
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at((m.x, hi)) + Text::new(note.clone(), (dx, -4), font),
                    ))
                    .map_err(draw_err)?;
            }
        }
        Ok(())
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
        chart
            .draw_series(paths.into_iter().map(|p| PathElement::new(p, line_style)))
            .map_err(draw_err)?;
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
        chart
            .draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, radius, color.filled())),
            )
            .map_err(draw_err)?;
    }
    Ok(())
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
