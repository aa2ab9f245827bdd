//! Figures: the shared style and the file writers; [`series`] draws line charts,
//! [`heatmap`] the φ–ω map, [`legend`] the legends (always outside the data area).
//!
//! Everything is drawn with plotters into an in-memory RGB buffer
//! (`BitMapBackend::with_buffer`), encoded with the `png` crate, and, for the same
//! figure, into an SVG string (`SVGBackend`). Files are written by the one writer,
//! [`crate::output::write_set`], so a reader never sees half a figure.
//! Text uses DejaVu Sans (from the `dejavu` crate), registered once with plotters'
//! `ab_glyph` font table under the family name [`FONT_FAMILY`]; no system font is needed.
//!
//! To add a figure kind, implement [`Figure`] (and [`Figure::finish_svg`] if the SVG needs
//! post-processing, as the heatmap's embedded raster does) and call [`save`]; use
//! [`text_style`] with the `*_FONT_PX` sizes, [`palette`] and [`grid_style`] so all figures
//! look alike.

// `!(x > y)` is used on purpose below: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod animation;
pub mod clearance;
mod clip;
pub mod figures;
mod grid;
pub mod heatmap;
pub mod legend;
pub mod mvc;
pub mod series;

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

pub use legend::Legend;
pub use series::{ChartGrid, LineChart, Series, SeriesStyle, VMarker};

/// Default figure size in pixels (width, height).
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);
/// Font family every figure uses (DejaVu Sans, registered by [`ensure_font`]).
pub const FONT_FAMILY: &str = "sans-serif";
/// Title font size, px.
pub const TITLE_FONT_PX: u32 = 32;
/// Axis-description font size, px.
pub const LABEL_FONT_PX: u32 = 26;
/// Tick-label font size, px.
pub const TICK_FONT_PX: u32 = 22;
/// Legend font size, px.
pub const LEGEND_FONT_PX: u32 = 22;
/// Font size of notes written inside the plot (marker annotations), px.
pub const NOTE_FONT_PX: u32 = 20;
/// Width of data lines, px.
pub const LINE_WIDTH: u32 = 3;

/// The Okabe-Ito colour-blind-safe palette (black last).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(240, 228, 66),  // yellow
    RGBColor(0, 0, 0),       // black
];

/// Text in [`FONT_FAMILY`] at `px` pixels, black.
#[must_use]
pub fn text_style(px: u32) -> TextStyle<'static> {
    (FONT_FAMILY, px).into_font().color(&BLACK)
}

/// Style of the light grid lines.
#[must_use]
pub fn grid_style() -> ShapeStyle {
    RGBColor(0, 0, 0).mix(0.08).stroke_width(1)
}

/// Style of the bold grid lines.
#[must_use]
pub fn bold_grid_style() -> ShapeStyle {
    RGBColor(0, 0, 0).mix(0.2).stroke_width(1)
}

/// The `i`-th colour of [`PALETTE`] (cycling).
#[must_use]
pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Register DejaVu Sans as [`FONT_FAMILY`] with plotters (once per process; later calls
/// return the first outcome).
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(|reason| Error::Figure {
            name: "<font>".into(),
            reason,
        })
}

/// Something that can draw itself on any plotters backend.
pub trait Figure {
    /// Size in pixels (width, height).
    fn size(&self) -> (u32, u32);
    /// Draw on `root` (already cleared to white). Errors are returned as text.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> std::result::Result<(), String>;
    /// Post-process the SVG document [`render_svg`] drew (e.g. put embedded raster images
    /// in place of their placeholders); the default returns it unchanged.
    fn finish_svg(&self, svg: String) -> std::result::Result<String, String> {
        Ok(svg)
    }
}

/// Turn a plotters drawing error into text.
pub fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

fn io_err(path: &Path, reason: impl std::fmt::Display) -> Error {
    Error::Figure {
        name: path.display().to_string(),
        reason: reason.to_string(),
    }
}

/// Render `fig` into an RGB buffer (3 bytes per pixel, row-major).
pub fn render_rgb<F: Figure>(fig: &F) -> Result<(Vec<u8>, u32, u32)> {
    ensure_font()?;
    let (w, h) = fig.size();
    if w == 0 || h == 0 || w > 20_000 || h > 20_000 {
        return Err(io_err(
            Path::new("<figure>"),
            format!("bad figure size {w}×{h}"),
        ));
    }
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let backend =
            BitMapBackend::<plotters::backend::RGBPixel>::with_buffer_and_format(&mut buf, (w, h))
                .map_err(|e| io_err(Path::new("<figure>"), e))?;
        let root = backend.into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| io_err(Path::new("<figure>"), draw_err(e)))?;
        fig.draw(&root)
            .map_err(|e| io_err(Path::new("<figure>"), e))?;
        root.present()
            .map_err(|e| io_err(Path::new("<figure>"), draw_err(e)))?;
    }
    Ok((buf, w, h))
}

