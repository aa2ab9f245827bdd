//! A planning run end to end: sample the trajectory, resolve φ ([`run`]), and write
//! `trajectory.csv`, `summary.json` and the figures the caller rendered as one set
//! ([`write_outputs`], through the one writer [`crate::output::write_set`]). This module
//! draws nothing: figures are made above it (`plot::figures`) and handed in as bytes.
//!
//! ```no_run
//! use redres::{config, plan};
//! let p = config::load(std::path::Path::new("configs/case1.toml"))?;
//! let run = plan::run(&p, &|| {})?;
//! println!("{} samples, max error {:.1e} mm", run.samples.len(), run.resolution.verification.max_pos_err);
//! plan::write_outputs(&p.output.dir, &p, &run, Vec::new())?; // no figures
//! # Ok::<(), redres::Error>(())
//! ```

use crate::arm::Geometry;
use crate::config::{self, Plan};
use crate::error::{Error, Result};
use crate::ik::Branch;
use crate::joint_trajectory::{joint_derivatives, JointDerivatives, JointTrajectory};
use crate::resolver::{MethodReport, Resolution};
use crate::trajectory::{Sample, TrajectoryError};
use rayon::prelude::*;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

mod clearance;
mod report;
mod timed;
pub use timed::{figure_inputs, retime, retime_resolution, time_optimal_json, TimedRun};

/// A finished run.
#[derive(Debug, Clone)]
pub struct PlanResult {
    /// The samples of the planned trajectory.
    pub samples: Vec<Sample>,
    /// The resolver's result.
    pub resolution: Resolution,
    /// Joint velocities and accelerations at the samples (see [`trajectory_csv`]).
    pub derivatives: JointDerivatives,
    /// Wall time of sampling + resolving, s (figures excluded).
    pub seconds: f64,
    /// Wall time of sampling the trajectory, s.
    pub sampling_seconds: f64,
    /// Wall time of drawing the figures, s: 0 from [`run`]; the caller that draws them
    /// sets it (for [`stage_timings`]).
    pub figure_seconds: f64,
    /// With a time-optimal timing: the time law and the rows written ([`TimedRun`]).
    pub timed: Option<TimedRun>,
}

/// The wall time of each stage of a run, s: `sampling`, `prediction` (poses prepared and
/// singular sets predicted), `candidates`, `dp`, `qp`, `integration` (velocity and online
/// methods), `verification`, `retiming` (a time-optimal timing; 0 without), `figures`. In `summary.json` only with `[output] timings =
/// true` (or `redres plan --timings`): they differ from run to run.
#[must_use]
pub fn stage_timings(run: &PlanResult) -> serde_json::Value {
    let t = &run.resolution.timings;
    json!({
        "sampling": run.sampling_seconds,
        "prediction": t.prepare,
        "candidates": t.candidates,
        "dp": t.global,
        "qp": t.qp,
        "integration": t.integrate,
        "verification": t.verify,
        "retiming": run.timed.as_ref().map_or(0.0, |t| t.seconds),
        "figures": run.figure_seconds,
    })
}

