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

use crate::config::{self, Plan};
use crate::error::{Error, Result};
use crate::resolver::{self, MethodReport, Resolution};
use crate::trajectory::Sample;
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A finished run.
#[derive(Debug, Clone)]
pub struct PlanResult {
    /// The samples of the planned trajectory.
    pub samples: Vec<Sample>,
    /// The resolver's result.
    pub resolution: Resolution,
    /// Wall time of sampling + resolving, s (figures excluded).
    pub seconds: f64,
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
    let resolution = resolver::resolve(&plan.arm, &samples, &plan.settings, progress)
        .map_err(config::field_error_to_key)?;
    Ok(PlanResult {
        samples,
        resolution,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The CSV of a run: `t,phi,q1..q7,manipulability,singular_index,pos_err,rot_err`.
/// Numbers in Rust's shortest round-trip form, so the file is byte-identical whenever the
/// numbers are.
#[must_use]
pub fn trajectory_csv(res: &Resolution) -> String {
    let mut s =
        String::from("t,phi,q1,q2,q3,q4,q5,q6,q7,manipulability,singular_index,pos_err,rot_err\n");
    for r in &res.samples {
        let _ = write!(s, "{},{}", r.t, r.phi);
        for q in r.joints {
            let _ = write!(s, ",{q}");
        }
        let _ = writeln!(
            s,
            ",{},{},{},{}",
            r.manipulability, r.singular_index, r.pos_err, r.rot_err
        );
    }
    s
}

/// `summary.json`: method, branch, solver status and iterations, each cost term, the
/// verification numbers and the settings used. Timings are left out so that the file is
/// reproducible; they are in [`Resolution::timings`].
///
/// Position method: `candidates_per_sample`, `status` (the SQP's
/// [`resolver::qp::StopReason`]), `qp`, `costs`, `start_costs`. Velocity method: `status` = `integrated`, `velocity` (start
/// φ and branch, final drift, branch changes, limit violations) and `costs` (ω_ref = the
/// path's own largest ω); `verification.max_pos_err`/`max_rot_err` are its drift.
#[must_use]
pub fn summary_json(plan: &Plan, res: &Resolution) -> serde_json::Value {
    let mut v = json!({
        "method": res.method().as_str(),
        "branch": res.branch,
        "samples": res.samples.len(),
        "costs": res.costs,
        "verification": res.verification,
        "settings": plan.settings,
        "geometry": plan.arm.geometry().as_array(),
    });
    match &res.report {
        MethodReport::Position(p) => {
            v["candidates_per_sample"] = json!(p.grid.cols());
            v["status"] = json!(p.qp.stop);
            v["qp"] = json!({
                "iterations": p.qp.iterations,
                "accepted_steps": p.qp.accepted,
                "last_solver_status": p.qp.last_status,
                "solver_iterations": p.qp.solver_iterations,
            });
            v["start_costs"] = json!(p.qp.initial);
        }
        MethodReport::Velocity(vel) => {
            v["status"] = json!("integrated");
            v["velocity"] = json!(vel);
        }
    }
    v
}

/// The names of the set written into `dir` by the previous run, from its `summary.json`
/// (`files`); empty when there is none.
fn previous_set(dir: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(dir.join(SUMMARY)) else {
        return Vec::new();
    };
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()
        .and_then(|v| {
            v.get("files")?.as_array().map(|a| {
                a.iter()
                    .filter_map(|n| n.as_str().map(String::from))
                    .collect()
            })
        })
        .unwrap_or_default()
}

/// The results file.
pub const TRAJECTORY: &str = "trajectory.csv";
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
    let mut names = vec![TRAJECTORY.to_string(), SUMMARY.to_string()];
    names.extend(figures.iter().map(|(n, _)| n.clone()));
    let mut summary = summary_json(plan, &run.resolution);
    summary["files"] = json!(names);
    let summary = serde_json::to_string_pretty(&summary).map_err(|e| Error::Serialize {
        what: SUMMARY,
        source: Box::new(e),
    })?;
    let mut files = vec![
        (
            TRAJECTORY.to_string(),
            trajectory_csv(&run.resolution).into_bytes(),
        ),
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