/// `{stem}.png` (adaptive PNG filtering) and `{stem}.svg` of `fig`, drawn in parallel.
pub fn png_and_svg<F: Figure + Sync>(stem: &str, fig: &F) -> Result<Vec<(String, Vec<u8>)>> {
    use rayon::prelude::*;
    ensure_font()?;
    [false, true]
        .par_iter()
        .map(|&svg| {
            let bytes = if svg {
                render_svg(fig)?.into_bytes()
            } else {
                let (rgb, w, h) = render_rgb(fig)?;
                encode_png_with(&rgb, w, h, PngFilter::Adaptive)?
            };
            let ext = if svg { "svg" } else { "png" };
            Ok((format!("{stem}.{ext}"), bytes))
        })
        .collect()
}

/// Render `fig` as an SVG document.
pub fn render_svg<F: Figure>(fig: &F) -> Result<String> {
    ensure_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, fig.size()).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| io_err(Path::new("<svg>"), draw_err(e)))?;
        fig.draw(&root).map_err(|e| io_err(Path::new("<svg>"), e))?;
        root.present()
            .map_err(|e| io_err(Path::new("<svg>"), draw_err(e)))?;
    }
    fig.finish_svg(s).map_err(|e| io_err(Path::new("<svg>"), e))
}

/// How [`encode_png_with`] filters the rows before deflating.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PngFilter {
    /// The best of the five PNG filters per row: smallest files for line art (charts).
    Adaptive,
    /// Paeth on every row: as small for smooth colour fields (the heatmap) and faster.
    Paeth,
}

/// Encode an RGB buffer (3 bytes per pixel) as PNG, [`PngFilter::Adaptive`].
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    encode_png_with(rgb, width, height, PngFilter::Adaptive)
}

/// Encode an RGB buffer (3 bytes per pixel) as PNG with fast deflate (`fdeflate`) and
/// `filter`. (The best zlib level made Case 3's PNGs about half the size but cost ~0.4 s
/// of CPU per run.)
pub fn encode_png_with(rgb: &[u8], width: u32, height: u32, filter: PngFilter) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        match filter {
            PngFilter::Adaptive => enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive),
            PngFilter::Paeth => {
                enc.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
                enc.set_filter(png::FilterType::Paeth);
            }
        }
        let mut writer = enc
            .write_header()
            .map_err(|e| io_err(Path::new("<png>"), e))?;
        writer
            .write_image_data(rgb)
            .map_err(|e| io_err(Path::new("<png>"), e))?;
        writer.finish().map_err(|e| io_err(Path::new("<png>"), e))?;
    }
    Ok(out)
}

/// `path`'s directory and file name, for the one writer.
fn split(path: &Path) -> Result<(PathBuf, String)> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| {
            Error::io(
                path,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path"),
            )
        })?;
    Ok((dir, name))
}

/// Write `(path, bytes)` pairs of one directory as a set ([`crate::output::write_set`]).
fn write_files(dir: &Path, files: Vec<(String, Vec<u8>)>) -> Result<Vec<PathBuf>> {
    crate::output::write_set(dir, &files, &[])
}

/// Render `fig` and write it as a PNG at `path`.
pub fn save_png<F: Figure>(fig: &F, path: &Path) -> Result<()> {
    let (dir, name) = split(path)?;
    let (rgb, w, h) = render_rgb(fig)?;
    write_files(&dir, vec![(name, encode_png(&rgb, w, h)?)]).map(|_| ())
}

/// Render `fig` and write it as an SVG at `path`.
pub fn save_svg<F: Figure>(fig: &F, path: &Path) -> Result<()> {
    let (dir, name) = split(path)?;
    write_files(&dir, vec![(name, render_svg(fig)?.into_bytes())]).map(|_| ())
}

/// Write `fig` as `stem.png` and `stem.svg` (any extension of `stem` is replaced), both
/// or neither; returns the two paths.
pub fn save<F: Figure>(fig: &F, stem: &Path) -> Result<[PathBuf; 2]> {
    let png_path = stem.with_extension("png");
    let svg_path = stem.with_extension("svg");
    let (dir, png_name) = split(&png_path)?;
    let (_, svg_name) = split(&svg_path)?;
    let (rgb, w, h) = render_rgb(fig)?;
    let files = vec![
        (png_name, encode_png(&rgb, w, h)?),
        (svg_name, render_svg(fig)?.into_bytes()),
    ];
    write_files(&dir, files)?;
    Ok([png_path, svg_path])
}