/// Sample the trajectory and resolve φ. Errors of the library that name a settings field
/// are reported under the field's config key ([`config::field_error_to_key`]).
///
/// ```
/// use redres::{config, plan};
/// let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml");
/// let mut p = config::load(&path).unwrap();
/// p.samples = 21; // a short run
/// let run = plan::run(&p, &|| {}).unwrap();
/// assert_eq!(run.resolution.samples.len(), 21);
/// assert!(run.resolution.verification.max_pos_err < 1e-9);
/// ```
pub fn run(plan: &Plan, progress: &(dyn Fn() + Sync)) -> Result<PlanResult> {
    let t = Instant::now();
    let samples = if plan.at_rows {
        plan.trajectory.sample_at(&plan.trajectory.knot_times())
    } else {
        plan.trajectory.sample(plan.samples)
    }
    .map_err(config::field_error_to_key)?;
    let sampling_seconds = t.elapsed().as_secs_f64();
    let resolution = match crate::resolver::resolve_with(
        &plan.robot,
        &samples,
        &plan.settings,
        plan.collision.as_ref(),
        progress,
    ) {
        Ok(r) => r,
        // Beside the uniform slow-down, the time-optimal timing of the same path.
        Err(e @ crate::resolver::ResolveError::JointRate { .. }) => {
            let fastest = timed::time_optimal_duration(plan, &samples);
            return Err(config::joint_rate_error_to_key(e, fastest));
        }
        Err(e) => return Err(config::field_error_to_key(e)),
    };
    let scales: Vec<_> = samples.iter().map(|s| s.time_scale).collect();
    let q: Vec<[f64; 7]> = resolution.samples.iter().map(|r| r.joints).collect();
    let derivatives = joint_derivatives(&scales, &q)?;
    let timed = match &plan.time_optimal {
        Some(settings) => Some(
            retime_resolution(plan, &samples, &resolution, settings, plan.output.rate_hz)
                .map_err(config::field_error_to_key)?,
        ),
        None => None,
    };
    Ok(PlanResult {
        samples,
        resolution,
        derivatives,
        seconds: t.elapsed().as_secs_f64(),
        sampling_seconds,
        figure_seconds: 0.0,
        timed,
    })
}

/// The CSV of a run: `t,phi,q1..q7,manipulability,singular_index,pos_err,rot_err,
/// dq1..dq7,ddq1..ddq7` (rad, rad/s, rad/s²). Numbers in Rust's shortest round-trip form, so
/// the file is byte-identical whenever the numbers are.
///
/// dq and ddq ([`joint_derivatives`]): q is differentiated in the path time τ (Lagrange
/// stencils for any spacing: 3-point q′, O(h²); 5-point q″ inside, 4-point one-sided at the
/// two first and last samples) and mapped to t by the chain rule q̇ = q′τ̇, q̈ = q″τ̇² + q′τ̈.
/// Under `timing = "as_given"` (τ = t) that is a plain second-order difference in t; under
/// `rest_to_rest` τ̇ = τ̈ = 0 at both ends, so dq = ddq = 0 there exactly.
///
/// With a collision check ([`Plan::collision`]), two more columns: `clearance` (mm, the
/// least over the checked pairs, recomputed from the sample's joints) and `closest_pair`
/// (e.g. `E-W/obstacle 0`, `O-S/A-E`).
///
/// A retimed run ([`PlanResult::timed`]) has a row per row of its time law (its samples, or
/// at `output.rate_hz`), the same columns with dq, ddq from the time law, and `s,sdot,sddot`
/// (the path time and its first two time derivatives) after them.
#[must_use]
pub fn trajectory_csv(run: &PlanResult) -> String {
    if let Some(timed) = &run.timed {
        return timed::timed_csv(timed);
    }
    let clearance = run.resolution.clearance.as_deref();
    let mut s = String::from(
        "t,phi,q1,q2,q3,q4,q5,q6,q7,manipulability,singular_index,pos_err,rot_err,\
         dq1,dq2,dq3,dq4,dq5,dq6,dq7,ddq1,ddq2,ddq3,ddq4,ddq5,ddq6,ddq7",
    );
    s.push_str(if clearance.is_some() {
        ",clearance,closest_pair\n"
    } else {
        "\n"
    });
    let d = &run.derivatives;
    // Rows formatted in parallel, in chunks joined in order (the same text).
    const ROWS: usize = 128;
    let chunks: Vec<String> = run
        .resolution
        .samples
        .par_chunks(ROWS)
        .enumerate()
        .map(|(c, rows)| {
            let mut s = String::with_capacity(rows.len() * 600);
            for (o, r) in rows.iter().enumerate() {
                let i = c * ROWS + o;
                let _ = write!(s, "{},{}", r.t, r.phi);
                for q in r.joints {
                    let _ = write!(s, ",{q}");
                }
                let _ = write!(
                    s,
                    ",{},{},{},{}",
                    r.manipulability, r.singular_index, r.pos_err, r.rot_err
                );
                for v in d.velocities[i].iter().chain(&d.accelerations[i]) {
                    let _ = write!(s, ",{v}");
                }
                if let Some(c) = clearance.and_then(|c| c.get(i)) {
                    let _ = write!(s, ",{},{}", c.distance, c.pair);
                }
                s.push('\n');
            }
            s
        })
        .collect();
    s.extend(chunks);
    s
}

