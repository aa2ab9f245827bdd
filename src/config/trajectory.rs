//! `[trajectory]`: waypoints or a CSV file into a [`Trajectory`] and its samples.

use super::raw::{RawKind, RawTrajectory};
use super::{cfg, setting};
use crate::error::{Error, Result};
use crate::pose::Pose;
use crate::trajectory::{PathKind, Timing, Trajectory, Waypoint};
use std::path::{Path, PathBuf};

/// One waypoint's pose: 6 numbers (pose vector) or 12 (row-major rotation, then x, y, z,
/// checked as `--pose` checks it), as the pose vector the trajectory interpolates.
fn waypoint_pose(index: usize, v: &[f64]) -> Result<[f64; 6]> {
    let key = format!("trajectory.waypoints[{index}]");
    match v.len() {
        6 => Ok([v[0], v[1], v[2], v[3], v[4], v[5]]),
        12 => {
            let pose = Pose::from_slice(v).map_err(|e| cfg(&key, e.to_string()))?;
            Ok(pose.to_xyz_rpy())
        }
        n => Err(cfg(
            key,
            format!("{n} numbers: a waypoint is 6 (x, y, z, roll, pitch, yaw) or 12 (row-major rotation, then x, y, z)"),
        )),
    }
}

/// A `trajectory.file` path, relative to the config's directory when there is one.
pub(super) fn resolve_file(base_dir: Option<&Path>, file: &str) -> PathBuf {
    base_dir.map_or_else(|| PathBuf::from(file), |d| d.join(file))
}

/// `[trajectory]`: the path, its sample count and whether to sample at the rows.
/// `kind` is `tr.kind`, given; `table_line` the line of `[trajectory]`, for a missing key.
pub(super) fn trajectory(
    tr: RawTrajectory,
    kind: RawKind,
    table_line: Option<usize>,
    base_dir: Option<&Path>,
) -> Result<(Trajectory, usize, bool)> {
    let missing = |key: &str, reason: &str| Error::Config {
        file: None,
        line: table_line,
        key: key.into(),
        reason: reason.into(),
    };
    let timing = tr.timing.unwrap_or_default();
    let trajectory = match kind {
        RawKind::Csv => {
            if tr.waypoints.is_some() || tr.times.is_some() || tr.duration.is_some() {
                return Err(cfg(
                    "trajectory",
                    "kind = \"csv\" takes its poses and times from `file`: no `waypoints`, `times` or `duration`",
                ));
            }
            let Some(file) = tr.file.as_deref() else {
                return Err(missing(
                    "trajectory.file",
                    "missing: kind = \"csv\" needs `file = \"path.csv\"`",
                ));
            };
            csv_path(&resolve_file(base_dir, file))?
        }
        kind => {
            if tr.file.is_some() {
                return Err(cfg("trajectory.file", "`file` is read only with kind = \"csv\""));
            }
            let Some(wps) = tr.waypoints else {
                return Err(missing(
                    "trajectory.waypoints",
                    "missing: the poses to pass through (or kind = \"csv\" and `file`)",
                ));
            };
            let kind = match kind {
                RawKind::Linear => PathKind::Linear,
                RawKind::CubicSpline => PathKind::CubicSpline,
                RawKind::RpyLinear => PathKind::RpyLinear,
                _ => PathKind::RpyCubicSpline,
            };
            let wps: Vec<[f64; 6]> = wps
                .iter()
                .enumerate()
                .map(|(i, p)| waypoint_pose(i, p))
                .collect::<Result<_>>()?;
            waypoint_path(kind, &wps, tr.times, tr.duration)?
        }
    }
    .with_timing(timing);
    if kind == RawKind::Csv && tr.samples.is_none() && tr.time_step.is_none() {
        if timing == Timing::RestToRest {
            return Err(cfg(
                "trajectory.timing",
                "rest_to_rest re-times the path: give `samples` or `time_step` (rows are sampled as given only)",
            ));
        }
        let rows = trajectory.knot_times().len();
        return Ok((trajectory, rows, true));
    }
    let samples = match (tr.samples, tr.time_step) {
        (Some(_), Some(_)) => {
            return Err(cfg("trajectory", "give `samples` or `time_step`, not both"));
        }
        (None, None) => super::DEFAULT_SAMPLES,
        (Some(n), None) => n,
        (None, Some(dt)) => {
            let (t0, t1) = trajectory.time_span();
            if !(dt.is_finite() && dt > 0.0) {
                return Err(setting(
                    "trajectory.time_step",
                    dt,
                    "must be finite and > 0",
                ));
            }
            let steps = ((t1 - t0) / dt - 1e-9).ceil().max(1.0);
            if steps > 1e7 {
                return Err(setting(
                    "trajectory.time_step",
                    dt,
                    "gives more than 10⁷ samples",
                ));
            }
            steps as usize + 1
        }
    };
    if samples < 2 {
        return Err(setting(
            "trajectory.samples",
            samples as f64,
            "need at least 2",
        ));
    }
    Ok((trajectory, samples, false))
}

/// A path of TOML waypoints.
fn waypoint_path(
    kind: PathKind,
    wps: &[[f64; 6]],
    times: Option<Vec<f64>>,
    duration: Option<f64>,
) -> Result<Trajectory> {
    let n = wps.len();
    let times: Vec<f64> = match (times, duration) {
        (Some(_), Some(_)) => {
            return Err(cfg("trajectory", "give `duration` or `times`, not both"));
        }
        (Some(t), None) => {
            if t.len() != n {
                return Err(cfg(
                    "trajectory.times",
                    format!("{} times for {n} waypoints", t.len()),
                ));
            }
            t
        }
        (None, Some(d)) => {
            if !(d.is_finite() && d > 0.0) {
                return Err(setting("trajectory.duration", d, "must be finite and > 0"));
            }
            (0..n)
                .map(|i| d * i as f64 / (n.max(2) - 1) as f64)
                .collect()
        }
        // Knots 1 s apart from t = 0.
        (None, None) => (0..n).map(|i| i as f64).collect(),
    };
    let waypoints: Vec<Waypoint> = wps
        .iter()
        .zip(&times)
        .map(|(p, &t)| Waypoint { t, pose: *p })
        .collect();
    Ok(Trajectory::new(kind, &waypoints)?)
}

/// A dense path from a CSV file; errors name the file and the line (and row).
fn csv_path(path: &Path) -> Result<Trajectory> {
    let in_file = |line: Option<u64>, reason: String| Error::Config {
        file: Some(path.to_path_buf()),
        line: line.map(|l| l as usize),
        key: "trajectory.file".into(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let rows = crate::path_csv::parse(&text).map_err(|e| in_file(None, e.to_string()))?;
    Trajectory::from_poses(&rows.rows).map_err(|te| match te.row() {
        Some(r) => in_file(rows.lines.get(r).copied(), format!("(row {r}): {te}")),
        None => in_file(None, te.to_string()),
    })
}
