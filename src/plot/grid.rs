//! Grids of line charts.

use super::legend;
use super::{draw_err, text_style, Figure, LineChart, TITLE_FONT_PX};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Several [`LineChart`]s stacked in rows, each row split evenly among its charts
/// (e.g. layout `[1, 2]`: one wide chart above two), with an optional overall title.
/// When every chart has a legend and all legends are the same, one legend strip is drawn
/// below the grid instead of one per chart.
#[derive(Debug, Clone, PartialEq)]
pub struct ChartGrid {
    /// Title above the grid (empty: none).
    pub title: String,
    /// The charts, row by row.
    pub charts: Vec<LineChart>,
    /// Number of charts in each row; rows share the height evenly.
    pub layout: Vec<usize>,
    /// Size of the whole figure in pixels.
    pub size: (u32, u32),
}

impl ChartGrid {
    /// `rows × cols` cells filled row-major with `charts` (extra cells blank), 1200 px wide
    /// per column up to two and 600 px high per row.
    #[must_use]
    pub fn new(title: impl Into<String>, charts: Vec<LineChart>, rows: usize, cols: usize) -> Self {
        let rows = rows.max(1);
        let cols = cols.max(1);
        ChartGrid {
            title: title.into(),
            charts,
            layout: vec![cols; rows],
            size: (1200 * cols.min(2) as u32, 600 * rows as u32),
        }
    }

    /// Charts laid out with `layout[i]` charts in row i (a zero entry is treated as 1).
    #[must_use]
    pub fn with_layout(mut self, layout: Vec<usize>) -> Self {
        let layout: Vec<usize> = layout.into_iter().map(|n| n.max(1)).collect();
        if !layout.is_empty() {
            self.layout = layout;
        }
        self
    }

    /// Set the size in pixels.
    #[must_use]
    pub fn with_size(mut self, w: u32, h: u32) -> Self {
        self.size = (w, h);
        self
    }
}

impl Figure for ChartGrid {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String> {
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, text_style(TITLE_FONT_PX + 4))
                .map_err(draw_err)?
        };
        let shared = self.shared_legend();
        let area = if shared.is_empty() {
            area
        } else {
            let (_, h) = area.dim_in_pixel();
            let strip = legend::strip_height(&area, &shared)?;
            let (top, bottom) = area.split_vertically(h.saturating_sub(strip));
            legend::draw_below(&bottom, &shared)?;
            top
        };
        let rows = area.split_evenly((self.layout.len(), 1));
        let mut charts = self.charts.iter();
        for (row, &n) in rows.iter().zip(self.layout.iter()) {
            for cell in row.split_evenly((1, n)) {
                match charts.next() {
                    Some(chart) if shared.is_empty() => chart.draw_on(&cell)?,
                    Some(chart) => chart.draw_chart(&cell)?,
                    None => return Ok(()),
                }
            }
        }
        Ok(())
    }
}

impl ChartGrid {
    /// The legend all charts share (every chart has one and they are equal), else empty.
    fn shared_legend(&self) -> Vec<legend::Entry> {
        let Some(first) = self.charts.first() else {
            return Vec::new();
        };
        let entries = first.legend_entries();
        let same = self
            .charts
            .iter()
            .all(|c| c.legend.is_some() && c.legend_entries() == entries);
        if same {
            entries
        } else {
            Vec::new()
        }
    }
}
