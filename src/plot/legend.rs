//! Legends drawn outside the data area: a strip below the chart (entries flowed left to
//! right into as many rows as the width needs) or a column to its right. Nothing of a
//! legend is ever drawn over the data.

use super::{draw_err, text_style, LEGEND_FONT_PX};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Where a chart's legend goes (always outside the data area).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// A strip below the chart, entries in rows.
    Below,
    /// A column right of the chart, one entry per line.
    Right,
}

/// The sample drawn before a legend label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Glyph {
    /// A line segment (solid or dashed).
    Line {
        /// Colour.
        color: RGBColor,
        /// Width, px.
        width: u32,
        /// Dashed.
        dashed: bool,
    },
    /// A filled dot.
    Dot {
        /// Colour.
        color: RGBColor,
        /// Radius, px.
        radius: u32,
    },
    /// A line with a dot in the middle.
    LineDot {
        /// Colour.
        color: RGBColor,
        /// Line width, px.
        width: u32,
        /// Dot radius, px.
        radius: u32,
    },
    /// An open circle.
    Ring {
        /// Colour.
        color: RGBColor,
        /// Radius, px.
        radius: u32,
        /// Stroke width, px.
        width: u32,
    },
    /// A filled square (with a thin grey border, so light colours show on white).
    Swatch(RGBColor),
    /// A square of `fill` hatched with diagonal lines of `line` (as the heatmap draws
    /// joint-limit cells).
    Hatch {
        /// Colour of the hatch lines.
        line: RGBColor,
        /// Background colour.
        fill: RGBColor,
    },
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// Text.
    pub label: String,
    /// Sample drawn before the text.
    pub glyph: Glyph,
}

impl Entry {
    /// An entry.
    #[must_use]
    pub fn new(label: impl Into<String>, glyph: Glyph) -> Self {
        Entry {
            label: label.into(),
            glyph,
        }
    }
}

const GLYPH_W: i32 = 36;
const TEXT_GAP: i32 = 8;
const ENTRY_GAP: i32 = 30;
const ROW_H: i32 = LEGEND_FONT_PX as i32 + 12;
const PAD: i32 = 8;

/// Width of each entry (glyph, gap, text) in px.
fn widths<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<Vec<i32>, String> {
    let font = text_style(LEGEND_FONT_PX);
    entries
        .iter()
        .map(|e| {
            let (w, _) = area.estimate_text_size(&e.label, &font).map_err(draw_err)?;
            Ok(GLYPH_W + TEXT_GAP + i32::try_from(w).unwrap_or(i32::MAX / 4))
        })
        .collect()
}

/// Rows of entry indices for a strip `width` px wide.
fn rows(widths: &[i32], width: i32) -> Vec<Vec<usize>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut x = 0;
    for (i, &w) in widths.iter().enumerate() {
        match rows.last_mut() {
            Some(row) if x + ENTRY_GAP + w <= width - 2 * PAD => {
                row.push(i);
                x += ENTRY_GAP + w;
            }
            _ => {
                rows.push(vec![i]);
                x = w;
            }
        }
    }
    rows
}

/// Height in px of the strip that [`draw_below`] needs on an area `width` px wide (0
/// without entries).
pub fn strip_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<u32, String> {
    if entries.is_empty() {
        return Ok(0);
    }
    let (w, _) = area.dim_in_pixel();
    let n = rows(
        &widths(area, entries)?,
        i32::try_from(w).unwrap_or(i32::MAX),
    )
    .len();
    Ok(u32::try_from(n as i32 * ROW_H + 2 * PAD).unwrap_or(0))
}

/// Width in px of the column that [`draw_right`] needs (0 without entries).
pub fn column_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<u32, String> {
    let w = widths(area, entries)?.into_iter().max().unwrap_or(-2 * PAD);
    Ok(u32::try_from(w + 2 * PAD).unwrap_or(0))
}

/// Draw `entries` in rows, each row centred, on `area` (a strip below a chart).
pub fn draw_below<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    let ws = widths(area, entries)?;
    let (w, _) = area.dim_in_pixel();
    let w = i32::try_from(w).unwrap_or(i32::MAX);
    for (r, row) in rows(&ws, w).iter().enumerate() {
        let total: i32 =
            row.iter().map(|&i| ws[i]).sum::<i32>() + ENTRY_GAP * (row.len() as i32 - 1);
        let mut x = ((w - total) / 2).max(PAD);
        let y = PAD + r as i32 * ROW_H + ROW_H / 2;
        for &i in row {
            draw_entry(area, &entries[i], (x, y))?;
            x += ws[i] + ENTRY_GAP;
        }
    }
    Ok(())
}

