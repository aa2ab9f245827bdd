//! `summary.json`'s collision check.

use crate::resolver::Resolution;
use serde_json::json;

/// `summary.json`'s `clearance` (with a collision check): `min` (mm), where (`sample`,
/// `t`), which `pair`, its `witness` points (world, mm), and the check's `min_clearance`,
/// `link_radii`, `obstacles` (count) and `self_pairs` (the self-collision pairs checked).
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
