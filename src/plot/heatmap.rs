//! The φ–ω heatmap (the paper's Figure 14, improved): x = t (s), y = φ (rad), colour = ω
//! (mm³, viridis) with a colour bar; cells where the IK has no solution, cells excluded by
//! joint limits and cells excluded near a predicted singular φ or below the minimum ω drawn
//! three ways (light grey, hatched, mid grey); predicted singular φ as red dots; the chosen
//! φ(t) as a line and the per-sample argmax of ω as rings. The legend is a strip below the
//! figure, outside the data.
//!
//! The grid is drawn as one raster image **resampled to the plot area** (one image pixel
//! per screen pixel of the data area): each pixel shows the mean admissible ω of the cells
//! whose (t, φ) fall in it — or of the nearest cell where the grid is coarser than the
//! screen — and, when none of them is admissible, the exclusion of its middle cell. The PNG
//! gets the raster blitted in; the SVG embeds the same pixels as one base64 PNG `<image>`
//! (the colour bar likewise), so it stays small. The rasters are computed once per
//! [`Drawing`] and shared by its PNG and SVG.

use super::legend::{self, Entry, Glyph};
use super::{draw_err, text_style, Figure, LABEL_FONT_PX, TICK_FONT_PX, TITLE_FONT_PX};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// What a cell shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellKind {
    /// ω is shown.
    Value,
    /// No IK solution (the triangle A-E-W does not close).
    Infeasible,
    /// Excluded because a joint is outside its limits (drawn hatched).
    JointLimit,
    /// Excluded by the resolver near a predicted singular φ or below the minimum ω.
    Excluded,
    /// Excluded by the collision check: closer than the minimum clearance (drawn purple).
    Collision,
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
    /// Size, px.
    pub size: (u32, u32),
}

const INFEASIBLE: RGBColor = RGBColor(235, 235, 235);
const EXCLUDED: RGBColor = RGBColor(150, 150, 150);
const COLLISION: RGBColor = RGBColor(150, 90, 190);
const HATCH_LINE: RGBColor = RGBColor(70, 70, 70);
const HATCH_FILL: RGBColor = RGBColor(205, 205, 205);
/// Period of the joint-limit hatching (lines x + y ≡ 0 mod this, 3 px wide), px.
pub(super) const HATCH_PERIOD: u32 = 10;
const HATCH_WIDTH: u32 = 3;
const SINGULAR: RGBColor = RGBColor(220, 20, 60);
const CHOSEN: RGBColor = RGBColor(213, 94, 0);
/// Colours of the SVG placeholders of the map and colour-bar rasters (no figure uses them).
const MAP_PLACEHOLDER: RGBColor = RGBColor(1, 2, 3);
const BAR_PLACEHOLDER: RGBColor = RGBColor(1, 2, 4);
/// Entries of the viridis lookup table.
const LUT: usize = 1024;

/// Which raster.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    Map,
    Bar,
}

/// (t range, φ range) of the data.
type Extent = ((f64, f64), (f64, f64));

/// A raster drawn at a pixel rectangle.
#[derive(Debug)]
struct Image {
    part: Part,
    /// Upper-left corner (backend pixels) and size.
    x: i32,
    y: i32,
    w: u32,
    h: u32,
    /// RGB, 3 bytes per pixel, row-major.
    rgb: Arc<Vec<u8>>,
}

/// A [`HeatMap`] being drawn: draws it (any backend, [`Figure`]) and keeps the rasters it
/// computed, so the PNG and the SVG of one figure compute them once.
#[derive(Debug)]
pub struct Drawing<'a> {
    map: &'a HeatMap,
    images: Mutex<Vec<Image>>,
}

impl<'a> Drawing<'a> {
    /// A drawing of `map`.
    #[must_use]
    pub fn new(map: &'a HeatMap) -> Self {
        Drawing {
            map,
            images: Mutex::new(Vec::new()),
        }
    }

