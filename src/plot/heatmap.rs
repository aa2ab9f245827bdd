//! The φ–ω heatmap (the paper's Figure 14, improved): x = t (s), y = φ (rad), colour = ω
//! (mm³, viridis) with a colour bar; cells where the IK has no solution and cells excluded
//! by the resolver (near a predicted singular φ, below the minimum ω, outside joint limits)
//! drawn in two distinct greys; predicted singular φ as red dots; the chosen φ(t) as a line
//! and the per-sample argmax of ω as markers.
//!
//! The grid is drawn in blocks of cells (each block coloured by the mean admissible ω of its
//! cells, or by the exclusion of its centre cell when none is admissible), at most
//! [`HeatMap::max_blocks`] per axis, so an SVG stays a few MB while a PNG is drawn at about
//! one block per pixel.

use super::{
    draw_err, text_style, Figure, LABEL_FONT_PX, LEGEND_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// What a cell shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// ω is shown.
    Value,
    /// No IK solution (the triangle A-E-W does not close).
    Infeasible,
    /// Excluded by the resolver (singular margin, minimum ω, joint limits).
    Excluded,
}

/// A φ–ω heatmap with overlays.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// Sample times (N), s.
    pub times: Vec<f64>,
    /// Grid φ (M), rad, increasing.
    pub phis: Vec<f64>,
    /// ω per cell, row-major N×M, mm³.
    pub values: Vec<f64>,
    /// Kind per cell.
    pub kinds: Vec<CellKind>,
    /// Predicted singular (t, φ) points.
    pub singular: Vec<(f64, f64)>,
    /// The chosen φ(t), wrapped to (−π, π] (the line breaks where it wraps).
    pub chosen: Vec<(f64, f64)>,
    /// Per-sample argmax of ω (t, φ), drawn as markers (subsampled to ~60).
    pub argmax: Vec<(f64, f64)>,
    /// Most blocks per axis (t, φ).
    pub max_blocks: (usize, usize),
    /// Size, px.
    pub size: (u32, u32),
}

const INFEASIBLE: RGBColor = RGBColor(235, 235, 235);
const EXCLUDED: RGBColor = RGBColor(150, 150, 150);
const SINGULAR: RGBColor = RGBColor(220, 20, 60);