/// The ROS `trajectory_msgs/JointTrajectory` of a run (`joint_trajectory.json`): one point
/// per sample, positions as in `trajectory.csv`, velocities and accelerations its dq, ddq,
/// `joint_names` as in `redres urdf`.
pub fn joint_trajectory(run: &PlanResult) -> Result<JointTrajectory> {
    if let Some(timed) = &run.timed {
        return timed::timed_joint_trajectory(timed);
    }
    let t: Vec<f64> = run.resolution.samples.iter().map(|r| r.t).collect();
    let q: Vec<[f64; 7]> = run.resolution.samples.iter().map(|r| r.joints).collect();
    Ok(JointTrajectory::new(&t, &q, &run.derivatives)?)
}

/// `summary.json`: `version`, the trajectory (kind, timing, waypoints or rows, samples),
/// the joint limits (`null` = free), method, branch, solver status and iterations, each cost
/// term, the verification numbers and the resolved settings (defaults included). Wall
/// times are left out so that the file is byte-identical for the same config; they are in
/// [`Resolution::timings`] and the `redres plan` text output.
///
/// Position method: `candidates_per_sample`, `status` (the SQP's
/// [`crate::resolver::qp::StopReason`]), `qp`, `costs`, `start_costs`, `branches` (every
/// branch evaluated: `branch`, `outcome` = `feasible` with `costs` (unweighted terms,
/// weighted total), `weighted`, `start_costs`, `omega_min`, `omega_mean`, `travel`
/// (Σ|Δθ|, rad), `qp_stop`; or `infeasible` with `stage` and `reason`) and
/// `branch_choice` (`rule`, `chosen`, `evaluated`, `feasible`, `runner_up`, `why`). Velocity method: `status` = `integrated`, `velocity` (start
/// φ and branch, final drift, branch changes, limit violations) and `costs` (ω_ref = the
/// path's own largest ω); `verification.max_pos_err`/`max_rot_err` are its drift.
#[must_use]
pub fn summary_json(plan: &Plan, res: &Resolution) -> serde_json::Value {
    // The robot's limits, in the user's joint space (`null` = continuous).
    let limits: Vec<Option<[f64; 2]>> = plan
        .robot
        .limits()
        .iter()
        .map(|l| l.map(|l| [l.min(), l.max()]))
        .collect();
    let mut v = json!({
        "version": env!("CARGO_PKG_VERSION"),
        "trajectory": trajectory_json(plan),
        "joint_limits": limits,
        "method": res.method().as_str(),
        "branch": res.branch,
        "samples": res.samples.len(),
        "costs": res.costs,
        "verification": res.verification,
        "settings": plan.settings,
        "geometry": plan.robot.arm().geometry().as_array(),
    });
    if let (Some(check), Some(c)) = (&plan.collision, &res.clearance) {
        v["clearance"] = clearance::clearance_json(check, res, c);
    }
    // The robot's frames, conventions and limits, when they are not the model's defaults.
    if plan.robot != crate::robot::Robot::new(*plan.robot.arm().geometry()) {
        v["robot"] = json!(crate::config::RobotSpec::of(&plan.robot));
    }
    match &res.report {
        MethodReport::Position(p) => report::position(&mut v, p),
        MethodReport::CoarseToFine(c) => report::coarse_to_fine(&mut v, &plan.settings, c),
        MethodReport::Velocity(vel) => {
            v["status"] = json!("integrated");
            v["velocity"] = json!(vel);
        }
        MethodReport::Online(o) => {
            v["status"] = json!("streamed");
            // The horizon run: the configured one, or the one `horizon = "auto"` chose.
            let horizon = o
                .auto
                .map_or(plan.settings.online.horizon, |a| a.chosen.horizon);
            v["online"] = json!({ "horizon": horizon, "report": o });
        }
    }
    v
}

