//! The link radii of the imported robot from the URDF's `<collision>` geometry.
//!
//! # Which URDF link is which redres link
//!
//! A *body* is a moving link of the chain with every link fixed to it (by `fixed` joints,
//! on the chain or hanging off it): body 0 is the base link, body k the child of the k-th
//! moving joint. Bodies map to the five redres links (the capsules around O–S, S–A, A–E,
//! E–W, W–TCP, [`crate::collision::Link`]):
//!
//! | bodies | redres link | why |
//! | --- | --- | --- |
//! | 0 (base), 1 | O-S | the column: fixed, or turning about axis 1, which holds O and S |
//! | 2 | S-A | S and A are fixed in it |
//! | 3 | A-E | A and E are fixed in it |
//! | 4, 5 | E-W | the forearm: E and W lie on axis 5, about which body 5 turns |
//! | 6, 7 (and the tool) | W-TCP | the wrist and the flange |
//!
//! # The radius
//!
//! Each shape's radius is the smallest radius of a capsule around its redres link's
//! segment (at q = 0, in the base link's frame) that holds the whole shape: the largest
//! distance of a point of the shape from the segment. The distance to a segment is
//! convex, so its largest value over a convex shape is at an extreme point:
//!
//! - sphere: the centre's distance plus the radius (exact);
//! - capsule (a cylinder's length between its two half-sphere centres, along its z):
//!   the larger end-centre distance plus the radius (exact);
//! - cylinder (length along its z): over its two end circles, sampled at 64 angles and
//!   the best three refined by golden sections (to round-off where the circle's largest
//!   distance is a smooth maximum, as it is off the segment);
//! - box: over its 8 corners (exact);
//! - mesh: over its vertices, scaled (exact for the mesh's convex hull). STL files only
//!   (binary or ASCII, read by `stl_io`); a mesh of another format, or one whose file
//!   is not found, is reported and skipped. `package://PKG/path` is looked up as
//!   `D/PKG/path` and `D/path` for D the URDF's directory and each directory above it;
//!   `file://` and plain paths are taken relative to the URDF's directory.
//!
//! Body 6 turns about axis 7 against the segment W–TCP (fixed in body 7), so its shapes are
//! measured from W alone, which holds at every q. A shape of the chain's other bodies
//! keeps its distance to its segment at every q: the radius holds for every
//! configuration (on a near-ideal chain, E slides along axis 4 by the chain's small
//! deviation). A redres link's radius is the largest over its shapes; a link with no
//! shape keeps [`crate::collision::LinkRadii::DEFAULT`]'s 2 mm, and the import says so.
//! Shapes on links not rigidly attached to the chain (past another moving joint) are
//! reported and skipped.

use super::UrdfImportError;
use crate::collision::{Link, LinkRadii, Skeleton};
use crate::joints::Joints;
use crate::robot::{Rigid, Robot};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

type V3 = Vector3<f64>;

/// One `<collision>` shape that gave a radius.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeRadius {
    /// The URDF link holding it.
    pub urdf_link: String,
    /// Its index among the link's `<collision>` elements, 0-based.
    pub index: usize,
    /// `sphere`, `capsule`, `cylinder`, `box` or `mesh`.
    pub kind: &'static str,
    /// The redres link it is assigned to.
    pub link: Link,
    /// The radius around that link's segment that holds it, mm (module docs).
    pub radius: f64,
}

/// One `<collision>` shape that was not used, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedShape {
    /// The URDF link holding it.
    pub urdf_link: String,
    /// Its index among the link's `<collision>` elements, 0-based.
    pub index: usize,
    /// The shape's kind.
    pub kind: &'static str,
    /// Why it was skipped.
    pub reason: String,
}

/// What the import read from the `<collision>` elements (module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CollisionImport {
    /// The shapes that gave a radius, in document order.
    pub shapes: Vec<ShapeRadius>,
    /// The shapes that were skipped.
    pub skipped: Vec<SkippedShape>,
}