    /// The raster `part` at the rectangle (x, y, w, h), computed on first use.
    fn image(
        &self,
        part: Part,
        (x, y, w, h): (i32, i32, u32, u32),
    ) -> Result<Arc<Vec<u8>>, String> {
        let mut images = self
            .images
            .lock()
            .map_err(|_| "heatmap raster cache poisoned".to_string())?;
        if let Some(img) = images
            .iter()
            .find(|i| i.part == part && (i.x, i.y, i.w, i.h) == (x, y, w, h))
        {
            return Ok(Arc::clone(&img.rgb));
        }
        let range = self.map.value_range();
        let rgb = Arc::new(match part {
            Part::Map => self.map.raster(w, h, range)?,
            Part::Bar => colorbar_raster(w, h),
        });
        images.push(Image {
            part,
            x,
            y,
            w,
            h,
            rgb: Arc::clone(&rgb),
        });
        Ok(rgb)
    }
}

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

    /// The legend entries (all cell kinds, whether present or not, so every heatmap has
    /// the same key; the collision cells' only on a map that has them).
    #[must_use]
    pub fn legend_entries(&self) -> Vec<Entry> {
        let mut entries = vec![
            Entry::new(
                "chosen φ(t)",
                Glyph::Line {
                    color: CHOSEN,
                    width: 4,
                    dashed: false,
                },
            ),
            Entry::new(
                "argmax ω per sample",
                Glyph::Ring {
                    color: BLACK,
                    radius: 6,
                    width: 2,
                },
            ),
            Entry::new(
                "predicted singular φ",
                Glyph::Dot {
                    color: SINGULAR,
                    radius: 5,
                },
            ),
            Entry::new("no IK solution", Glyph::Swatch(INFEASIBLE)),
            Entry::new(
                "excluded: joint limits",
                Glyph::Hatch {
                    line: HATCH_LINE,
                    fill: HATCH_FILL,
                },
            ),
            Entry::new("excluded: singular margin / min ω", Glyph::Swatch(EXCLUDED)),
        ];
        if self.kinds.contains(&CellKind::Collision) {
            entries.push(Entry::new(
                "excluded: collision (below min clearance)",
                Glyph::Swatch(COLLISION),
            ));
        }
        entries
    }

    fn check(&self) -> Result<(usize, usize), String> {
        let (n, m) = (self.times.len(), self.phis.len());
        if n == 0 || m == 0 || self.values.len() != n * m || self.kinds.len() != n * m {
            return Err("heatmap data has inconsistent sizes".into());
        }
        Ok((n, m))
    }

    /// The data extent: t from the first to the last sample, φ over the grid's cells.
    fn extent(&self) -> Result<Extent, String> {
        let (n, m) = self.check()?;
        let (t0, t1) = (self.times[0], self.times[n - 1].max(self.times[0] + 1e-9));
        let dphi = 2.0 * std::f64::consts::PI / m as f64;
        Ok((
            (t0, t1),
            (self.phis[0] - dphi / 2.0, self.phis[m - 1] + dphi / 2.0),
        ))
    }

    /// The map resampled to `w`×`h` pixels (RGB, row 0 at the top = largest φ), coloured
    /// over `range` (see the module documentation).
    fn raster(&self, w: u32, h: u32, range: (f64, f64)) -> Result<Vec<u8>, String> {
        let (_, m) = self.check()?;
        let ((t0, t1), (p0, p1)) = self.extent()?;
        let cols = footprints(&self.times, t0, t1, w as usize, false);
        let rows = footprints(&self.phis, p0, p1, h as usize, true);
        let lut: Vec<RGBColor> = (0..LUT)
            .map(|j| ViridisRGB::get_color_normalized((j as f64 + 0.5) / LUT as f64, 0.0, 1.0))
            .collect();
        let scale = LUT as f64 / (range.1 - range.0);
        let mut rgb = vec![0u8; w as usize * h as usize * 3];
        rgb.par_chunks_mut((w as usize * 3).max(1))
            .zip(rows.par_iter())
            .enumerate()
            .for_each(|(r, (line, &(k0, k1)))| {
                for (c, (px, &(i0, i1))) in line.chunks_exact_mut(3).zip(&cols).enumerate() {
                    let (mut sum, mut cnt) = (0.0, 0u32);
                    for i in i0..i1 {
                        for idx in i * m + k0..i * m + k1 {
                            if self.kinds[idx] == CellKind::Value && self.values[idx].is_finite() {
                                sum += self.values[idx];
                                cnt += 1;
                            }
                        }
                    }
                    let color = if cnt > 0 {
                        let j = ((sum / f64::from(cnt) - range.0) * scale).floor();
                        lut[if j > 0.0 {
                            (j as usize).min(LUT - 1)
                        } else {
                            0
                        }]
                    } else {
                        match self.kinds[(i0 + i1 - 1) / 2 * m + (k0 + k1 - 1) / 2] {
                            CellKind::Infeasible => INFEASIBLE,
                            CellKind::JointLimit => {
                                if (c + r) % (HATCH_PERIOD as usize) < (HATCH_WIDTH as usize) {
                                    HATCH_LINE
                                } else {
                                    HATCH_FILL
                                }
                            }
                            CellKind::Collision => COLLISION,
                            _ => EXCLUDED,
                        }
                    };
                    px.copy_from_slice(&[color.0, color.1, color.2]);
                }
            });
        Ok(rgb)
    }
}