/// [`summary_json`] of a run, with `time_optimal` ([`time_optimal_json`]) when it is
/// retimed: what `summary.json` holds (but `files` and `timings`).
#[must_use]
pub fn summary(plan: &Plan, run: &PlanResult) -> serde_json::Value {
    let mut v = summary_json(plan, &run.resolution);
    if let Some(timed) = &run.timed {
        v["time_optimal"] = time_optimal_json(timed);
    }
    v
}

/// The path of `summary.json`: kind, timing, samples, and the waypoints — or, for a CSV
/// path, the file and its row count (the rows are the user's file, not repeated here;
/// `file` is null for dense poses given in code).
fn trajectory_json(plan: &Plan) -> serde_json::Value {
    let tr = &plan.trajectory;
    match &plan.csv_file {
        Some(file) => json!({
            "kind": "csv",
            "file": file.display().to_string(),
            "rows": tr.knot_times().len(),
            "between_rows": tr.kind().as_str(),
            "timing": tr.timing(),
            "samples": plan.samples,
            "at_rows": plan.at_rows,
        }),
        // Dense poses given in code: a CSV path without a file.
        None if plan.poses_given => json!({
            "kind": "csv",
            "file": null,
            "rows": tr.knot_times().len(),
            "between_rows": tr.kind().as_str(),
            "timing": tr.timing(),
            "samples": plan.samples,
            "at_rows": plan.at_rows,
        }),
        None => json!({
            "kind": tr.kind().as_str(),
            "timing": tr.timing(),
            "waypoints": tr.waypoints(),
            "samples": plan.samples,
            "at_rows": plan.at_rows,
        }),
    }
}

/// The names of the set written into `dir` by the previous run, from its `summary.json`
/// (`files`), and [`VIEW_HTML`], which `redres view` derives from that set (it would show
/// the previous plan beside the new one).
fn previous_set(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_to_string(dir.join(SUMMARY))
        .ok()
        .and_then(|text| serde_json::from_str::<serde_json::Value>(&text).ok())
        .and_then(|v| {
            v.get("files")?.as_array().map(|a| {
                a.iter()
                    .filter_map(|n| n.as_str().map(String::from))
                    .collect()
            })
        })
        .unwrap_or_default();
    names.push(VIEW_HTML.to_string());
    names
}

/// The page `redres view` writes into a plan directory (from `trajectory.csv` and
/// `summary.json`); a new plan into the directory removes it.
pub const VIEW_HTML: &str = "view.html";

/// The results file.
pub const TRAJECTORY: &str = "trajectory.csv";
/// The ROS joint trajectory.
pub const JOINT_TRAJECTORY: &str = "joint_trajectory.json";
/// The summary file; its `files` lists the whole set.
pub const SUMMARY: &str = "summary.json";