/// Draw `entries` one per line from `top` px down, on `area` (a column right of a chart).
pub fn draw_right<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    top: i32,
) -> Result<(), String> {
    for (r, e) in entries.iter().enumerate() {
        draw_entry(area, e, (PAD, top + r as i32 * ROW_H + ROW_H / 2))?;
    }
    Ok(())
}

fn draw_entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    e: &Entry,
    (x, y): (i32, i32),
) -> Result<(), String> {
    draw_glyph(area, e.glyph, (x, y))?;
    let font = text_style(LEGEND_FONT_PX).pos(Pos::new(HPos::Left, VPos::Center));
    area.draw(&Text::new(
        e.label.clone(),
        (x + GLYPH_W + TEXT_GAP, y),
        font,
    ))
    .map_err(draw_err)
}

fn draw_glyph<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    g: Glyph,
    (x, y): (i32, i32),
) -> Result<(), String> {
    let mid = x + GLYPH_W / 2;
    let line = |color: RGBColor, width: u32, dashed: bool| -> Result<(), String> {
        let style = color.stroke_width(width);
        if dashed {
            area.draw(&PathElement::new(vec![(x, y), (x + 14, y)], style))
                .map_err(draw_err)?;
            area.draw(&PathElement::new(
                vec![(x + 22, y), (x + GLYPH_W, y)],
                style,
            ))
            .map_err(draw_err)
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + GLYPH_W, y)], style))
                .map_err(draw_err)
        }
    };
    let square = [(x + 4, y - 9), (x + GLYPH_W - 4, y + 9)];
    let border = RGBColor(110, 110, 110).stroke_width(1);
    match g {
        Glyph::Line {
            color,
            width,
            dashed,
        } => line(color, width, dashed)?,
        Glyph::Dot { color, radius } => area
            .draw(&Circle::new((mid, y), radius, color.filled()))
            .map_err(draw_err)?,
        Glyph::LineDot {
            color,
            width,
            radius,
        } => {
            line(color, width, false)?;
            area.draw(&Circle::new((mid, y), radius, color.filled()))
                .map_err(draw_err)?;
        }
        Glyph::Ring {
            color,
            radius,
            width,
        } => area
            .draw(&Circle::new((mid, y), radius, color.stroke_width(width)))
            .map_err(draw_err)?,
        Glyph::Swatch(color) => {
            area.draw(&Rectangle::new(square, color.filled()))
                .map_err(draw_err)?;
            area.draw(&Rectangle::new(square, border))
                .map_err(draw_err)?;
        }
        Glyph::Hatch { line, fill } => {
            area.draw(&Rectangle::new(square, fill.filled()))
                .map_err(draw_err)?;
            // Lines x + y = const (as the heatmap raster), clipped to the square.
            let [(x0, y0), (x1, y1)] = square;
            let mut c = x0 + y0 + 3;
            while c < x1 + y1 {
                let a = (c - y1).max(x0); // x where the line leaves the bottom or left edge
                let b = (c - y0).min(x1); // x where it leaves the top or right edge
                if b > a {
                    area.draw(&PathElement::new(
                        vec![(a, c - a), (b, c - b)],
                        line.stroke_width(2),
                    ))
                    .map_err(draw_err)?;
                }
                c += super::heatmap::HATCH_PERIOD as i32;
            }
            area.draw(&Rectangle::new(square, border))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rows;

    #[test]
    fn rows_wrap_when_the_width_is_used_up() {
        // PAD 8 each side: 300 px hold 100 + 30 + 100, not a third entry.
        assert_eq!(rows(&[100, 100, 100], 300), vec![vec![0, 1], vec![2]]);
        assert_eq!(rows(&[100, 100, 100], 1000), vec![vec![0, 1, 2]]);
        // An entry wider than the strip gets a row of its own.
        assert_eq!(rows(&[500, 10], 300), vec![vec![0], vec![1]]);
        assert!(rows(&[], 300).is_empty());
    }
}
