//! `redres view DIR`: the scene of a plan output directory, read back from its
//! `trajectory.csv` and `summary.json` (the robot of `robot`, the collision check of
//! `clearance`), and the page written into the directory.

use super::{html, Scene};
use crate::collision::{Link, LinkRadii, Scene as CollisionScene};
use crate::config::{ObstaclePath, RobotSpec};
use crate::error::{Error, KinematicsError, Result};
use crate::resolver::ClearanceSettings;
use crate::robot::Robot;
use crate::trajectory::{PathKind, Timing, Trajectory, TrajectoryError, Waypoint};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// An error about `summary.json`'s `key`.
fn bad(path: &Path, key: &str, reason: impl std::fmt::Display) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        line: None,
        reason: format!("`{key}`: {reason}"),
    }
}

/// Numbers of `summary.json`'s `key` (exactly `n`).
fn numbers<const N: usize>(path: &Path, key: &str, v: Option<&Value>) -> Result<[f64; N]> {
    v.and_then(Value::as_array)
        .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
        .and_then(|a| <[f64; N]>::try_from(a).ok())
        .ok_or_else(|| bad(path, key, format!("expected {N} numbers")))
}

/// The robot of `summary.json` (its `robot`, else the model of `geometry`).
fn robot_of(path: &Path, summary: &Value, geometry: crate::Geometry) -> Result<Robot> {
    let Some(spec) = summary.get("robot") else {
        return Ok(Robot::new(geometry));
    };
    let spec: RobotSpec =
        serde_json::from_value(spec.clone()).map_err(|e| bad(path, "robot", e))?;
    spec.to_robot().map_err(|e| Error::InFile {
        path: path.to_path_buf(),
        line: None,
        source: Box::new(e),
    })
}

/// A link pair `"A-E/W-TCP"` of `clearance.self_pairs`.
fn link_pair(s: &str) -> Option<(Link, Link)> {
    let (a, b) = s.split_once('/')?;
    let named = |n: &str| Link::ALL.into_iter().find(|l| l.name() == n);
    Some((named(a)?, named(b)?))
}

/// The path of `summary.json`'s `trajectory` that moving obstacles move along: starting at
/// `start` (the first sample's time), its `timing`, and with `waypoints` (not a CSV path)
/// the trajectory through them.
fn obstacle_path(
    path: &Path,
    summary: &Value,
    start: f64,
) -> Result<(f64, Timing, Option<Trajectory>)> {
    let tr = summary.get("trajectory");
    let timing: Timing = tr
        .and_then(|t| t.get("timing"))
        .and_then(|t| serde_json::from_value(t.clone()).ok())
        .ok_or_else(|| bad(path, "trajectory.timing", "expected a time law"))?;
    let Some(points) = tr
        .and_then(|t| t.get("waypoints"))
        .and_then(Value::as_array)
    else {
        return Ok((start, timing, None));
    };
    let kind: PathKind = tr
        .and_then(|t| t.get("kind"))
        .and_then(|k| serde_json::from_value(k.clone()).ok())
        .ok_or_else(|| bad(path, "trajectory.kind", "expected a path kind"))?;
    let mut waypoints = Vec::with_capacity(points.len());
    for (k, w) in points.iter().enumerate() {
        let key = format!("trajectory.waypoints[{k}]");
        let t = w
            .get("t")
            .and_then(Value::as_f64)
            .ok_or_else(|| bad(path, &key, "expected `t` (s)"))?;
        let pose = numbers::<6>(path, &format!("{key}.pose"), w.get("pose"))?;
        waypoints.push(Waypoint { t, pose });
    }
    let trajectory = Trajectory::new(kind, &waypoints)
        .map_err(|e| bad(path, "trajectory.waypoints", e))?
        .with_timing(timing);
    Ok((start, timing, Some(trajectory)))
}

