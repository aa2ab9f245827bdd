//! `Arm(link_radii=...)` and `Arm.clearance`: the link radii, obstacles and self-collision
//! pairs as the settings of a config (`robot.link_radii`, `obstacles`, `collision`), read
//! by the library's config layer (`RawConfig::from_settings`, `clearance_settings`), so
//! that every error is the config's, naming its key; then `Scene::clearance_of`.

use super::PyArm;
use crate::config::to_toml;
use crate::convert::{joint_rows, joints};
use crate::error::{value, BindError};
use pyo3::prelude::*;
use redres::collision::{Clearance, LinkRadii, Pair, Scene};
use redres::config::RawConfig;
use redres::robot::Robot;

/// The collision check of these settings (`min_clearance` 0, so that it is always on).
fn scene_of(settings: Vec<(String, toml::Value)>) -> PyResult<Scene> {
    let mut all = settings;
    all.push(("min_clearance".into(), toml::Value::Float(0.0)));
    let raw = RawConfig::from_settings(all).map_err(BindError::from)?;
    let check = raw.clearance_settings().map_err(BindError::from)?;
    let check = check.ok_or_else(|| value("no collision check (internal: min_clearance given)"))?;
    Ok(check.scene().clone())
}

/// `link_radii`: 5 numbers, checked as `[robot] link_radii` (default when not given).
pub fn link_radii(obj: Option<&Bound<'_, PyAny>>) -> PyResult<LinkRadii> {
    let Some(obj) = obj else {
        return Ok(LinkRadii::DEFAULT);
    };
    let v = to_toml(obj, "link_radii")?;
    Ok(*scene_of(vec![("link_radii".into(), v)])?.radii())
}

/// The radii as settings (`link_radii`), unless the default.
pub fn radii_setting(radii: &LinkRadii) -> Option<(String, toml::Value)> {
    (*radii != LinkRadii::DEFAULT).then(|| {
        let v = radii
            .to_array()
            .iter()
            .map(|&r| toml::Value::Float(r))
            .collect();
        ("link_radii".to_string(), toml::Value::Array(v))
    })
}

/// A pair by its two names: the link, then `obstacles[i]` or the other link.
pub fn pair_names(p: Pair) -> (String, String) {
    match p {
        Pair::Obstacle { link, obstacle } => (link.name().into(), format!("obstacles[{obstacle}]")),
        Pair::SelfCollision { a, b } => (a.name().into(), b.name().into()),
    }
}

/// The clearance of `robot` at `q` among `obstacles` (a list of `[[obstacles]]` tables)
/// and the self-collision pairs.
pub fn clearance(
    arm: &PyArm,
    q: &Bound<'_, PyAny>,
    obstacles: Option<&Bound<'_, PyAny>>,
    ignore_pairs: Option<&Bound<'_, PyAny>>,
    self_collision: bool,
) -> PyResult<Clearance> {
    let (robot, radii) = (&arm.robot, &arm.radii);
    let jr = joint_rows(q, "q")?;
    let (false, Some(row)) = (jr.batch, jr.rows.first()) else {
        return Err(value(format!(
            "q: clearance takes one joint vector (7,), got {} rows",
            jr.rows.len()
        ))
        .into());
    };
    let q = &joints(row).map_err(|e| e.at("q"))?;
    let mut settings: Vec<(String, toml::Value)> = radii_setting(radii).into_iter().collect();
    if let Some(o) = obstacles.filter(|o| !o.is_none()) {
        let v = to_toml(o, "obstacles")?;
        if !v.is_array() {
            return Err(value(format!(
                "obstacles: expected a list of dicts (the [[obstacles]] tables), got a {}",
                v.type_str()
            ))
            .into());
        }
        settings.push(("obstacles".into(), v));
    }
    let no_obstacles = settings
        .iter()
        .all(|(k, v)| k != "obstacles" || v.as_array().is_some_and(Vec::is_empty));
    if no_obstacles && !self_collision {
        return Err(
            value("clearance: nothing to check (no obstacles, and self_collision=False)").into(),
        );
    }
    let mut collision = toml::Table::new();
    collision.insert(
        "self_collision".into(),
        toml::Value::Boolean(self_collision),
    );
    if let Some(p) = ignore_pairs.filter(|p| !p.is_none()) {
        collision.insert("ignore_pairs".into(), to_toml(p, "ignore_pairs")?);
    }
    settings.push(("collision".into(), toml::Value::Table(collision)));
    let scene = scene_of(settings)?;
    scene
        .clearance_of(robot, q)
        .map_err(|e| value(format!("clearance: {e}")))?
        .ok_or_else(|| {
            value("clearance: nothing to check (no obstacles, and no self-collision pairs)").into()
        })
}

impl PyArm {
    /// The arm of a robot, with the default link radii.
    pub fn of(robot: Robot) -> Self {
        PyArm {
            robot,
            radii: LinkRadii::DEFAULT,
        }
    }

    /// The arm of a validated config: its robot, and the link radii of its `[robot]` table
    /// (`link_radii`, the URDF's `<collision>` geometry or the default), with or without
    /// a collision check.
    pub fn of_plan(plan: &redres::config::Plan) -> Self {
        PyArm {
            robot: plan.robot.clone(),
            radii: plan.link_radii,
        }
    }
}