impl CollisionImport {
    /// The radius of `link` from its shapes (the largest), `None` if it has none.
    #[must_use]
    pub fn radius(&self, link: Link) -> Option<f64> {
        self.shapes
            .iter()
            .filter(|s| s.link == link)
            .map(|s| s.radius)
            .reduce(f64::max)
    }

    /// The five radii, the default for a link with no shape; `None` if no shape at all.
    #[must_use]
    pub fn link_radii(&self) -> Option<LinkRadii> {
        if self.shapes.is_empty() {
            return None;
        }
        let r = Link::ALL.map(|l| self.radius(l).unwrap_or_else(|| LinkRadii::DEFAULT.get(l)));
        LinkRadii::try_new(r).ok()
    }

    /// Lines saying which link got which radius from which shape, which kept the default,
    /// and which shapes were skipped.
    #[must_use]
    pub fn describe(&self) -> String {
        let mut out = Vec::new();
        if self.shapes.is_empty() {
            out.push(
                "No usable <collision> geometry on the chain's links: link_radii not written (the default, 2 mm each)."
                    .to_string(),
            );
        } else {
            out.push("link_radii from the URDF's <collision> geometry (the least radius about each link's segment at q = 0 holding its shapes):".to_string());
            for l in Link::ALL {
                let from: Vec<String> = self
                    .shapes
                    .iter()
                    .filter(|s| s.link == l)
                    .map(|s| {
                        format!(
                            "{} {} #{}: {:.3} mm",
                            s.urdf_link, s.kind, s.index, s.radius
                        )
                    })
                    .collect();
                out.push(match self.radius(l) {
                    Some(r) => format!("  {l}: {r:.3} mm ({})", from.join("; ")),
                    None => format!(
                        "  {l}: no <collision> geometry, the default {} mm",
                        LinkRadii::DEFAULT.get(l)
                    ),
                });
            }
        }
        for s in &self.skipped {
            out.push(format!(
                "  skipped: {} {} #{}: {}",
                s.urdf_link, s.kind, s.index, s.reason
            ));
        }
        out.join("\n")
    }
}

/// Every link rigidly attached to the chain: its body (module docs) and its frame at q = 0
/// in the base link's frame (mm).
fn bodies(
    doc: &urdf_rs::Robot,
    base: &str,
    path: &[&urdf_rs::Joint],
) -> Result<HashMap<String, (usize, Rigid)>, UrdfImportError> {
    let mut out: HashMap<String, (usize, Rigid)> = HashMap::new();
    let id = Rigid {
        r: Matrix3::identity(),
        p: V3::zeros(),
    };
    out.insert(base.to_string(), (0, id));
    let (mut body, mut t) = (0, id);
    for j in path {
        t = t.then(&super::chain::origin_of(&j.name, &j.origin)?);
        if j.joint_type != urdf_rs::JointType::Fixed {
            body += 1;
        }
        out.insert(j.child.link.clone(), (body, t));
    }
    // Links fixed to the chain off its path, breadth first from the chain's links (in
    // document order, so the result does not depend on a hash order).
    let mut grew = true;
    while grew {
        grew = false;
        for j in &doc.joints {
            if j.joint_type != urdf_rs::JointType::Fixed || out.contains_key(&j.child.link) {
                continue;
            }
            if let Some(&(b, pt)) = out.get(&j.parent.link) {
                let o = super::chain::origin_of(&j.name, &j.origin)?;
                out.insert(j.child.link.clone(), (b, pt.then(&o)));
                grew = true;
            }
        }
    }
    Ok(out)
}

fn link_of_body(body: usize) -> Link {
    match body {
        0 | 1 => Link::BaseShoulder,
        2 => Link::ShoulderA,
        3 => Link::AElbow,
        4 | 5 => Link::ElbowWrist,
        _ => Link::WristTcp,
    }
}

fn point_seg(x: &V3, a: &V3, b: &V3) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((x - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - (a + ab * t)).norm()
}

fn kind_of(g: &urdf_rs::Geometry) -> &'static str {
    match g {
        urdf_rs::Geometry::Sphere { .. } => "sphere",
        urdf_rs::Geometry::Capsule { .. } => "capsule",
        urdf_rs::Geometry::Cylinder { .. } => "cylinder",
        urdf_rs::Geometry::Box { .. } => "box",
        urdf_rs::Geometry::Mesh { .. } => "mesh",
    }
}