/// `trajectory.csv` and `summary.json` in memory, followed by `figures` (name, bytes, e.g.
/// from `plot::figures::figure_files`); `summary.json` lists the names of the whole set
/// under `files`.
pub fn output_files(
    plan: &Plan,
    run: &PlanResult,
    figures: Vec<(String, Vec<u8>)>,
) -> Result<Vec<(String, Vec<u8>)>> {
    let mut names = vec![
        TRAJECTORY.to_string(),
        JOINT_TRAJECTORY.to_string(),
        SUMMARY.to_string(),
    ];
    names.extend(figures.iter().map(|(n, _)| n.clone()));
    let mut summary = summary(plan, run);
    summary["files"] = json!(names);
    if plan.output.timings {
        summary["timings"] = stage_timings(run);
    }
    // The three documents side by side (each the same text as built alone).
    let (csv, (jt, summary)) = rayon::join(
        || trajectory_csv(run),
        || {
            rayon::join(
                || -> Result<String> {
                    serde_json::to_string(&joint_trajectory(run)?).map_err(|e| Error::Serialize {
                        what: JOINT_TRAJECTORY,
                        source: Box::new(e),
                    })
                },
                || {
                    serde_json::to_string_pretty(&summary).map_err(|e| Error::Serialize {
                        what: SUMMARY,
                        source: Box::new(e),
                    })
                },
            )
        },
    );
    let (jt, summary) = (jt?, summary?);
    let mut files = vec![
        (TRAJECTORY.to_string(), csv.into_bytes()),
        (JOINT_TRAJECTORY.to_string(), (jt + "\n").into_bytes()),
        (SUMMARY.to_string(), (summary + "\n").into_bytes()),
    ];
    files.extend(figures);
    Ok(files)
}

/// Write the outputs of a run — `trajectory.csv`, `summary.json` and the rendered
/// `figures` (none for `--no-figures`) — into `dir` as one set with
/// [`crate::output::write_set`]: all or nothing, and the files of the previous run's set
/// (listed in its `summary.json`) that this one does not rewrite are removed, so no stale
/// figure stays beside new results.
pub fn write_outputs(
    dir: &Path,
    plan: &Plan,
    run: &PlanResult,
    figures: Vec<(String, Vec<u8>)>,
) -> Result<Vec<PathBuf>> {
    let files = output_files(plan, run, figures)?;
    crate::output::write_set(dir, &files, &previous_set(dir))
}

/// One row of a `trajectory.csv` read back: t (s), φ (rad), θ1..θ7 (rad), and the 1-based
/// line it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryRow {
    /// Time, s.
    pub t: f64,
    /// φ, rad.
    pub phi: f64,
    /// θ1..θ7, rad.
    pub joints: [f64; 7],
    /// The line of the file, 1-based (the header is line 1).
    pub line: usize,
}

/// A plan output directory read back: what [`read_output`] returns.
#[derive(Debug, Clone)]
pub struct PlanOutput {
    /// d1..d4 of `summary.json`.
    pub geometry: Geometry,
    /// The branch of `summary.json`.
    pub branch: Branch,
    /// The rows of `trajectory.csv`, times strictly increasing.
    pub rows: Vec<TrajectoryRow>,
    /// The path of `trajectory.csv` (for errors about its rows).
    pub trajectory_path: PathBuf,
}

/// The columns a `trajectory.csv` starts with (those [`trajectory_csv`] writes first).
const CSV_COLUMNS: [&str; 9] = ["t", "phi", "q1", "q2", "q3", "q4", "q5", "q6", "q7"];

fn malformed(path: &Path, line: Option<usize>, reason: impl Into<String>) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        line,
        reason: reason.into(),
    }
}

