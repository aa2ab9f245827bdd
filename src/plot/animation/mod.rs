//! The GIF of a plan: the arm moving along the path.
//!
//! Each frame (1280 × 640 px) shows, left, the arm as links O–S–A–E–W and joints in a fixed
//! oblique orthographic view (azimuth −0.9 rad, elevation 0.45 rad, the viewer's start
//! view) over a 10 mm ground grid, with its shadow, plane P of S, A, E, W, the frame-7
//! axes at W, the whole wrist path (grey) and the path so far (orange); right, the φ–ω map
//! of the [`Scene`] with the chosen φ(t) and a cursor at the current sample; below it the
//! four-bar plane P (coordinates h = horizontal distance from the joint-1 axis towards W,
//! and z) with S, A, E, W marked, and the readouts of the sample.
//!
//! Frames are drawn with plotters into RGB buffers in memory (`BitMapBackend::with_buffer`),
//! the static parts once into a background that each frame starts from. One 255-colour
//! palette (NeuQuant of `color_quant`, from the background and three frames) serves every
//! frame; after the first, a frame is the rectangle of the pixels that changed, the
//! unchanged ones transparent. The bytes are encoded with the `gif` crate; nothing is
//! written to a file here. Frames are drawn in parallel (rayon); the bytes do not depend
//! on the thread count.

mod background;
mod encode;
mod frame;
mod layout;
mod paint;
mod shapes;

pub use encode::gif;
pub use shapes::{clearance_colour, OBSTACLE};

use background::draw_background;
use frame::draw_frame;
use layout::{drawn, plane_coords, to_px, Layout, Rect};
use paint::{grey, path, text, text_pos, AXIS_COLOURS, ORANGE, SINGULAR};

use super::{draw_err, ensure_font, text_style, PALETTE};
use crate::error::{Error, Result};
use crate::resolver::{ClearanceSettings, Resolution};
use crate::robot::Robot;
use crate::view::{Scene, SceneSample};
use color_quant::NeuQuant;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rayon::prelude::*;
use std::collections::HashMap;
use std::f64::consts::PI;

/// Frame size, px.
pub const SIZE: (u32, u32) = (1280, 640);
/// Most frames of a GIF (fewer only when the plan has fewer samples).
pub const MAX_FRAMES: usize = 100;
/// Delay between frames, 1/100 s.
pub const FRAME_DELAY_CS: u16 = 8;
/// Delay on the last frame before the loop restarts, 1/100 s.
pub const LAST_FRAME_DELAY_CS: u16 = 150;

/// The fixed view: azimuth and elevation, rad.
const VIEW: (f64, f64) = (-0.9, 0.45);

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Px = (i32, i32);

fn err(reason: impl std::fmt::Display) -> Error {
    Error::Figure {
        name: "<gif>".into(),
        reason: reason.to_string(),
    }
}

/// The sample shown by each frame: `min(N, MAX_FRAMES)` evenly spaced indices, ends included.
#[must_use]
pub fn frame_samples(n: usize) -> Vec<usize> {
    let k = n.min(MAX_FRAMES);
    if k < 2 {
        return vec![0; k];
    }
    (0..k)
        .map(|f| ((f * (n - 1)) as f64 / (k - 1) as f64).round() as usize)
        .collect()
}

fn new_buffer() -> Vec<u8> {
    vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize]
}

fn render_background(scene: &Scene, lay: &Layout, title: &str) -> Result<Vec<u8>> {
    ensure_font()?;
    let mut buf = new_buffer();
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw_background(&root, scene, lay, title).map_err(err)?;
        root.present().map_err(|e| err(draw_err(e)))?;
    }
    Ok(buf)
}

fn render_on(background: &[u8], scene: &Scene, lay: &Layout, i: usize) -> Result<Vec<u8>> {
    let mut buf = background.to_vec();
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        draw_frame(&root, scene, lay, i).map_err(err)?;
        root.present().map_err(|e| err(draw_err(e)))?;
    }
    Ok(buf)
}

/// One frame (sample `i` of `scene`) as an RGB buffer of [`SIZE`], for looking at frames
/// or saving one as PNG with [`super::encode_png`].
pub fn frame_rgb(scene: &Scene, title: &str, i: usize) -> Result<Vec<u8>> {
    if i >= scene.samples.len() {
        return Err(err(format!(
            "sample {i} is past the last of {}",
            scene.samples.len()
        )));
    }
    let lay = Layout::new(scene);
    render_on(&render_background(scene, &lay, title)?, scene, &lay, i)
}

/// Where the world point `p` (mm) falls in the 3-D panel of the scene's frames, px (x
/// right, y down): for looking up what a frame drew there.
#[must_use]
pub fn frame_point(scene: &Scene, p: [f64; 3]) -> (i32, i32) {
    Layout::new(scene).project(p)
}

/// The scene of a resolution on `robot` (its samples, the user's joints, on its branch),
/// with the geometry of its collision check ([`Scene::of_robot`]).
pub fn resolution_scene(
    robot: &Robot,
    res: &Resolution,
    check: Option<&ClearanceSettings>,
) -> Result<Scene> {
    let samples: Vec<(f64, f64, [f64; 7])> =
        res.samples.iter().map(|s| (s.t, s.phi, s.joints)).collect();
    Scene::of_robot(robot, res.branch, &samples, check)
}

/// The GIF of a resolution on `robot` with its collision check, titled `title`, as the
/// file `{title}_arm.gif` (name, bytes) for [`crate::output::write_set`].
pub fn gif_file(
    robot: &Robot,
    res: &Resolution,
    check: Option<&ClearanceSettings>,
    title: &str,
) -> Result<(String, Vec<u8>)> {
    Ok((
        format!("{title}_arm.gif"),
        gif(&resolution_scene(robot, res, check)?, title)?,
    ))
}