/// For each of `n` pixels over [lo, hi] (reversed: pixel 0 at `hi`), the index range of the
/// increasing `coords` inside it, or the single nearest one when none is.
fn footprints(coords: &[f64], lo: f64, hi: f64, n: usize, reversed: bool) -> Vec<(usize, usize)> {
    let d = (hi - lo) / n as f64;
    (0..n)
        .map(|p| {
            let q = if reversed { n - 1 - p } else { p };
            let a = lo + q as f64 * d;
            let b = if q + 1 == n {
                f64::INFINITY
            } else {
                lo + (q + 1) as f64 * d
            };
            let i0 = coords.partition_point(|&x| x < a);
            let i1 = coords.partition_point(|&x| x < b);
            if i1 > i0 {
                (i0, i1)
            } else {
                let mid = a + 0.5 * d;
                let k = coords.partition_point(|&x| x < mid);
                let k = if k == 0 {
                    0
                } else if k >= coords.len() || mid - coords[k - 1] <= coords[k] - mid {
                    k - 1
                } else {
                    k
                };
                (k, k + 1)
            }
        })
        .collect()
}

/// The colour bar: viridis from the top (largest ω) down, `w`×`h` RGB.
fn colorbar_raster(w: u32, h: u32) -> Vec<u8> {
    let mut rgb = Vec::with_capacity(w as usize * h as usize * 3);
    for r in 0..h {
        let c =
            ViridisRGB::get_color_normalized(1.0 - (f64::from(r) + 0.5) / f64::from(h), 0.0, 1.0);
        for _ in 0..w {
            rgb.extend_from_slice(&[c.0, c.1, c.2]);
        }
    }
    rgb
}

fn is_svg<DB: DrawingBackend>() -> bool {
    std::any::type_name::<DB>().contains("SVGBackend")
}

/// Draw raster `part` over the pixel range of `plot` (a plotting area), on `area`: blitted
/// on a bitmap, as a placeholder rectangle (replaced by [`Drawing::finish_svg`]) in an SVG.
fn put_image<DB: DrawingBackend, C: plotters::coord::CoordTranslate>(
    drawing: &Drawing<'_>,
    part: Part,
    area: &DrawingArea<DB, Shift>,
    plot: &DrawingArea<DB, C>,
) -> Result<(), String> {
    let (xr, yr) = plot.get_pixel_range();
    let (w, h) = (
        u32::try_from(xr.end - xr.start).unwrap_or(0),
        u32::try_from(yr.end - yr.start).unwrap_or(0),
    );
    if w == 0 || h == 0 {
        return Ok(());
    }
    let (bx, by) = area.get_base_pixel();
    let at = (xr.start - bx, yr.start - by);
    if is_svg::<DB>() {
        let color = match part {
            Part::Map => MAP_PLACEHOLDER,
            Part::Bar => BAR_PLACEHOLDER,
        };
        // Computed now (shared with the PNG), put in place by finish_svg.
        drawing.image(part, (xr.start, yr.start, w, h))?;
        return area
            .draw(&Rectangle::new(
                [at, (at.0 + w as i32, at.1 + h as i32)],
                color.filled(),
            ))
            .map_err(draw_err);
    }
    let rgb = drawing.image(part, (xr.start, yr.start, w, h))?;
    let elem = BitMapElement::with_ref(at, (w, h), rgb.as_slice())
        .ok_or_else(|| "heatmap raster has the wrong size".to_string())?;
    area.draw(&elem).map_err(draw_err)
}

