//! `summary.json`'s collision check.

use crate::collision::{Motion, Obstacle, Shape};
use crate::resolver::Resolution;
use serde_json::json;

/// `summary.json`'s `clearance` (with a collision check): `min` (mm), where (`sample`,
/// `t`), which `pair`, its `witness` points (world, mm), and the check's `min_clearance`,
/// `link_radii`, `obstacles` (count), `shapes` (each obstacle as its `[[obstacles]]` table
/// gives it: `shape` and its keys, with `velocity` and `angular_velocity` or `poses` for a
/// moving one; `redres view` draws them) and `self_pairs` (the self-collision pairs
/// checked).
pub(super) fn clearance_json(
    check: &crate::resolver::ClearanceSettings,
    res: &Resolution,
    per: &[crate::collision::Clearance],
) -> serde_json::Value {
    let worst = per.iter().enumerate().fold(
        None::<(usize, &crate::collision::Clearance)>,
        |b, (i, c)| match b {
            Some((_, w)) if w.distance <= c.distance => b,
            _ => Some((i, c)),
        },
    );
    let scene = check.scene();
    let pairs: Vec<String> = scene
        .self_pairs()
        .iter()
        .map(|(a, b)| format!("{a}/{b}"))
        .collect();
    let mut v = json!({
        "min_clearance": check.min_clearance(),
        "link_radii": scene.radii().to_array(),
        "obstacles": scene.obstacles().len(),
        "shapes": scene.obstacles().iter().map(obstacle_json).collect::<Vec<_>>(),
        "self_pairs": pairs,
    });
    if let Some((i, c)) = worst {
        v["min"] = json!(c.distance);
        v["sample"] = json!(i);
        v["t"] = json!(res.samples.get(i).map(|s| s.t));
        v["pair"] = json!(c.pair.to_string());
        v["witness"] = json!(c.witness.map(|w| [w.x, w.y, w.z]));
    }
    v
}

/// An obstacle as its `[[obstacles]]` table gives it: its shape, and its motion's keys.
fn obstacle_json(o: &Obstacle) -> serde_json::Value {
    let mut v = shape_json(o.shape());
    let xyz = |x: &nalgebra::Vector3<f64>| [x.x, x.y, x.z];
    match o.motion() {
        Motion::Velocity {
            linear, angular, ..
        } => {
            v["velocity"] = json!(xyz(linear));
            v["angular_velocity"] = json!(xyz(angular));
        }
        Motion::Poses { poses, .. } => v["poses"] = json!(poses),
        _ => {}
    }
    v
}

/// A shape as its `[[obstacles]]` table gives it (world frame, mm, rad).
fn shape_json(s: &Shape) -> serde_json::Value {
    let v = |x: &nalgebra::Vector3<f64>| [x.x, x.y, x.z];
    match s {
        Shape::Sphere { center, radius } => {
            json!({ "shape": "sphere", "center": v(center), "radius": radius })
        }
        Shape::Box {
            center,
            half_extents,
            rpy,
        } => json!({
            "shape": "box", "center": v(center), "half_extents": v(half_extents), "rpy": rpy
        }),
        Shape::Capsule { a, b, radius } => {
            json!({ "shape": "capsule", "a": v(a), "b": v(b), "radius": radius })
        }
        Shape::Cylinder { a, b, radius } => {
            json!({ "shape": "cylinder", "a": v(a), "b": v(b), "radius": radius })
        }
        Shape::HalfSpace { point, normal } => {
            json!({ "shape": "half_space", "point": v(point), "normal": v(normal) })
        }
    }
}