/// Parse a plan's `trajectory.csv` (with the `csv` crate): its first nine columns must be
/// `t,phi,q1..q7`, every field a finite number, the times strictly increasing. `path`
/// only names the file in errors ([`Error::Malformed`] with the line and the column;
/// [`Error::InFile`] around [`TrajectoryError::NotIncreasing`] for the times).
///
/// ```
/// use redres::plan::parse_trajectory_csv;
/// let p = std::path::Path::new("trajectory.csv");
/// let rows = parse_trajectory_csv(p, "t,phi,q1,q2,q3,q4,q5,q6,q7\n0,0.5,1,2,3,4,5,6,7\n").unwrap();
/// assert_eq!((rows[0].phi, rows[0].joints[6], rows[0].line), (0.5, 7.0, 2));
/// let e = parse_trajectory_csv(p, "t,phi,q1,q2,q3,q4,q5,q6,q7\n1,0,0,0,0,0,0,0,0\n1,0,0,0,0,0,0,0,0\n");
/// assert!(e.unwrap_err().to_string().contains("line 3"));
/// ```
pub fn parse_trajectory_csv(path: &Path, text: &str) -> Result<Vec<TrajectoryRow>> {
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = rd
        .headers()
        .map_err(|e| malformed(path, Some(1), e.to_string()))?
        .clone();
    for (k, want) in CSV_COLUMNS.iter().enumerate() {
        if header.get(k).map(str::trim) != Some(*want) {
            return Err(malformed(
                path,
                Some(1),
                format!(
                    "column {} is {:?}, expected {want:?} (a redres plan trajectory.csv)",
                    k + 1,
                    header.get(k).unwrap_or("")
                ),
            ));
        }
    }
    let mut rows: Vec<TrajectoryRow> = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            malformed(path, line, e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        let mut v = [0.0; 9];
        for (k, slot) in v.iter_mut().enumerate() {
            let field = rec.get(k).unwrap_or("");
            *slot = field.trim().parse::<f64>().map_err(|_| {
                malformed(
                    path,
                    Some(line),
                    format!("{} = {field:?} is not a number", CSV_COLUMNS[k]),
                )
            })?;
            if !slot.is_finite() {
                return Err(malformed(
                    path,
                    Some(line),
                    format!("{} = {field} is not finite", CSV_COLUMNS[k]),
                ));
            }
        }
        if let Some(prev) = rows.last() {
            if !(v[0] > prev.t) {
                return Err(Error::InFile {
                    path: path.to_path_buf(),
                    line: Some(line),
                    source: Box::new(
                        TrajectoryError::NotIncreasing {
                            what: "t",
                            index: rows.len(),
                            value: v[0],
                            previous: prev.t,
                        }
                        .into(),
                    ),
                });
            }
        }
        let mut joints = [0.0; 7];
        joints.copy_from_slice(&v[2..]);
        rows.push(TrajectoryRow {
            t: v[0],
            phi: v[1],
            joints,
            line,
        });
    }
    Ok(rows)
}

/// Geometry and branch from a plan's `summary.json` (its `geometry` and `branch`).
pub fn parse_summary(path: &Path, text: &str) -> Result<(Geometry, Branch)> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| malformed(path, Some(e.line()), e.to_string()))?;
    let geometry = v
        .get("geometry")
        .and_then(|x| x.as_array())
        .and_then(|a| {
            a.iter()
                .map(serde_json::Value::as_f64)
                .collect::<Option<Vec<f64>>>()
        })
        .filter(|g| g.len() == 4)
        .ok_or_else(|| malformed(path, None, "`geometry` must be 4 numbers (d1..d4, mm)"))?;
    let geometry = Geometry::from_slice(&geometry).map_err(|e| Error::InFile {
        path: path.to_path_buf(),
        line: None,
        source: Box::new(e.into()),
    })?;
    let b = v
        .get("branch")
        .ok_or_else(|| malformed(path, None, "`branch` is missing"))?;
    let branch = serde_json::from_value::<Branch>(b.clone())
        .map_err(|_| malformed(path, None, format!("`branch` must be three ±1, got {b}")))?;
    Ok((geometry, branch))
}

/// Read back a plan output directory: `summary.json` (geometry, branch) and
/// `trajectory.csv` (the samples). Errors name the file, and the line when there is one.
pub fn read_output(dir: &Path) -> Result<PlanOutput> {
    let read = |name: &str| -> Result<(PathBuf, String)> {
        let p = dir.join(name);
        let s = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        Ok((p, s))
    };
    let (sp, summary) = read(SUMMARY)?;
    let (geometry, branch) = parse_summary(&sp, &summary)?;
    let (cp, csv) = read(TRAJECTORY)?;
    let rows = parse_trajectory_csv(&cp, &csv)?;
    Ok(PlanOutput {
        geometry,
        branch,
        rows,
        trajectory_path: cp,
    })
}