impl Drawing<'_> {
    /// Draw the map with its overlays on `area`; returns the plot's pixel rows.
    fn draw_map<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<std::ops::Range<i32>, String> {
        let hm = self.map;
        let ((t0, t1), (p0, p1)) = hm.extent()?;
        let mut chart = ChartBuilder::on(area)
            .caption(&hm.title, text_style(TITLE_FONT_PX))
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
        put_image(self, Part::Map, area, chart.plotting_area())?;
        let rows = chart.plotting_area().get_pixel_range().1;
        hm.draw_overlays(&mut chart)?;
        Ok(rows)
    }

    /// The colour bar on `area`, its bar spanning the pixel rows `rows` (the map's).
    fn draw_colorbar<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        rows: std::ops::Range<i32>,
    ) -> Result<(), String> {
        let range = self.map.value_range();
        let (_, h) = area.dim_in_pixel();
        let by = area.get_base_pixel().1;
        let top = u32::try_from(rows.start - by).unwrap_or(0);
        let bottom = h.saturating_sub(u32::try_from(rows.end - by).unwrap_or(h));
        let mut chart = ChartBuilder::on(area)
            .margin_top(top)
            .margin_bottom(bottom)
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
        put_image(self, Part::Bar, area, chart.plotting_area())
    }
}

impl HeatMap {
    /// Singular φ, argmax ω and the chosen path.
    fn draw_overlays<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ) -> Result<(), String> {
        chart
            .draw_series(
                self.singular
                    .iter()
                    .map(|&(t, p)| Circle::new((t, p), 2, SINGULAR.filled())),
            )
            .map_err(draw_err)?;
        let step = (self.argmax.len() / 60).max(1);
        chart
            .draw_series(
                self.argmax
                    .iter()
                    .step_by(step)
                    .map(|&(t, p)| Circle::new((t, p), 5, BLACK.stroke_width(2))),
            )
            .map_err(draw_err)?;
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
        for piece in pieces {
            chart
                .draw_series(LineSeries::new(piece.clone(), WHITE.stroke_width(7)))
                .map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(piece, CHOSEN.stroke_width(4)))
                .map_err(draw_err)?;
        }
        Ok(())
    }
}

impl Figure for Drawing<'_> {
    fn size(&self) -> (u32, u32) {
        self.map.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let entries = self.map.legend_entries();
        let (w, h) = root.dim_in_pixel();
        let strip = legend::strip_height(root, &entries)?;
        let (top, bottom) = root.split_vertically(h.saturating_sub(strip));
        let (map, bar) = top.split_horizontally(w.saturating_sub(190));
        let rows = self.draw_map(&map)?;
        self.draw_colorbar(&bar, rows)?;
        legend::draw_below(&bottom, &entries)
    }

    fn finish_svg(&self, svg: String) -> Result<String, String> {
        let svg = svg.replacen(
            "xmlns=\"http://www.w3.org/2000/svg\"",
            "xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\"",
            1,
        );
        let svg = self.embed(svg, Part::Map, MAP_PLACEHOLDER)?;
        self.embed(svg, Part::Bar, BAR_PLACEHOLDER)
    }
}

