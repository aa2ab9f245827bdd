//! A planning run end to end: sample the trajectory, resolve φ, and write
//! `trajectory.csv`, `summary.json` (SPEC.md §7) and the figures.
//!
//! Outputs are written atomically: everything is rendered in memory, every file goes to a
//! temporary name in the output directory first, and the files are renamed into place only
//! when all of them were written, so a failed run leaves no partial files behind. (A rename
//! failing half-way through the set — an OS error after every write succeeded — can still
//! leave the earlier files of the set in place; the temporary files are removed.)

use crate::config::Plan;
use crate::error::{Error, Result};
use crate::resolver::{self, Resolution};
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

/// Sample the trajectory and resolve φ.
pub fn run(plan: &Plan, progress: &(dyn Fn() + Sync)) -> Result<PlanResult> {
    let t = Instant::now();
    let samples = plan.trajectory.sample(plan.samples)?;
    let resolution = resolver::resolve(&plan.arm, &samples, &plan.settings, progress)?;
    Ok(PlanResult {
        samples,
        resolution,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// The CSV of SPEC.md §7: `t,phi,q1..q7,manipulability,singular_index,pos_err,rot_err`.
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
        "method": res.method.as_str(),
        "branch": res.branch.to_ints(),
        "samples": res.samples.len(),
        "costs": res.costs,
        "verification": res.verification,
        "settings": plan.settings,
        "geometry": plan.arm.geometry().as_array(),
    });
    if let Some(grid) = &res.grid {
        v["candidates_per_sample"] = json!(grid.cols());
    }
    if let Some(qp) = &res.qp {
        v["status"] = json!(qp.stop);
        v["qp"] = json!({
            "iterations": qp.iterations,
            "accepted_steps": qp.accepted,
            "last_solver_status": qp.last_status,
            "solver_iterations": qp.solver_iterations,
        });
        v["start_costs"] = json!(qp.initial);
    }
    if let Some(vel) = &res.velocity {
        v["status"] = json!("integrated");
        v["velocity"] = json!(vel);
    }
    v
}

/// Write `files` (name, bytes) into `dir` atomically as a set.
pub fn write_files(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    let io = |p: &Path, e: std::io::Error| Error::Io {
        path: p.display().to_string(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let mut temps = Vec::new();
    let cleanup = |temps: &[PathBuf]| {
        for t in temps {
            let _ = std::fs::remove_file(t);
        }
    };
    for (name, bytes) in files {
        let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        if let Err(e) = std::fs::write(&tmp, bytes) {
            cleanup(&temps);
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&tmp, e));
        }
        temps.push(tmp);
    }
    let mut out = Vec::new();
    for ((name, _), tmp) in files.iter().zip(&temps) {
        let dest = dir.join(name);
        if let Err(e) = std::fs::rename(tmp, &dest) {
            cleanup(&temps);
            return Err(io(&dest, e));
        }
        out.push(dest);
    }
    Ok(out)
}

/// `trajectory.csv` and `summary.json` in memory, plus the figures when `figures` is set
/// (and the GIF `{name}_arm.gif` when `[output] animation` is set too).
pub fn output_files(
    plan: &Plan,
    run: &PlanResult,
    figures: bool,
) -> Result<Vec<(String, Vec<u8>)>> {
    let summary =
        serde_json::to_string_pretty(&summary_json(plan, &run.resolution)).map_err(|e| {
            Error::Io {
                path: "summary.json".into(),
                reason: e.to_string(),
            }
        })?;
    let mut files = vec![
        (
            "trajectory.csv".to_string(),
            trajectory_csv(&run.resolution).into_bytes(),
        ),
        ("summary.json".to_string(), (summary + "\n").into_bytes()),
    ];
    if figures {
        files.extend(crate::plot::figures::figure_files(
            &plan.output.name,
            plan,
            run,
        )?);
        if plan.output.animation {
            let gif = crate::plot::animation::plan_gif(plan, run)?;
            files.push((format!("{}_arm.gif", plan.output.name), gif));
        }
    }
    Ok(files)
}

/// Write all outputs of a run (results and, if configured, figures) into `dir` as one
/// atomic set.
pub fn write_outputs(dir: &Path, plan: &Plan, run: &PlanResult) -> Result<Vec<PathBuf>> {
    write_files(dir, &output_files(plan, run, plan.output.figures)?)
}

/// Write `trajectory.csv` and `summary.json` only.
pub fn write_results(dir: &Path, plan: &Plan, run: &PlanResult) -> Result<Vec<PathBuf>> {
    write_files(dir, &output_files(plan, run, false)?)
}
