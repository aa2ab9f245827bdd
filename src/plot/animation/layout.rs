//! Where everything sits in a frame: the panels, the oblique view of the arm, the φ–ω map
//! and the plane-P inset, in pixels.

use super::*;

/// A pixel rectangle: left, top, right, bottom.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rect {
    pub(super) l: i32,
    pub(super) t: i32,
    pub(super) r: i32,
    pub(super) b: i32,
}

impl Rect {
    pub(super) fn w(&self) -> f64 {
        f64::from(self.r - self.l)
    }
    pub(super) fn h(&self) -> f64 {
        f64::from(self.b - self.t)
    }
}

/// Pixel mappings shared by the background and the frames.
pub(super) struct Layout {
    /// 3-D panel.
    pub(super) arm: Rect,
    /// The part of it the arm is projected into (all of it, but the clearance bar's strip).
    pub(super) view: Rect,
    /// The clearance colour bar, with a collision check.
    pub(super) bar: Option<Rect>,
    /// The box of everything drawn (world, mm), grown by a tenth: a half-space's patch.
    pub(super) bounds: ([f64; 3], [f64; 3]),
    /// The base frame (origin, rotation columns) when the scene is drawn in the world.
    pub(super) base: Option<[[f64; 3]; 4]>,
    pub(super) centre: [f64; 3],
    pub(super) scale: f64,
    pub(super) ground: f64,
    pub(super) grid: [f64; 4],
    /// Plot box of the map.
    pub(super) map: Rect,
    pub(super) t_range: (f64, f64),
    /// Four-bar panel plot box and its (h, z) → px mapping.
    pub(super) plane: Rect,
    pub(super) plane_origin: (f64, f64),
    pub(super) plane_scale: f64,
    /// Readouts column.
    pub(super) text: Rect,
}

pub(super) fn to_px(x: f64, y: f64) -> Px {
    (x.round() as i32, y.round() as i32)
}

impl Layout {
    pub(super) fn new(scene: &Scene) -> Layout {
        let arm = Rect {
            l: 0,
            t: 44,
            r: 620,
            b: 640,
        };
        let (view, bar) = if scene.collision.is_some() {
            let bar = Rect {
                l: 560,
                t: 130,
                r: 574,
                b: 560,
            };
            (Rect { r: 540, ..arm }, Some(bar))
        } else {
            (arm, None)
        };
        // Every point drawn, with the radius of the solid around it (mm).
        let mut pts: Vec<([f64; 3], f64)> = Vec::new();
        for s in &scene.samples {
            pts.extend(drawn(s).into_iter().map(|p| (p, 0.0)));
        }
        if let Some(c) = &scene.collision {
            pts.extend(c.obstacles.iter().flat_map(solid_points));
            // Moving obstacles: wherever a frame has them.
            for s in &scene.samples {
                pts.extend(s.obstacles.iter().flatten().flat_map(solid_points));
            }
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (p, r) in &pts {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k] - r);
                hi[k] = hi[k].max(p[k] + r);
            }
        }
        let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let mut radius = 1e-9f64;
        for (p, r) in &pts {
            let d = ((p[0] - centre[0]).powi(2)
                + (p[1] - centre[1]).powi(2)
                + (p[2] - centre[2]).powi(2))
            .sqrt();
            radius = radius.max(d + r);
        }
        let grow = [0, 1, 2].map(|k| (0.1 * (hi[k] - lo[k])).max(5.0));
        let bounds = (
            [0, 1, 2].map(|k| lo[k] - grow[k]),
            [0, 1, 2].map(|k| hi[k] + grow[k]),
        );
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
            view,
            bar,
            bounds,
            base: scene.frames.as_ref().map(|f| f.base),
            centre,
            scale: 0.44 * view.w().min(view.h()) / radius,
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

    pub(super) fn project(&self, p: [f64; 3]) -> Px {
        let (x, y) = self.project_f(p);
        to_px(x, y)
    }

    /// A point of frame 0 in the world (the base frame's pose; itself without one).
    pub(super) fn to_world(&self, p: [f64; 3]) -> [f64; 3] {
        match &self.base {
            None => p,
            Some([o, x, y, z]) => [0, 1, 2].map(|k| o[k] + x[k] * p[0] + y[k] * p[1] + z[k] * p[2]),
        }
    }

    /// [`Self::project`] before rounding to pixels.
    pub(super) fn project_f(&self, p: [f64; 3]) -> (f64, f64) {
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
        let cx = 0.5 * f64::from(self.view.l + self.view.r);
        let cy = 0.5 * f64::from(self.view.t + self.view.b);
        (cx + self.scale * sx, cy - self.scale * sy)
    }

    pub(super) fn map_px(&self, t: f64, phi: f64) -> Px {
        let (t0, t1) = self.t_range;
        let m = self.map;
        to_px(
            f64::from(m.l) + (t - t0) / (t1 - t0) * m.w(),
            f64::from(m.b) - (phi + PI) / (2.0 * PI) * m.h(),
        )
    }

    pub(super) fn plane_px(&self, h: f64, z: f64) -> Px {
        let p = self.plane;
        to_px(
            f64::from(p.l) + (h - self.plane_origin.0) * self.plane_scale,
            f64::from(p.b) - (z - self.plane_origin.1) * self.plane_scale,
        )
    }
}

/// (h, z) of `p` in plane P through the joint-1 axis and `w`: h along (w_x, w_y, 0)/r.
pub(super) fn plane_coords(w: [f64; 3], p: [f64; 3]) -> (f64, f64) {
    let r = w[0].hypot(w[1]);
    if r > 1e-12 {
        ((p[0] * w[0] + p[1] * w[1]) / r, p[2])
    } else {
        (p[0].hypot(p[1]), p[2])
    }
}

/// The points O, S, A, E, W, TCP a sample is drawn with: its world points, or (a robot
/// with the model's frames) its points and W.
pub(super) fn drawn(s: &SceneSample) -> [[f64; 3]; 6] {
    match s.world {
        Some(w) => w,
        None => {
            let p = s.points;
            [p[0], p[1], p[2], p[3], p[4], p[4]]
        }
    }
}

/// Points of an obstacle with the radius around each that covers it (none for a
/// half-space, which is unbounded).
fn solid_points(s: &crate::collision::Shape) -> Vec<([f64; 3], f64)> {
    use crate::collision::Shape;
    let v = |p: &nalgebra::Vector3<f64>| [p.x, p.y, p.z];
    match s {
        Shape::Sphere { center, radius } => vec![(v(center), *radius)],
        Shape::Box {
            center,
            half_extents,
            ..
        } => vec![(v(center), half_extents.norm())],
        Shape::Capsule { a, b, radius } | Shape::Cylinder { a, b, radius } => {
            vec![(v(a), *radius), (v(b), *radius)]
        }
        Shape::HalfSpace { .. } => Vec::new(),
    }
}