/// What one shape gave: the points whose largest distance to the segment, plus `pad`, is
/// the radius; or circles (centre z, radius: the end circles of a cylinder, in its frame);
/// or a reason to skip it.
enum Extent {
    Points(Vec<V3>, f64),
    Circles([(f64, f64); 2]),
    Skip(String),
}

/// The largest of `f` over the angle: 64 samples, then the best three refined by golden
/// sections within a sample step each way (`f` is the distance of a circle's point to a
/// segment: C¹ off the segment, with few local maxima).
fn max_over_circle(f: &dyn Fn(f64) -> f64) -> f64 {
    const N: usize = 64;
    let step = 2.0 * std::f64::consts::PI / N as f64;
    let mut samples: Vec<(f64, f64)> = (0..N)
        .map(|k| {
            let a = step * k as f64;
            (f(a), a)
        })
        .collect();
    samples.sort_by(|x, y| y.0.total_cmp(&x.0));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut best = samples[0].0;
    for &(v, a) in samples.iter().take(3) {
        let (mut lo, mut hi) = (a - step, a + step);
        let (mut x1, mut x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..60 {
            if f1 > f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - g * (hi - lo);
                f1 = f(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + g * (hi - lo);
                f2 = f(x2);
            }
        }
        best = best.max(v).max(f1).max(f2);
    }
    best
}

/// A size of a shape (m), checked finite and ≥ 0, in mm.
fn size(v: f64, what: &str) -> Result<f64, String> {
    if v.is_finite() && v >= 0.0 {
        Ok(v * 1000.0)
    } else {
        Err(format!("{what} is {v}: it must be finite and >= 0"))
    }
}

/// The shape's extreme points in its own frame (mm) and the pad (module docs).
fn extent(g: &urdf_rs::Geometry, dir: Option<&Path>) -> Result<Extent, String> {
    Ok(match g {
        urdf_rs::Geometry::Sphere { radius } => {
            Extent::Points(vec![V3::zeros()], size(*radius, "radius")?)
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            let (r, h) = (size(*radius, "radius")?, size(*length, "length")? / 2.0);
            Extent::Points(vec![V3::new(0.0, 0.0, -h), V3::new(0.0, 0.0, h)], r)
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            let (r, h) = (size(*radius, "radius")?, size(*length, "length")? / 2.0);
            Extent::Circles([(-h, r), (h, r)])
        }
        urdf_rs::Geometry::Box { size: s } => {
            let h = [
                size(s.0[0], "size[0]")? / 2.0,
                size(s.0[1], "size[1]")? / 2.0,
                size(s.0[2], "size[2]")? / 2.0,
            ];
            let mut pts = Vec::with_capacity(8);
            for k in 0..8 {
                let sign = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
                pts.push(V3::new(sign(0) * h[0], sign(1) * h[1], sign(2) * h[2]));
            }
            Extent::Points(pts, 0.0)
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = scale.map_or([1.0; 3], |s| s.0);
            if let Some(i) = scale.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "mesh scale[{i}] is {}: it must be finite",
                    scale[i]
                ));
            }
            if !filename.to_ascii_lowercase().ends_with(".stl") {
                return Ok(Extent::Skip(format!(
                    "'{filename}': only STL meshes are read"
                )));
            }
            let Some(file) = mesh_file(filename, dir) else {
                return Ok(Extent::Skip(format!("'{filename}': file not found")));
            };
            let vertices = read_stl(&file)?;
            if vertices.is_empty() {
                return Err(format!("mesh '{}' has no vertices", file.display()));
            }
            let pts = vertices
                .iter()
                .map(|v| {
                    V3::new(
                        f64::from(v[0]) * scale[0],
                        f64::from(v[1]) * scale[1],
                        f64::from(v[2]) * scale[2],
                    ) * 1000.0
                })
                .collect();
            Extent::Points(pts, 0.0)
        }
    })
}