/// The collision check of `summary.json`'s `clearance` (`None` without one): its
/// `link_radii`, `shapes` (the obstacles, as `[[obstacles]]` gives them, moving along the
/// summary's path from `start`, the first sample's time), `self_pairs` and
/// `min_clearance`.
fn check_of(path: &Path, summary: &Value, start: f64) -> Result<Option<ClearanceSettings>> {
    let Some(c) = summary.get("clearance") else {
        return Ok(None);
    };
    let in_file = |e: Error| Error::InFile {
        path: path.to_path_buf(),
        line: None,
        source: Box::new(e),
    };
    let radii = numbers::<5>(path, "clearance.link_radii", c.get("link_radii"))?;
    let radii = LinkRadii::try_new(radii)
        .map_err(|e| in_file(crate::resolver::ResolveError::from(e).into()))?;
    let shapes = c.get("shapes").and_then(Value::as_array).ok_or_else(|| {
        bad(
            path,
            "clearance.shapes",
            "missing: the plan was written by a redres that did not record its obstacles; plan it again",
        )
    })?;
    let moving = shapes.iter().any(|s| {
        ["velocity", "angular_velocity", "poses"]
            .iter()
            .any(|k| s.get(k).is_some())
    });
    let along = if moving {
        Some(obstacle_path(path, summary, start)?)
    } else {
        None
    };
    let along = along.as_ref().map(|(start, timing, tr)| ObstaclePath {
        start: *start,
        timing: *timing,
        waypoints: tr.as_ref(),
    });
    let mut obstacles = Vec::with_capacity(shapes.len());
    for (i, s) in shapes.iter().enumerate() {
        let raw: crate::config::RawObstacle = serde_json::from_value(s.clone())
            .map_err(|e| bad(path, &format!("clearance.shapes[{i}]"), e))?;
        obstacles.push(raw.obstacle(i, along).map_err(in_file)?);
    }
    let listed = c
        .get("self_pairs")
        .and_then(Value::as_array)
        .ok_or_else(|| {
            bad(
                path,
                "clearance.self_pairs",
                "expected a list of link pairs",
            )
        })?
        .iter()
        .map(|p| p.as_str().and_then(link_pair))
        .collect::<Option<Vec<_>>>()
        .ok_or_else(|| {
            bad(
                path,
                "clearance.self_pairs",
                "expected pairs like \"O-S/A-E\"",
            )
        })?;
    let all = CollisionScene::new(radii, obstacles);
    let ignore: Vec<(Link, Link)> = all
        .self_pairs()
        .iter()
        .filter(|p| !listed.contains(p))
        .copied()
        .collect();
    let scene = all
        .ignoring(&ignore)
        .map_err(|e| in_file(crate::resolver::ResolveError::from(e).into()))?;
    let min = c
        .get("min_clearance")
        .and_then(Value::as_f64)
        .ok_or_else(|| bad(path, "clearance.min_clearance", "expected a number (mm)"))?;
    Ok(Some(
        ClearanceSettings::new(scene, min).map_err(|e| in_file(e.into()))?,
    ))
}

/// The scene of a plan output directory read back with [`crate::plan::read_output`],
/// on the robot of its `summary.json` and with its collision check
/// ([`Scene::of_robot`]); an error of a sample names the line of `trajectory.csv` it came
/// from, an error of the summary its key.
pub fn read_plan_dir(dir: &Path) -> Result<Scene> {
    let out = crate::plan::read_output(dir)?;
    let sp = dir.join(crate::plan::SUMMARY);
    let text = std::fs::read_to_string(&sp).map_err(|e| Error::io(&sp, e))?;
    let summary: Value = serde_json::from_str(&text).map_err(|e| Error::Malformed {
        path: sp.clone(),
        line: Some(e.line()),
        reason: e.to_string(),
    })?;
    let robot = robot_of(&sp, &summary, out.geometry)?;
    let start = out.rows.first().map_or(0.0, |r| r.t);
    let check = check_of(&sp, &summary, start)?;
    let samples: Vec<(f64, f64, [f64; 7])> =
        out.rows.iter().map(|r| (r.t, r.phi, r.joints)).collect();
    Scene::of_robot(&robot, out.branch, &samples, check.as_ref()).map_err(|e| {
        let line = match &e {
            Error::AtSample { index, .. }
            | Error::Trajectory(TrajectoryError::NotIncreasing { index, .. })
            | Error::Kinematics(KinematicsError::NonFinite { index, .. }) => {
                out.rows.get(*index).map(|r| r.line)
            }
            _ => None,
        };
        Error::InFile {
            path: out.trajectory_path.clone(),
            line,
            source: Box::new(e),
        }
    })
}

/// `redres view DIR`: read the plan in `dir` and write `dir/view.html` (through
/// [`crate::output::write_set`]); returns its path.
pub fn write_view(dir: &Path) -> Result<PathBuf> {
    let scene = read_plan_dir(dir)?;
    let title = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let page = html(&scene, &title)?;
    let name = super::VIEW_HTML;
    let out = crate::output::write_set(dir, &[(name.to_string(), page.into_bytes())], &[])?;
    Ok(out.into_iter().next().unwrap_or_else(|| dir.join(name)))
}