impl HeatMap {
    /// Range of ω over the shown cells (min, max); (0, 1) if none.
    #[must_use]
    pub fn value_range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (v, k) in self.values.iter().zip(&self.kinds) {
            if *k == CellKind::Value && v.is_finite() {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        if lo.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo, lo + 1.0)
        } else {
            (0.0, 1.0)
        }
    }

    fn draw_map<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        range: (f64, f64),
    ) -> Result<(), String> {
        let (n, m) = (self.times.len(), self.phis.len());
        if n == 0 || m == 0 || self.values.len() != n * m || self.kinds.len() != n * m {
            return Err("heatmap data has inconsistent sizes".into());
        }
        let (t0, t1) = (self.times[0], self.times[n - 1].max(self.times[0] + 1e-9));
        let dphi = 2.0 * std::f64::consts::PI / m as f64;
        let (p0, p1) = (self.phis[0] - dphi / 2.0, self.phis[m - 1] + dphi / 2.0);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, text_style(TITLE_FONT_PX))
            .margin(16)
            .x_label_area_size(LABEL_FONT_PX + TICK_FONT_PX + 30)
            .y_label_area_size(LABEL_FONT_PX + TICK_FONT_PX * 3 + 20)
            .build_cartesian_2d(t0..t1, p0..p1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("t (s)")
            .y_desc("φ (rad)")
            .axis_desc_style(text_style(LABEL_FONT_PX))
            .label_style(text_style(TICK_FONT_PX))
            .draw()
            .map_err(draw_err)?;
        let rects = self.blocks((t0, t1), dphi, range);
        chart.draw_series(rects).map_err(draw_err)?;
        self.draw_overlays(&mut chart, (t0, p0))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(text_style(LEGEND_FONT_PX))
            .draw()
            .map_err(draw_err)?;
        Ok(())
    }

    /// The coloured blocks: the grid averaged down to at most `max_blocks` (mean of the
    /// admissible ω of each block; the kind of its middle cell when it has none).
    fn blocks(
        &self,
        (t0, t1): (f64, f64),
        dphi: f64,
        range: (f64, f64),
    ) -> Vec<Rectangle<(f64, f64)>> {
        let (n, m) = (self.times.len(), self.phis.len());
        let bx = n.min(self.max_blocks.0.max(1));
        let by = m.min(self.max_blocks.1.max(1));
        let mut rects = Vec::with_capacity(bx * by);
        for a in 0..bx {
            let (i0, i1) = (a * n / bx, ((a + 1) * n / bx).max(a * n / bx + 1));
            let x0 = if i0 == 0 {
                t0
            } else {
                0.5 * (self.times[i0 - 1] + self.times[i0])
            };
            let x1 = if i1 >= n {
                t1
            } else {
                0.5 * (self.times[i1 - 1] + self.times[i1])
            };
            for b in 0..by {
                let (k0, k1) = (b * m / by, ((b + 1) * m / by).max(b * m / by + 1));
                let (mut sum, mut cnt) = (0.0, 0usize);
                for i in i0..i1.min(n) {
                    for k in k0..k1.min(m) {
                        let c = i * m + k;
                        if self.kinds[c] == CellKind::Value && self.values[c].is_finite() {
                            sum += self.values[c];
                            cnt += 1;
                        }
                    }
                }
                let color = if cnt > 0 {
                    ViridisRGB::get_color_normalized(sum / cnt as f64, range.0, range.1)
                } else {
                    match self.kinds[((i0 + i1) / 2).min(n - 1) * m + ((k0 + k1) / 2).min(m - 1)] {
                        CellKind::Infeasible => INFEASIBLE,
                        _ => EXCLUDED,
                    }
                };
                let y0 = self.phis[k0] - dphi / 2.0;
                let y1 = self.phis[k1.min(m) - 1] + dphi / 2.0;
                rects.push(Rectangle::new([(x0, y0), (x1, y1)], color.filled()));
            }
        }
        rects
    }

    /// Singular φ, argmax ω, the chosen path and the legend entries of the block colours.
    fn draw_overlays<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        (t0, p0): (f64, f64),
    ) -> Result<(), String> {
        chart
            .draw_series(
                self.singular
                    .iter()
                    .map(|&(t, p)| Circle::new((t, p), 2, SINGULAR.filled())),
            )
            .map_err(draw_err)?
            .label("predicted singular φ")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, SINGULAR.filled()));
        let step = (self.argmax.len() / 60).max(1);
        chart
            .draw_series(
                self.argmax
                    .iter()
                    .step_by(step)
                    .map(|&(t, p)| Circle::new((t, p), 5, BLACK.stroke_width(2))),
            )
            .map_err(draw_err)?
            .label("argmax ω per sample")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
        // The chosen path, broken where it wraps through ±π.
        let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for w in self.chosen.windows(2) {
            if let Some(last) = pieces.last_mut() {
                if last.is_empty() {
                    last.push(w[0]);
                }
                if (w[1].1 - w[0].1).abs() > std::f64::consts::PI {
                    pieces.push(vec![w[1]]);
                } else {
                    last.push(w[1]);
                }
            }
        }
        for (idx, piece) in pieces.into_iter().enumerate() {
            let s = chart
                .draw_series(LineSeries::new(piece.clone(), WHITE.stroke_width(7)))
                .map_err(draw_err)?;
            let _ = s;
            let s = chart
                .draw_series(LineSeries::new(piece, RGBColor(213, 94, 0).stroke_width(4)))
                .map_err(draw_err)?;
            if idx == 0 {
                s.label("chosen φ(t)").legend(|(x, y)| {
                    PathElement::new(
                        vec![(x, y), (x + 20, y)],
                        RGBColor(213, 94, 0).stroke_width(4),
                    )
                });
            }
        }
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(t0, p0), (t0, p0)],
                INFEASIBLE.filled(),
            )))
            .map_err(draw_err)?
            .label("no IK solution")
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], INFEASIBLE.filled()));
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(t0, p0), (t0, p0)],
                EXCLUDED.filled(),
            )))
            .map_err(draw_err)?
            .label("excluded (singular margin / min ω)")
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], EXCLUDED.filled()));
        Ok(())
    }

    fn draw_colorbar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        range: (f64, f64),
    ) -> Result<(), String> {
        let mut chart = ChartBuilder::on(area)
            .margin_top(16 + TITLE_FONT_PX + 10)
            .margin_bottom(16 + LABEL_FONT_PX + TICK_FONT_PX + 30)
            .margin_right(8)
            .y_label_area_size(0)
            .right_y_label_area_size(TICK_FONT_PX * 4 + LABEL_FONT_PX + 10)
            .build_cartesian_2d(0.0..1.0, range.0..range.1)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc("ω (mm³)")
            .axis_desc_style(text_style(LABEL_FONT_PX))
            .label_style(text_style(TICK_FONT_PX))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(draw_err)?;
        let steps = 200;
        let h = (range.1 - range.0) / steps as f64;
        chart
            .draw_series((0..steps).map(|s| {
                let v = range.0 + (s as f64 + 0.5) * h;
                Rectangle::new(
                    [
                        (0.0, range.0 + s as f64 * h),
                        (1.0, range.0 + (s + 1) as f64 * h),
                    ],
                    ViridisRGB::get_color_normalized(v, range.0, range.1).filled(),
                )
            }))
            .map_err(draw_err)?;
        Ok(())
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let range = self.value_range();
        let (w, _) = root.dim_in_pixel();
        let (map, bar) = root.split_horizontally(w.saturating_sub(190));
        self.draw_map(&map, range)?;
        self.draw_colorbar(&bar, range)
    }
}