/// The vertices of an STL file (its own units: a URDF's are metres).
fn read_stl(file: &Path) -> Result<Vec<[f32; 3]>, String> {
    let mut f = std::fs::File::open(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mesh = stl_io::read_stl(&mut f)
        .map_err(|e| format!("mesh '{}' is not a readable STL: {e}", file.display()))?;
    let v: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| v.0).collect();
    if let Some(i) = v.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(format!(
            "mesh '{}': vertex {i} is not finite",
            file.display()
        ));
    }
    Ok(v)
}

/// The file of a mesh's `filename` (module docs), `None` if none exists.
fn mesh_file(filename: &str, dir: Option<&Path>) -> Option<PathBuf> {
    let dir = dir?;
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, tail) = rest.split_once('/')?;
        return dir
            .ancestors()
            .flat_map(|d| [d.join(pkg).join(tail), d.join(tail)])
            .find(|p| p.is_file());
    }
    let plain = filename.strip_prefix("file://").unwrap_or(filename);
    let p = dir.join(plain);
    p.is_file().then_some(p)
}

/// The radii from the `<collision>` elements of every link rigidly attached to the chain
/// `base` → (`path`) of `robot` (module docs); meshes looked up from `dir`.
pub(super) fn collision_radii(
    doc: &urdf_rs::Robot,
    base: &str,
    path: &[&urdf_rs::Joint],
    robot: &Robot,
    dir: Option<&Path>,
) -> Result<CollisionImport, UrdfImportError> {
    let frames = bodies(doc, base, path)?;
    let sk = Skeleton::of(robot, &Joints::new_unchecked([0.0; 7])).map_err(|e| {
        UrdfImportError::Parse {
            reason: format!("the link capsules at q = 0: {e}"),
        }
    })?;
    let p = sk.points();
    let mut out = CollisionImport::default();
    for link in &doc.links {
        for (index, c) in link.collision.iter().enumerate() {
            let kind = kind_of(&c.geometry);
            let err = |reason: String| UrdfImportError::Collision {
                link: link.name.clone(),
                index,
                reason,
            };
            let Some(&(body, frame)) = frames.get(&link.name) else {
                out.skipped.push(SkippedShape {
                    urdf_link: link.name.clone(),
                    index,
                    kind,
                    reason: "the link is not on the chain nor fixed to it (off the base-tip path, or past another moving joint)".into(),
                });
                continue;
            };
            let o = [
                c.origin.xyz[0],
                c.origin.xyz[1],
                c.origin.xyz[2],
                c.origin.rpy[0],
                c.origin.rpy[1],
                c.origin.rpy[2],
            ];
            if let Some(i) = o.iter().position(|v| !v.is_finite()) {
                return Err(err(format!("origin[{i}] is {}: it must be finite", o[i])));
            }
            let shape = frame.then(&Rigid {
                r: *Rotation3::from_euler_angles(o[3], o[4], o[5]).matrix(),
                p: V3::new(o[0], o[1], o[2]) * 1000.0,
            });
            let l = link_of_body(body);
            let (a, b) = if body == 6 {
                (p[4], p[4])
            } else {
                sk.segment(l)
            };
            let dist = |x: &V3| point_seg(&(shape.r * x + shape.p), &a, &b);
            let radius = match extent(&c.geometry, dir).map_err(err)? {
                Extent::Points(pts, pad) => pts.iter().map(dist).fold(0.0f64, f64::max) + pad,
                Extent::Circles(circles) => circles
                    .iter()
                    .map(|&(z, r)| {
                        max_over_circle(&|t: f64| dist(&V3::new(r * t.cos(), r * t.sin(), z)))
                    })
                    .fold(0.0f64, f64::max),
                Extent::Skip(reason) => {
                    out.skipped.push(SkippedShape {
                        urdf_link: link.name.clone(),
                        index,
                        kind,
                        reason,
                    });
                    continue;
                }
            };
            out.shapes.push(ShapeRadius {
                urdf_link: link.name.clone(),
                index,
                kind,
                link: l,
                radius,
            });
        }
    }
    Ok(out)
}
