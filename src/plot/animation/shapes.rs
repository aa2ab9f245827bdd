//! The collision geometry in the 3-D panel: the obstacles, the link capsules coloured by
//! their clearance and the clearance colour bar. Each solid is drawn as its outline in the
//! orthographic view: the convex hull of its projected corners or rims (a sphere a disc,
//! a capsule the hull of its two end discs), clipped to the 3-D panel.

use super::*;
use crate::collision::Shape;
use crate::view::SceneCollision;
use nalgebra::{Rotation3, Vector3};

/// The obstacles' fill (opaque; a half-space's plane is drawn translucent).
pub const OBSTACLE: RGBColor = RGBColor(120, 96, 72);
/// A link capsule in no checked pair (its clearance is not measured).
const UNCOLOURED: RGBColor = RGBColor(170, 170, 170);

/// The clearance colour scale, low (red) to high (blue): five stops, linearly interpolated.
const RAMP: [(f64, f64, f64); 5] = [
    (215.0, 48.0, 39.0),
    (252.0, 141.0, 89.0),
    (254.0, 224.0, 144.0),
    (145.0, 191.0, 219.0),
    (69.0, 117.0, 180.0),
];

/// Rim points of discs and circles.
const RIM: usize = 48;

type Pt = (f64, f64);

/// The colour of clearance `d` (mm) on the scale `[lo, hi]` (every link clearance lies in
/// it: [`SceneCollision::scale`]).
#[must_use]
pub fn clearance_colour(d: f64, scale: [f64; 2]) -> RGBColor {
    let f = ((d - scale[0]) / (scale[1] - scale[0])).clamp(0.0, 1.0) * (RAMP.len() - 1) as f64;
    let i = (f.floor() as usize).min(RAMP.len() - 2);
    let w = f - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |x: f64, y: f64| (x * (1.0 - w) + y * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The convex hull of `pts` (Andrew's monotone chain), counter-clockwise.
fn hull(mut pts: Vec<Pt>) -> Vec<Pt> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: Pt, a: Pt, b: Pt| (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0);
    let mut h: Vec<Pt> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &Pt>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

/// The polygon clipped to the rectangle (Sutherland–Hodgman): against each edge, the
/// side `coord(p) · sign ≥ value · sign` is kept.
fn clip(poly: Vec<Pt>, r: &Rect) -> Vec<Pt> {
    let edges = [
        (0, f64::from(r.l), 1.0),
        (0, f64::from(r.r), -1.0),
        (1, f64::from(r.t), 1.0),
        (1, f64::from(r.b), -1.0),
    ];
    let c = |p: Pt, axis: usize| if axis == 0 { p.0 } else { p.1 };
    let mut out = poly;
    for (axis, v, sign) in edges {
        let inside = |p: Pt| c(p, axis) * sign >= v * sign;
        let cut = |a: Pt, b: Pt| {
            let f = (v - c(a, axis)) / (c(b, axis) - c(a, axis));
            (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f)
        };
        let input = std::mem::take(&mut out);
        for (k, &cur) in input.iter().enumerate() {
            let prev = input[(k + input.len() - 1) % input.len()];
            match (inside(cur), inside(prev)) {
                (true, true) => out.push(cur),
                (true, false) => {
                    out.push(cut(prev, cur));
                    out.push(cur);
                }
                (false, true) => out.push(cut(prev, cur)),
                (false, false) => {}
            }
        }
    }
    out
}

fn disc(c: Pt, r: f64) -> impl Iterator<Item = Pt> {
    (0..RIM).map(move |k| {
        let a = 2.0 * PI * k as f64 / RIM as f64;
        (c.0 + r * a.cos(), c.1 + r * a.sin())
    })
}

fn vec3(p: &Vector3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// The rim of the circle of radius `r` about the axis through `c` along `u` (unit).
fn rim(c: Vector3<f64>, u: Vector3<f64>, r: f64) -> impl Iterator<Item = [f64; 3]> {
    let e1 = if u.x.abs() < 0.9 {
        u.cross(&Vector3::x())
    } else {
        u.cross(&Vector3::y())
    }
    .normalize();
    let e2 = u.cross(&e1);
    (0..RIM).map(move |k| {
        let a = 2.0 * PI * k as f64 / RIM as f64;
        vec3(&(c + (e1 * a.cos() + e2 * a.sin()) * r))
    })
}

/// The outline of a capsule from `a` to `b` of radius `r` mm.
fn capsule(lay: &Layout, a: [f64; 3], b: [f64; 3], r: f64) -> Vec<Pt> {
    let rp = (r * lay.scale).max(0.5);
    hull(
        disc(lay.project_f(a), rp)
            .chain(disc(lay.project_f(b), rp))
            .collect(),
    )
}

/// The outline of a bounded shape (`None` for a half-space).
fn outline(lay: &Layout, s: &Shape) -> Option<Vec<Pt>> {
    let pts: Vec<[f64; 3]> = match *s {
        Shape::Sphere { center, radius } => {
            return Some(disc(lay.project_f(vec3(&center)), radius * lay.scale).collect());
        }
        Shape::Capsule { a, b, radius } => return Some(capsule(lay, vec3(&a), vec3(&b), radius)),
        Shape::Box {
            center,
            half_extents: h,
            rpy,
        } => {
            let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
            (0..8)
                .map(|k| {
                    let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                    vec3(&(center + r * Vector3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)))
                })
                .collect()
        }
        Shape::Cylinder { a, b, radius } => {
            let u = (b - a).normalize();
            rim(a, u, radius).chain(rim(b, u, radius)).collect()
        }
        Shape::HalfSpace { .. } => return None,
    };
    Some(hull(pts.into_iter().map(|p| lay.project_f(p)).collect()))
}

/// The boundary plane of a half-space within the box `lo`..`hi`.
fn plane_patch(lay: &Layout, point: Vector3<f64>, normal: Vector3<f64>) -> Vec<Pt> {
    let (lo, hi) = lay.bounds;
    let corner = |k: usize| {
        Vector3::new(
            if k & 1 == 0 { lo[0] } else { hi[0] },
            if k & 2 == 0 { lo[1] } else { hi[1] },
            if k & 4 == 0 { lo[2] } else { hi[2] },
        )
    };
    let mut pts = Vec::new();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            if a & bit != 0 {
                continue;
            }
            let (p0, p1) = (corner(a), corner(a | bit));
            let (s0, s1) = (normal.dot(&(p0 - point)), normal.dot(&(p1 - point)));
            if s0 == 0.0 {
                pts.push(lay.project_f(vec3(&p0)));
            }
            if (s0 < 0.0) != (s1 < 0.0) && s1 != 0.0 && s0 != 0.0 {
                pts.push(lay.project_f(vec3(&(p0 + (p1 - p0) * (s0 / (s0 - s1))))));
            }
        }
    }
    hull(pts)
}

fn fill(
    area: &Area,
    poly: Vec<Pt>,
    lay: &Layout,
    style: ShapeStyle,
) -> std::result::Result<(), String> {
    let poly = clip(poly, &lay.arm);
    if poly.len() < 3 {
        return Ok(());
    }
    let px: Vec<Px> = poly.iter().map(|p| to_px(p.0, p.1)).collect();
    area.draw(&Polygon::new(px.clone(), style))
        .map_err(draw_err)?;
    let mut closed = px.clone();
    closed.push(px[0]);
    path(area, closed, grey(60).stroke_width(1))
}

/// The obstacles of a frame (moving ones placed at its time).
pub(super) fn draw_obstacles(
    area: &Area,
    obstacles: &[Shape],
    lay: &Layout,
) -> std::result::Result<(), String> {
    for s in obstacles {
        match (outline(lay, s), s) {
            (Some(poly), _) => fill(area, poly, lay, OBSTACLE.filled())?,
            (None, Shape::HalfSpace { point, normal }) => {
                fill(
                    area,
                    plane_patch(lay, *point, *normal),
                    lay,
                    OBSTACLE.mix(0.2).filled(),
                )?;
            }
            (None, _) => {}
        }
    }
    Ok(())
}

/// The five link capsules of sample `s` (points O..TCP, world), each in its clearance's
/// colour.
pub(super) fn draw_capsules(
    area: &Area,
    c: &SceneCollision,
    lay: &Layout,
    pts: &[[f64; 3]; 6],
    clearance: Option<&[Option<f64>; 5]>,
) -> std::result::Result<(), String> {
    for k in 0..5 {
        let col = match clearance.and_then(|d| d[k]) {
            Some(d) => clearance_colour(d, c.scale),
            None => UNCOLOURED,
        };
        let poly = capsule(lay, pts[k], pts[k + 1], c.link_radii[k]);
        fill(area, poly, lay, col.mix(0.8).filled())?;
    }
    Ok(())
}

/// The clearance colour bar (right of the 3-D panel's data), its mm ticks, the
/// `min_clearance` line, and the legend of obstacles and capsules (above the data).
pub(super) fn draw_clearance_bar(
    area: &Area,
    c: &SceneCollision,
    lay: &Layout,
) -> std::result::Result<(), String> {
    let Some(b) = lay.bar else { return Ok(()) };
    let [lo, hi] = c.scale;
    let y_of = |d: f64| f64::from(b.b) - (d - lo) / (hi - lo) * b.h();
    for y in b.t..b.b {
        let d = lo + f64::from(b.b - y) / b.h() * (hi - lo);
        area.draw(&Rectangle::new(
            [(b.l, y), (b.r, y + 1)],
            clearance_colour(d, c.scale).filled(),
        ))
        .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new(
        [(b.l, b.t), (b.r, b.b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    for k in 0..=4 {
        let d = lo + f64::from(k) / 4.0 * (hi - lo);
        let y = y_of(d).round() as i32;
        path(area, vec![(b.r, y), (b.r + 4, y)], BLACK.stroke_width(1))?;
        text_pos(
            area,
            &format!("{d:.1}"),
            13,
            (b.r + 6, y),
            Pos::new(HPos::Left, VPos::Center),
        )?;
    }
    let y = y_of(c.min_clearance).round() as i32;
    path(area, vec![(b.l - 6, y), (b.r, y)], BLACK.stroke_width(2))?;
    text_pos(
        area,
        "min",
        13,
        (b.l - 8, y),
        Pos::new(HPos::Right, VPos::Center),
    )?;
    text_pos(
        area,
        "link clearance (mm)",
        14,
        (b.r + 30, b.t - 8),
        Pos::new(HPos::Right, VPos::Bottom),
    )?;
    // Legend, in the band above the data.
    let (x, y) = (16, lay.arm.t + 30);
    area.draw(&Rectangle::new(
        [(x, y), (x + 14, y + 14)],
        OBSTACLE.filled(),
    ))
    .map_err(draw_err)?;
    text(area, "obstacle", 15, (x + 20, y - 1))?;
    let x = x + 100;
    let swatch = clearance_colour(c.scale[0] + 0.5 * (c.scale[1] - c.scale[0]), c.scale);
    area.draw(&Rectangle::new(
        [(x, y), (x + 14, y + 14)],
        swatch.mix(0.8).filled(),
    ))
    .map_err(draw_err)?;
    let what = format!(
        "link capsules, coloured by clearance (bar; min_clearance {} mm)",
        c.min_clearance
    );
    text(area, &what, 15, (x + 20, y - 1))
}
