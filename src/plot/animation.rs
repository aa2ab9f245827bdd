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

use super::{draw_err, ensure_font, text_style, PALETTE};
use crate::arm::Arm;
use crate::error::{Error, Result};
use crate::resolver::Resolution;
use crate::view::Scene;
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

/// A pixel rectangle: left, top, right, bottom.
#[derive(Debug, Clone, Copy)]
struct Rect {
    l: i32,
    t: i32,
    r: i32,
    b: i32,
}

impl Rect {
    fn w(&self) -> f64 {
        f64::from(self.r - self.l)
    }
    fn h(&self) -> f64 {
        f64::from(self.b - self.t)
    }
}

/// Pixel mappings shared by the background and the frames.
struct Layout {
    /// 3-D panel.
    arm: Rect,
    centre: [f64; 3],
    scale: f64,
    ground: f64,
    grid: [f64; 4],
    /// Plot box of the map.
    map: Rect,
    t_range: (f64, f64),
    /// Four-bar panel plot box and its (h, z) → px mapping.
    plane: Rect,
    plane_origin: (f64, f64),
    plane_scale: f64,
    /// Readouts column.
    text: Rect,
}

fn to_px(x: f64, y: f64) -> Px {
    (x.round() as i32, y.round() as i32)
}

impl Layout {
    fn new(scene: &Scene) -> Layout {
        let arm = Rect {
            l: 0,
            t: 44,
            r: 620,
            b: 640,
        };
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for s in &scene.samples {
            for p in &s.points {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let mut radius = 1e-9f64;
        for s in &scene.samples {
            for p in &s.points {
                let d = ((p[0] - centre[0]).powi(2)
                    + (p[1] - centre[1]).powi(2)
                    + (p[2] - centre[2]).powi(2))
                .sqrt();
                radius = radius.max(d);
            }
        }
        let g = 10.0;
        let grid = [
            (lo[0].min(-g) / g).floor() * g,
            (hi[0].max(g) / g).ceil() * g,
            (lo[1].min(-g) / g).floor() * g,
            (hi[1].max(g) / g).ceil() * g,
        ];
        // Four-bar plane extents over the whole path.
        let (mut h0, mut h1, mut z0, mut z1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for s in &scene.samples {
            for p in &s.points {
                let (h, z) = plane_coords(s.points[4], *p);
                h0 = h0.min(h);
                h1 = h1.max(h);
                z0 = z0.min(z);
                z1 = z1.max(z);
            }
        }
        let plane = Rect {
            l: 648,
            t: 436,
            r: 948,
            b: 620,
        };
        let pad = 6.0;
        let plane_scale =
            (plane.w() / (h1 - h0 + 2.0 * pad)).min(plane.h() / (z1 - z0 + 2.0 * pad));
        let plane_origin = (
            0.5 * (h0 + h1) - 0.5 * plane.w() / plane_scale,
            0.5 * (z0 + z1) - 0.5 * plane.h() / plane_scale,
        );
        let n = scene.samples.len();
        Layout {
            arm,
            centre,
            scale: 0.44 * arm.w().min(arm.h()) / radius,
            ground: lo[2].min(0.0),
            grid,
            map: Rect {
                l: 700,
                t: 80,
                r: 1150,
                b: 320,
            },
            t_range: (scene.samples[0].t, scene.samples[n - 1].t),
            plane,
            plane_origin,
            plane_scale,
            text: Rect {
                l: 975,
                t: 412,
                r: 1275,
                b: 635,
            },
        }
    }

    fn project(&self, p: [f64; 3]) -> Px {
        let (az, el) = VIEW;
        let (sa, ca) = az.sin_cos();
        let (se, ce) = el.sin_cos();
        let (x, y, z) = (
            p[0] - self.centre[0],
            p[1] - self.centre[1],
            p[2] - self.centre[2],
        );
        let sx = -sa * x + ca * y;
        let fwd = ca * x + sa * y;
        let sy = -se * fwd + ce * z;
        let cx = 0.5 * f64::from(self.arm.l + self.arm.r);
        let cy = 0.5 * f64::from(self.arm.t + self.arm.b);
        to_px(cx + self.scale * sx, cy - self.scale * sy)
    }

    fn map_px(&self, t: f64, phi: f64) -> Px {
        let (t0, t1) = self.t_range;
        let m = self.map;
        to_px(
            f64::from(m.l) + (t - t0) / (t1 - t0) * m.w(),
            f64::from(m.b) - (phi + PI) / (2.0 * PI) * m.h(),
        )
    }

    fn plane_px(&self, h: f64, z: f64) -> Px {
        let p = self.plane;
        to_px(
            f64::from(p.l) + (h - self.plane_origin.0) * self.plane_scale,
            f64::from(p.b) - (z - self.plane_origin.1) * self.plane_scale,
        )
    }
}

/// (h, z) of `p` in plane P through the joint-1 axis and `w`: h along (w_x, w_y, 0)/r.
fn plane_coords(w: [f64; 3], p: [f64; 3]) -> (f64, f64) {
    let r = w[0].hypot(w[1]);
    if r > 1e-12 {
        ((p[0] * w[0] + p[1] * w[1]) / r, p[2])
    } else {
        (p[0].hypot(p[1]), p[2])
    }
}

fn grey(v: u8) -> RGBColor {
    RGBColor(v, v, v)
}

const ORANGE: RGBColor = RGBColor(213, 94, 0);
const SINGULAR: RGBColor = RGBColor(220, 20, 60);
const AXIS_COLOURS: [RGBColor; 3] = [
    RGBColor(198, 40, 40),
    RGBColor(46, 125, 50),
    RGBColor(21, 101, 192),
];

fn text(area: &Area, s: &str, px: u32, at: Px) -> std::result::Result<(), String> {
    area.draw(&Text::new(s.to_string(), at, text_style(px)))
        .map_err(draw_err)
}

fn text_pos(area: &Area, s: &str, px: u32, at: Px, pos: Pos) -> std::result::Result<(), String> {
    area.draw(&Text::new(
        s.to_string(),
        at,
        text_style(px).pos(pos).color(&BLACK),
    ))
    .map_err(draw_err)
}

/// A polyline. Thick ones are drawn segment by segment, skipping zero-length segments:
/// plotters' joins of a thick polyline spike at a repeated point or a 180° turn.
fn path(area: &Area, pts: Vec<Px>, style: ShapeStyle) -> std::result::Result<(), String> {
    if style.stroke_width <= 1 {
        return area.draw(&PathElement::new(pts, style)).map_err(draw_err);
    }
    for seg in pts.windows(2) {
        if seg[0] != seg[1] {
            area.draw(&PathElement::new(vec![seg[0], seg[1]], style))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Everything that does not change between frames.
fn draw_background(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
    title: &str,
) -> std::result::Result<(), String> {
    area.fill(&WHITE).map_err(draw_err)?;
    let b = scene.branch;
    text(
        area,
        &format!(
            "{title}: the arm along the planned path (branch {:+},{:+},{:+})",
            b[0], b[1], b[2]
        ),
        26,
        (16, 8),
    )?;
    // 3-D panel: ground grid, base axes, the whole wrist path.
    let g = lay.grid;
    let z = lay.ground;
    let mut x = g[0];
    while x <= g[1] + 1e-9 {
        path(
            area,
            vec![lay.project([x, g[2], z]), lay.project([x, g[3], z])],
            grey(225).stroke_width(1),
        )?;
        x += 10.0;
    }
    let mut y = g[2];
    while y <= g[3] + 1e-9 {
        path(
            area,
            vec![lay.project([g[0], y, z]), lay.project([g[1], y, z])],
            grey(225).stroke_width(1),
        )?;
        y += 10.0;
    }
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        let mut e = [0.0; 3];
        e[k] = 15.0;
        let q = lay.project(e);
        path(
            area,
            vec![lay.project([0.0; 3]), q],
            AXIS_COLOURS[k].stroke_width(2),
        )?;
        area.draw(&Text::new(
            name.to_string(),
            (q.0 + 4, q.1 - 18),
            text_style(18).color(&AXIS_COLOURS[k]),
        ))
        .map_err(draw_err)?;
    }
    path(
        area,
        scene
            .samples
            .iter()
            .map(|s| lay.project(s.points[4]))
            .collect(),
        grey(185).stroke_width(2),
    )?;
    text(
        area,
        &format!(
            "grid 10 mm on z = {:.0} mm with the arm's shadow; thin grey: whole wrist path",
            z
        ),
        16,
        (12, lay.arm.b - 24),
    )?;
    draw_map_background(area, scene, lay)?;
    // Four-bar panel frame.
    let p = lay.plane;
    text(
        area,
        "four-bar plane P of S, A, E, W",
        16,
        (p.l - 8, p.t - 30),
    )?;
    area.draw(&Rectangle::new(
        [(p.l, p.t), (p.r, p.b)],
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    let (zlo, zhi) = (
        lay.plane_origin.1,
        lay.plane_origin.1 + p.h() / lay.plane_scale,
    );
    path(
        area,
        vec![lay.plane_px(0.0, zlo), lay.plane_px(0.0, zhi)],
        grey(150).stroke_width(1),
    )?;
    text(
        area,
        "joint-1 axis",
        13,
        (lay.plane_px(0.0, zhi).0 + 4, p.b - 18),
    )?;
    text_pos(
        area,
        "h (mm): from the joint-1 axis towards W →",
        13,
        (p.r, p.b + 3),
        Pos::new(HPos::Right, VPos::Top),
    )?;
    text(area, "z ↑", 13, (p.l - 26, p.t))?;
    Ok(())
}

fn draw_map_background(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
) -> std::result::Result<(), String> {
    let m = lay.map;
    let map = &scene.map;
    text(
        area,
        "manipulability ω over t and φ (re-evaluated, 2° rows)",
        18,
        (m.l - 60, m.t - 32),
    )?;
    let nc = map.times.len();
    let nr = map.phis.len();
    let wmax = if map.omega_max > 0.0 {
        map.omega_max
    } else {
        1.0
    };
    for c in 0..nc {
        let x0 = m.l + (c as f64 * m.w() / nc as f64).round() as i32;
        let x1 = m.l + ((c + 1) as f64 * m.w() / nc as f64).round() as i32;
        for r in 0..nr {
            // Row r covers φ in (φ_r − 2π/M, φ_r].
            let y0 = m.b - ((r + 1) as f64 * m.h() / nr as f64).round() as i32;
            let y1 = m.b - (r as f64 * m.h() / nr as f64).round() as i32;
            let col = match map.omega[c * nr + r] {
                Some(w) => ViridisRGB::get_color_normalized(w, 0.0, wmax),
                None => grey(230),
            };
            area.draw(&Rectangle::new([(x0, y0), (x1, y1)], col.filled()))
                .map_err(draw_err)?;
        }
    }
    for s in &map.singular {
        area.draw(&Circle::new(lay.map_px(s[0], s[1]), 2, SINGULAR.filled()))
            .map_err(draw_err)?;
    }
    // The chosen φ(t), broken where it wraps.
    let mut runs: Vec<Vec<Px>> = vec![Vec::new()];
    for (i, s) in scene.samples.iter().enumerate() {
        if i > 0 && (s.phi - scene.samples[i - 1].phi).abs() > PI {
            runs.push(Vec::new());
        }
        if let Some(r) = runs.last_mut() {
            r.push(lay.map_px(s.t, s.phi));
        }
    }
    for r in runs {
        path(area, r.clone(), BLACK.stroke_width(4))?;
        path(area, r, WHITE.stroke_width(2))?;
    }
    area.draw(&Rectangle::new(
        [(m.l, m.t), (m.r, m.b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    let (t0, t1) = lay.t_range;
    for k in 0..=5 {
        let t = t0 + f64::from(k) / 5.0 * (t1 - t0);
        let (x, _) = lay.map_px(t, -PI);
        path(area, vec![(x, m.b), (x, m.b + 5)], BLACK.stroke_width(1))?;
        let label = if t1 - t0 >= 10.0 {
            format!("{t:.0}")
        } else {
            format!("{t:.1}")
        };
        text_pos(
            area,
            &label,
            15,
            (x, m.b + 8),
            Pos::new(HPos::Center, VPos::Top),
        )?;
    }
    text_pos(
        area,
        "t (s)",
        16,
        ((m.l + m.r) / 2, m.b + 28),
        Pos::new(HPos::Center, VPos::Top),
    )?;
    for p in -3..=3 {
        let (_, y) = lay.map_px(t0, f64::from(p));
        path(area, vec![(m.l - 5, y), (m.l, y)], BLACK.stroke_width(1))?;
        text_pos(
            area,
            &p.to_string(),
            15,
            (m.l - 8, y),
            Pos::new(HPos::Right, VPos::Center),
        )?;
    }
    text_pos(
        area,
        "φ (rad)",
        16,
        (m.l - 34, m.t - 6),
        Pos::new(HPos::Left, VPos::Bottom),
    )?;
    // Colour bar.
    let (cx0, cx1) = (m.r + 18, m.r + 34);
    for y in m.t..m.b {
        let f = f64::from(m.b - y) / m.h();
        area.draw(&Rectangle::new(
            [(cx0, y), (cx1, y + 1)],
            ViridisRGB::get_color_normalized(f, 0.0, 1.0).filled(),
        ))
        .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new(
        [(cx0, m.t), (cx1, m.b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    for k in 0..=4 {
        let y = m.b - (f64::from(k) / 4.0 * m.h()).round() as i32;
        text_pos(
            area,
            &format!("{:.0}", f64::from(k) / 4.0 * wmax),
            14,
            (cx1 + 5, y),
            Pos::new(HPos::Left, VPos::Center),
        )?;
    }
    text_pos(
        area,
        "ω (mm³)",
        15,
        (cx0 - 4, m.t - 6),
        Pos::new(HPos::Left, VPos::Bottom),
    )?;
    // Legend, below the axis label (off the data).
    let ly = m.b + 50;
    area.draw(&Rectangle::new(
        [(m.l, ly), (m.l + 12, ly + 12)],
        grey(230).filled(),
    ))
    .map_err(draw_err)?;
    area.draw(&Rectangle::new(
        [(m.l, ly), (m.l + 12, ly + 12)],
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    text(area, "no IK solution", 14, (m.l + 18, ly - 1))?;
    area.draw(&Circle::new((m.l + 146, ly + 6), 3, SINGULAR.filled()))
        .map_err(draw_err)?;
    text(area, "predicted singular φ", 14, (m.l + 154, ly - 1))?;
    path(
        area,
        vec![(m.l + 318, ly + 6), (m.l + 342, ly + 6)],
        BLACK.stroke_width(4),
    )?;
    path(
        area,
        vec![(m.l + 318, ly + 6), (m.l + 342, ly + 6)],
        WHITE.stroke_width(2),
    )?;
    text(area, "chosen φ(t)", 14, (m.l + 348, ly - 1))?;
    Ok(())
}

/// What changes from frame to frame: sample `i`.
fn draw_frame(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
    i: usize,
) -> std::result::Result<(), String> {
    let s = &scene.samples[i];
    let w = s.points[4];
    // Plane P through the joint-1 axis and W.
    let r = w[0].hypot(w[1]);
    if r > 1e-9 {
        let u = [w[0] / r, w[1] / r];
        let (mut h0, mut h1, mut v1) = (0.0f64, 0.0f64, lay.ground);
        for p in &s.points {
            let (h, v) = plane_coords(w, *p);
            h0 = h0.min(h);
            h1 = h1.max(h);
            v1 = v1.max(v);
        }
        let (h0, h1, v0, v1) = (h0 - 5.0, h1 + 5.0, lay.ground, v1 + 5.0);
        let c = |h: f64, v: f64| lay.project([h * u[0], h * u[1], v]);
        let quad = vec![c(h0, v0), c(h1, v0), c(h1, v1), c(h0, v1)];
        area.draw(&Polygon::new(quad.clone(), PALETTE[2].mix(0.12).filled()))
            .map_err(draw_err)?;
        let mut closed = quad.clone();
        closed.push(quad[0]);
        path(area, closed, PALETTE[2].mix(0.5).stroke_width(1))?;
    }
    // Path so far, shadow, links, joints.
    path(
        area,
        scene.samples[..=i]
            .iter()
            .map(|x| lay.project(x.points[4]))
            .collect(),
        ORANGE.stroke_width(3),
    )?;
    path(
        area,
        s.points
            .iter()
            .map(|p| lay.project([p[0], p[1], lay.ground]))
            .collect(),
        grey(205).stroke_width(4),
    )?;
    let px: Vec<Px> = s.points.iter().map(|p| lay.project(*p)).collect();
    path(area, px.clone(), PALETTE[0].stroke_width(6))?;
    area.draw(&DashedPathElement::new(
        vec![px[1], px[4]],
        6,
        5,
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    for (k, p) in px.iter().enumerate() {
        area.draw(&Circle::new(
            *p,
            if k == 0 { 4 } else { 6 },
            grey(30).filled(),
        ))
        .map_err(draw_err)?;
        text(area, ["O", "S", "A", "E", "W"][k], 18, (p.0 + 8, p.1 - 24))?;
    }
    for k in 0..3 {
        let a = s.tool[k];
        let l = if k == 2 { 10.0 } else { 6.0 };
        path(
            area,
            vec![
                px[4],
                lay.project([w[0] + l * a[0], w[1] + l * a[1], w[2] + l * a[2]]),
            ],
            AXIS_COLOURS[k].stroke_width(3),
        )?;
    }
    text(
        area,
        &format!("t = {:.2} s   φ = {:+.3} rad", s.t, s.phi),
        20,
        (16, lay.arm.t + 4),
    )?;
    // Map cursor.
    let m = lay.map;
    let (cx, cy) = lay.map_px(s.t, s.phi);
    path(area, vec![(cx, m.t), (cx, m.b)], ORANGE.stroke_width(2))?;
    area.draw(&Circle::new((cx, cy), 7, ORANGE.stroke_width(3)))
        .map_err(draw_err)?;
    // Four-bar plane.
    let q: Vec<Px> = s.points[1..]
        .iter()
        .map(|p| {
            let (h, z) = plane_coords(w, *p);
            lay.plane_px(h, z)
        })
        .collect();
    area.draw(&DashedPathElement::new(
        vec![q[0], q[3]],
        6,
        5,
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    path(area, q.clone(), PALETTE[0].stroke_width(4))?;
    for (k, p) in q.iter().enumerate() {
        area.draw(&Circle::new(*p, 5, grey(30).filled()))
            .map_err(draw_err)?;
        text(area, ["S", "A", "E", "W"][k], 16, (p.0 + 7, p.1 - 20))?;
    }
    // Readouts.
    let tx = lay.text;
    let mut lines = vec![
        format!("sample {} / {}", i + 1, scene.samples.len()),
        format!("t = {:.3} s, φ = {:+.4} rad", s.t, s.phi),
    ];
    for j in [0usize, 4] {
        let end = (j + 4).min(7);
        let parts: Vec<String> = (j..end)
            .map(|k| format!("θ{} {:+.3}", k + 1, s.joints[k]))
            .collect();
        lines.push(parts.join("  "));
    }
    lines.push(format!("ω = {:.1} mm³", s.omega));
    lines.push(format!("σ_min(J) = {:.4}", s.sigma_min));
    lines.push(match (s.singular_phi, s.singular_distance) {
        (Some(p), Some(d)) => format!("nearest singular φ {p:+.3} rad (Δ {d:.3})"),
        _ => "no singular φ on this branch".to_string(),
    });
    for (k, l) in lines.iter().enumerate() {
        text(area, l, 15, (tx.l, tx.t + 22 * k as i32))?;
    }
    Ok(())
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

/// Palette indices of frames drawn over one background: a pixel equal to the
/// background's takes the background's index; the others are looked up with NeuQuant.
/// Pure (the result depends on the pixels alone), so frames can be indexed in parallel.
struct Indexer {
    nq: NeuQuant,
    bg: Vec<u8>,
    bg_idx: Vec<u8>,
}

impl Indexer {
    fn new(nq: NeuQuant, bg: Vec<u8>) -> Indexer {
        let mut cache = HashMap::new();
        let bg_idx = bg
            .chunks_exact(3)
            .map(|p| Self::lookup(&nq, &mut cache, p))
            .collect();
        Indexer { nq, bg, bg_idx }
    }

    fn lookup(nq: &NeuQuant, cache: &mut HashMap<[u8; 3], u8>, p: &[u8]) -> u8 {
        *cache
            .entry([p[0], p[1], p[2]])
            .or_insert_with(|| nq.index_of(&[p[0], p[1], p[2], 255]) as u8)
    }

    fn indices(&self, frame: &[u8]) -> Vec<u8> {
        let mut cache = HashMap::new();
        let mut out = self.bg_idx.clone();
        // Byte-wise comparison of the three channels (a slice `==` calls memcmp per pixel).
        for (k, (p, b)) in frame
            .chunks_exact(3)
            .zip(self.bg.chunks_exact(3))
            .enumerate()
        {
            if p[0] != b[0] || p[1] != b[1] || p[2] != b[2] {
                out[k] = Self::lookup(&self.nq, &mut cache, p);
            }
        }
        out
    }
}

/// Frames drawn, indexed and LZW-compressed in parallel per batch (bounded memory: a
/// batch of index buffers at a time); the encoder writes them in order.
const BATCH: usize = 16;

/// The GIF of `scene` (see the module docs), titled `title`, as bytes.
///
/// Frames are drawn, indexed and compressed on rayon's pool; each depends on its sample
/// alone and they are written in frame order, so the bytes do not depend on the thread
/// count.
pub fn gif(scene: &Scene, title: &str) -> Result<Vec<u8>> {
    let lay = Layout::new(scene);
    let bg = render_background(scene, &lay, title)?;
    let frames = frame_samples(scene.samples.len());
    // Palette from the background and three frames; pixels that differ from the
    // background (the arm, the cursor) weighted 4× so their colours get entries.
    let mut rgba = Vec::new();
    let push = |rgba: &mut Vec<u8>, p: &[u8]| rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
    for p in bg.chunks_exact(3) {
        push(&mut rgba, p);
    }
    let picks: Vec<usize> = [0, frames.len() / 2, frames.len().saturating_sub(1)]
        .iter()
        .filter_map(|&f| frames.get(f).copied())
        .collect();
    let sampled = picks
        .par_iter()
        .map(|&i| render_on(&bg, scene, &lay, i))
        .collect::<Result<Vec<_>>>()?;
    for fr in &sampled {
        for (p, q) in fr.chunks_exact(3).zip(bg.chunks_exact(3)) {
            if p != q {
                for _ in 0..4 {
                    push(&mut rgba, p);
                }
            }
        }
    }
    drop(sampled);
    let nq = NeuQuant::new(10, 255, &rgba);
    drop(rgba);
    let mut palette = nq.color_map_rgb();
    palette.resize(256 * 3, 0);
    let indexer = Indexer::new(nq, bg);
    let (w, h) = (SIZE.0 as u16, SIZE.1 as u16);
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w, h, &palette).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        // Frame f's rectangle is against frame f − 1: the last index buffer of a batch is
        // kept for the next.
        let mut prev: Option<Vec<u8>> = None;
        for start in (0..frames.len()).step_by(BATCH) {
            let end = (start + BATCH).min(frames.len());
            let idx = frames[start..end]
                .par_iter()
                .map(|&i| Ok(indexer.indices(&render_on(&indexer.bg, scene, &lay, i)?)))
                .collect::<Result<Vec<_>>>()?;
            let encoded: Vec<gif::Frame<'static>> = (start..end)
                .into_par_iter()
                .map(|f| {
                    let cur = &idx[f - start];
                    let delay = if f + 1 == frames.len() {
                        LAST_FRAME_DELAY_CS
                    } else {
                        FRAME_DELAY_CS
                    };
                    let before = if f == start {
                        prev.as_deref()
                    } else {
                        Some(idx[f - start - 1].as_slice())
                    };
                    let mut frame = match before {
                        None => gif::Frame {
                            width: w,
                            height: h,
                            delay,
                            buffer: std::borrow::Cow::Owned(cur.clone()),
                            ..gif::Frame::default()
                        },
                        Some(p) => changed_rect(p, cur, w as usize, h as usize, delay),
                    };
                    frame.make_lzw_pre_encoded();
                    frame
                })
                .collect();
            for frame in &encoded {
                enc.write_lzw_pre_encoded_frame(frame).map_err(err)?;
            }
            prev = idx.into_iter().last();
        }
    }
    Ok(out)
}

/// The index of the transparent colour (the palette has 255 colours).
const TRANSPARENT: u8 = 255;

/// The rectangle of the pixels that changed from `prev` to `cur`, the rest transparent.
fn changed_rect(prev: &[u8], cur: &[u8], w: usize, h: usize, delay: u16) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if prev[y * w + x] != cur[y * w + x] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let k = y * w + x;
            buf.push(if prev[k] == cur[k] {
                TRANSPARENT
            } else {
                cur[k]
            });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        delay,
        transparent: Some(TRANSPARENT),
        dispose: gif::DisposalMethod::Keep,
        buffer: std::borrow::Cow::Owned(buf),
        ..gif::Frame::default()
    }
}

/// The scene of a resolution on `arm` (its samples on its branch).
pub fn resolution_scene(arm: &Arm, res: &Resolution) -> Result<Scene> {
    let samples: Vec<(f64, f64, [f64; 7])> =
        res.samples.iter().map(|s| (s.t, s.phi, s.joints)).collect();
    Scene::new(arm, res.branch, &samples)
}

/// The GIF of a resolution on `arm`, titled `title`, as the file `{title}_arm.gif`
/// (name, bytes) for [`crate::output::write_set`].
pub fn gif_file(arm: &Arm, res: &Resolution, title: &str) -> Result<(String, Vec<u8>)> {
    Ok((
        format!("{title}_arm.gif"),
        gif(&resolution_scene(arm, res)?, title)?,
    ))
}