impl Drawing<'_> {
    /// Replace the one placeholder `<rect>` of `color` in `svg` by raster `part` as an
    /// embedded PNG `<image>`.
    fn embed(&self, svg: String, part: Part, color: RGBColor) -> Result<String, String> {
        let fill = format!("fill=\"#{:02X}{:02X}{:02X}\"", color.0, color.1, color.2);
        let missing = || format!("SVG heatmap: the {part:?} placeholder is missing or repeated");
        let at = svg.find(&fill).ok_or_else(missing)?;
        if svg[at + fill.len()..].contains(&fill) {
            return Err(missing());
        }
        let start = svg[..at].rfind("<rect").ok_or_else(missing)?;
        let end = at + svg[at..].find("/>").ok_or_else(missing)? + 2;
        let tag = &svg[start..end];
        let attr = |name: &str| -> Result<i32, String> {
            let key = format!(" {name}=\"");
            let i = tag.find(&key).ok_or_else(missing)? + key.len();
            let j = tag[i..].find('"').ok_or_else(missing)? + i;
            tag[i..j].parse::<i32>().map_err(|_| missing())
        };
        let (x, y, w, h) = (attr("x")?, attr("y")?, attr("width")?, attr("height")?);
        let (wu, hu) = (
            u32::try_from(w).map_err(|_| missing())?,
            u32::try_from(h).map_err(|_| missing())?,
        );
        let rgb = self.image(part, (x, y, wu, hu))?;
        let png = super::encode_png_with(&rgb, wu, hu, super::PngFilter::Paeth)
            .map_err(|e| e.to_string())?;
        use base64::Engine as _;
        let b64 = base64::engine::general_purpose::STANDARD.encode(png);
        let image = format!(
            "<image x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" preserveAspectRatio=\"none\" \
             style=\"image-rendering:pixelated\" xlink:href=\"data:image/png;base64,{b64}\"/>"
        );
        Ok(format!("{}{}{}", &svg[..start], image, &svg[end..]))
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        Drawing::new(self).draw(root)
    }

    fn finish_svg(&self, svg: String) -> Result<String, String> {
        Drawing::new(self).finish_svg(svg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{render_rgb, render_svg};

    /// A 40 × 60 grid: t ∈ [0, 39], φ over (−π, π]. Columns 0-9 joint limits, 10-19
    /// singular-margin exclusions, 20-29 no IK, 30-39 ω = 1000 + 10·k.
    fn map() -> HeatMap {
        let (n, m) = (40, 60);
        let phis: Vec<f64> = (0..m)
            .map(|k| -std::f64::consts::PI + (k + 1) as f64 * 2.0 * std::f64::consts::PI / m as f64)
            .collect();
        let mut kinds = Vec::new();
        let mut values = Vec::new();
        for i in 0..n {
            for k in 0..m {
                let (kind, v) = match i / 10 {
                    0 => (CellKind::JointLimit, f64::NAN),
                    1 => (CellKind::Excluded, 5.0),
                    2 => (CellKind::Infeasible, f64::NAN),
                    _ => (CellKind::Value, 1000.0 + 10.0 * k as f64),
                };
                kinds.push(kind);
                values.push(v);
            }
        }
        HeatMap {
            title: "test".into(),
            times: (0..n).map(|i| i as f64).collect(),
            phis,
            values,
            kinds,
            singular: vec![(15.0, 0.0)],
            chosen: (0..n).map(|i| (i as f64, 1.0)).collect(),
            argmax: vec![(35.0, 3.0)],
            size: (900, 600),
        }
    }

    fn px(rgb: &[u8], w: u32, x: u32, y: u32) -> RGBColor {
        let i = ((y * w + x) * 3) as usize;
        RGBColor(rgb[i], rgb[i + 1], rgb[i + 2])
    }

    #[test]
    fn footprints_split_or_take_the_nearest() {
        let c: Vec<f64> = (0..10).map(f64::from).collect();
        // 5 pixels over [-0.5, 9.5]: two coordinates each.
        assert_eq!(
            footprints(&c, -0.5, 9.5, 5, false),
            vec![(0, 2), (2, 4), (4, 6), (6, 8), (8, 10)]
        );
        // Reversed: pixel 0 holds the largest.
        assert_eq!(footprints(&c, -0.5, 9.5, 5, true)[0], (8, 10));
        // 20 pixels: each the one coordinate in it or nearest to its centre.
        let f = footprints(&c, -0.5, 9.5, 20, false);
        assert_eq!(f.len(), 20);
        assert!(f.iter().all(|&(a, b)| b == a + 1));
        assert_eq!((f[0], f[1], f[19]), ((0, 1), (0, 1), (9, 10)));
    }

    #[test]
    fn raster_draws_each_exclusion_its_own_way() {
        let hm = map();
        let (w, h) = (80, 120); // 2 pixels per sample and per φ cell
        let range = hm.value_range();
        let rgb = hm.raster(w, h, range).unwrap();
        let colours = |x0: u32, x1: u32| {
            let mut v: Vec<RGBColor> = Vec::new();
            for x in x0..x1 {
                for y in 0..h {
                    let c = px(&rgb, w, x, y);
                    if !v.contains(&c) {
                        v.push(c);
                    }
                }
            }
            v
        };
        // Sample i is near pixel column 80·i/39: keep a margin from the region borders.
        let limits = colours(0, 17);
        assert!(limits.contains(&HATCH_LINE) && limits.contains(&HATCH_FILL));
        assert_eq!(limits.len(), 2, "{limits:?}");
        assert_eq!(colours(23, 37), vec![EXCLUDED]);
        assert_eq!(colours(44, 58), vec![INFEASIBLE]);
        // ω grows with φ, i.e. upwards: the top row is the top of viridis, the bottom its
        // bottom, and no grey in between.
        let top = px(&rgb, w, 70, 0);
        let bottom = px(&rgb, w, 70, h - 1);
        assert_eq!(top, ViridisRGB::get_color_normalized(1.0, 0.0, 1.0));
        assert_eq!(bottom, ViridisRGB::get_color_normalized(0.0, 0.0, 1.0));
        let values = colours(64, 80);
        assert!(!values.contains(&EXCLUDED) && !values.contains(&INFEASIBLE));
        assert!(values.len() >= 50, "{}", values.len());
    }

    #[test]
    fn png_and_svg_share_one_raster_and_the_svg_embeds_it() {
        let hm = map();
        let d = Drawing::new(&hm);
        let (png, w, _) = render_rgb(&d).unwrap();
        let svg = render_svg(&d).unwrap();
        // Computed once for both formats: one map and one colour bar.
        let images = d.images.lock().unwrap();
        assert_eq!(images.len(), 2);
        let map = images.iter().find(|i| i.part == Part::Map).unwrap();
        // The SVG: one <image> per raster, no placeholder left, and few rectangles.
        assert_eq!(svg.matches("<image ").count(), 2);
        assert!(!svg.contains("#010203") && !svg.contains("#010204"));
        assert!(svg.matches("<rect").count() < 50);
        let tag = format!(
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"",
            map.x, map.y, map.w, map.h
        );
        let at = svg.find(&tag).unwrap();
        let b64 = &svg[at..];
        let b64 = &b64[b64.find("base64,").unwrap() + 7..];
        let b64 = &b64[..b64.find('"').unwrap()];
        use base64::Engine as _;
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (map.w, map.h));
        assert_eq!(&buf[..info.buffer_size()], map.rgb.as_slice());
        // The PNG has the same raster where no overlay is drawn (the no-IK columns).
        let x = map.x as u32 + map.w * 5 / 8;
        for y in [map.y as u32 + 2, map.y as u32 + map.h / 2 + 40] {
            assert_eq!(px(&png, w, x, y), INFEASIBLE, "({x}, {y})");
        }
    }

    #[test]
    fn the_legend_leaves_the_end_of_the_chosen_path_visible() {
        // The chosen path ends at the lower right, where the legend sat before.
        let mut hm = map();
        let n = hm.times.len();
        hm.chosen = (0..n).map(|i| (i as f64, -2.8 + 0.01 * i as f64)).collect();
        let d = Drawing::new(&hm);
        let (png, w, h) = render_rgb(&d).unwrap();
        let images = d.images.lock().unwrap();
        let map = images.iter().find(|i| i.part == Part::Map).unwrap();
        let ((t0, t1), (p0, p1)) = hm.extent().unwrap();
        let (t, p) = hm.chosen[n - 1];
        let x = map.x as f64 + (t - t0) / (t1 - t0) * f64::from(map.w);
        let y = map.y as f64 + (p1 - p) / (p1 - p0) * f64::from(map.h);
        let near = |c: RGBColor, x: f64, y: f64, r: i32| {
            (-r..=r).any(|dx| {
                (-r..=r).any(|dy| {
                    let (a, b) = (x as i32 + dx, y as i32 + dy);
                    a >= 0
                        && b >= 0
                        && (a as u32) < w
                        && (b as u32) < h
                        && px(&png, w, a as u32, b as u32) == c
                })
            })
        };
        assert!(near(CHOSEN, x - 3.0, y, 3), "end of the chosen path hidden");
        // The legend is below the plot: its chosen-path sample is under the map.
        let below =
            (map.y as u32 + map.h + 1..h).any(|yy| (0..w).any(|xx| px(&png, w, xx, yy) == CHOSEN));
        assert!(below, "no legend below the map");
    }
}
