//! `redres plan`: load the config with the command line's overrides, run it with a
//! progress bar, draw the figures, write the output set, and report the run.

use super::{to_json, CliError};
use crate::cli::args::{parse_list, PlanArgs};
use redres::config::Plan;
use redres::plan::PlanResult;
use redres::resolver::{MethodReport, PositionReport, Resolution};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Run `redres plan`: the report (text, or the summary as JSON with `--json`).
///
/// On a worker of rayon's pool, so that the parallel loops of the figures and the output
/// files fork from a worker instead of injecting each from the main thread (which then
/// sleeps until it is done; `redres::resolver::resolve_model_with` does the same for the
/// resolution).
pub fn plan(a: &PlanArgs) -> Result<String, CliError> {
    rayon::scope(|_| plan_in_pool(a))
}

/// [`plan`] on the thread it is called on.
fn plan_in_pool(a: &PlanArgs) -> Result<String, CliError> {
    let p = load(a)?;
    let bar = progress_bar(&p);
    let mut r = redres::plan::run(&p, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let figure_clock = std::time::Instant::now();
    let figures = figures(&p, &r)?;
    r.figure_seconds = figure_clock.elapsed().as_secs_f64();
    let written = redres::plan::write_outputs(&p.output.dir, &p, &r, figures)?;
    if a.json {
        return to_json(&redres::plan::summary(&p, &r));
    }
    Ok(report(&p, &r, &written))
}

/// The config of `a.config` with the command line's overrides (output directory,
/// figures, animation, timings, robot, geometry).
fn load(a: &PlanArgs) -> Result<Plan, CliError> {
    let mut p = redres::config::load(&a.config)?;
    if let Some(dir) = &a.out {
        p.output.dir = dir.clone();
    }
    if a.no_figures {
        p.output.figures = false;
    }
    if a.animation {
        p.output.animation = true;
    }
    if a.timings {
        p.output.timings = true;
    }
    if let Some(path) = &a.robot {
        p.robot = redres::config::load_robot(path)?;
    }
    if let Some(g) = &a.geometry {
        let geometry = redres::Geometry::from_slice(&parse_list("geometry", g)?)?;
        p.robot = p.robot.clone().with_geometry(geometry);
    }
    Ok(p)
}

/// A bar over the grid rows (position method) or the samples, on stderr when it is a
/// terminal (hidden otherwise).
fn progress_bar(p: &Plan) -> indicatif::ProgressBar {
    use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
    use std::io::IsTerminal;
    let rows = match p.settings.method {
        redres::resolver::Method::Position => p.samples as u64 * branch_count(p),
        redres::resolver::Method::Velocity
        | redres::resolver::Method::Online
        | redres::resolver::Method::CoarseToFine => p.samples as u64,
    };
    let bar = if std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(rows), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("candidates {bar:40} {pos}/{len} samples {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// The figure files (name, bytes) the config asks for, the GIF last.
fn figures(p: &Plan, r: &PlanResult) -> Result<Vec<(String, Vec<u8>)>, CliError> {
    let res = &r.resolution;
    let mut figures = if p.output.figures {
        // In the time of the run's time law (retimed: the new times).
        let (samples, drawn, knots) = redres::plan::figure_inputs(p, r);
        let mut f = redres::plot::figures::figure_files(
            &p.output.name,
            &p.robot,
            &samples,
            &drawn,
            &knots,
        )?;
        if let Some(t) = &r.timed {
            f.extend(redres::plot::mvc::mvc_files(&p.output.name, &t.retimed)?);
        }
        if let (Some(check), Some(c)) = (&p.collision, &drawn.clearance) {
            let curve = redres::plot::clearance::ClearanceCurve {
                label: "least clearance of the plan".to_string(),
                points: drawn
                    .samples
                    .iter()
                    .zip(c)
                    .map(|(s, c)| (s.t, c.distance))
                    .collect(),
            };
            f.extend(redres::plot::clearance::clearance_files(
                &p.output.name,
                &[curve],
                check.min_clearance(),
                &knots,
            )?);
        }
        f
    } else {
        Vec::new()
    };
    if p.output.animation {
        // The GIF draws the robot (base, tool, true chain) and the collision check.
        figures.push(redres::plot::animation::gif_file(
            &p.robot,
            res,
            p.collision.as_ref(),
            &p.output.name,
        )?);
    }
    Ok(figures)
}

/// The text report of a run: the method's lines, the costs, the verification, the wall
/// times and the files written.
fn report(p: &Plan, r: &PlanResult, written: &[PathBuf]) -> String {
    let res = &r.resolution;
    let v = &res.verification;
    let mut s = String::new();
    method_lines(&mut s, p, r);
    let (c, w) = (&res.costs, &p.settings.weights);
    let _ = writeln!(
        s,
        "costs (weight x unweighted term = weighted): manipulability {} x {:.6} = {:.6}, travel {} x {:.6} = {:.6}, theta2 hold {} x {:.6} = {:.6}, smoothness {} x {:.6} = {:.6}; total (sum of weighted) {:.6}",
        w.manipulability, c.manipulability, w.manipulability * c.manipulability,
        w.travel, c.travel, w.travel * c.travel,
        w.theta2_hold, c.theta2_hold, w.theta2_hold * c.theta2_hold,
        w.smoothness, c.smoothness, w.smoothness * c.smoothness,
        c.total
    );
    let _ = writeln!(s, "max pos err {:.2e} mm, max rot err {:.2e} rad, min sigma_min {:.4}, min singular distance {:.4} rad",
        v.max_pos_err, v.max_rot_err, v.min_sigma_min, v.min_singular_distance);
    let _ = writeln!(
        s,
        "omega min/mean/max {:.1}/{:.1}/{:.1} mm^3, max |dphi| {:.2e} rad, theta2 range {:.2e} rad",
        v.omega_min, v.omega_mean, v.omega_max, v.max_dphi, v.theta2_range
    );
    if let Some(t) = &r.timed {
        time_optimal_line(&mut s, t);
    }
    let tm = &res.timings;
    let _ = writeln!(
        s,
        "wall time (s): sampling {:.3}, prediction {:.3}, candidates {:.3}, DP {:.3}, QP {:.3}, integration {:.3}, verification {:.3}, retiming {:.3}, figures {:.3}",
        r.sampling_seconds, tm.prepare, tm.candidates, tm.global, tm.qp, tm.integrate, tm.verify,
        r.timed.as_ref().map_or(0.0, |t| t.seconds), r.figure_seconds
    );
    for w in written {
        let _ = writeln!(s, "wrote {}", w.display());
    }
    s.trim_end().to_string()
}

/// The line of a time-optimal timing: its duration beside the uniform one, how much of
/// it a limit binds, the rows written.
fn time_optimal_line(s: &mut String, t: &redres::plan::TimedRun) {
    let v = redres::plan::time_optimal_json(t);
    let rows = match t.rate_hz {
        Some(hz) => format!("{} rows at {hz} Hz", t.rows.len()),
        None => format!("{} rows (one per sample)", t.rows.len()),
    };
    let _ = writeln!(
        s,
        "time-optimal timing: {:.4} s (a uniform slow-down keeping the same limits: {:.4} s; the path's own: {:.4} s); a limit active {:.1} % of the time; {rows}",
        t.retimed.duration(),
        t.retimed.uniform_duration(),
        v["path_duration"].as_f64().unwrap_or(f64::NAN),
        100.0 * v["active_fraction"].as_f64().unwrap_or(f64::NAN),
    );
}

/// The lines of the method that ran: samples, branch and time; per branch and the SQP's
/// stop (position), the drift (velocity), the window solves (online).
fn method_lines(s: &mut String, p: &Plan, r: &PlanResult) {
    let res = &r.resolution;
    match &res.report {
        MethodReport::Position(pos) => position_lines(s, res, pos, r.seconds),
        MethodReport::CoarseToFine(c) => {
            let _ = writeln!(
                s,
                "coarse to fine: {} knots of {} samples, {} refinement(s)",
                c.knots.len(),
                res.samples.len(),
                c.refinements.len()
            );
            position_lines(s, res, &c.coarse, r.seconds);
        }
        MethodReport::Velocity(vel) => {
            let _ = writeln!(
                s,
                "velocity method: {} samples, start branch {} at phi {:.6}, {:.3} s",
                res.samples.len(),
                vel.start_branch,
                vel.start_phi,
                r.seconds
            );
            let _ = writeln!(
                s,
                "drift: final {:.2e} mm / {:.2e} rad; {} branch changes, {} samples outside the joint limits",
                vel.final_pos_err, vel.final_rot_err, vel.branch_changes, vel.limit_violations
            );
        }
        MethodReport::Online(o) => {
            let _ = writeln!(
                s,
                "online method: {} samples, horizon {}, branch {}, {:.3} s",
                res.samples.len(),
                // The horizon run: the chosen one with `horizon = "auto"`.
                o.auto.as_ref().map_or_else(
                    || p.settings.online.horizon.to_string(),
                    |a| format!(
                        "{} (auto: probe of {} samples, {} tried, tolerances {})",
                        a.chosen.horizon,
                        a.probe,
                        a.tried,
                        if a.met { "met" } else { "not met" }
                    )
                ),
                res.branch,
                r.seconds
            );
            let _ = writeln!(
                s,
                "{} window solves, {} SQP steps accepted, {} cold starts",
                o.solves, o.accepted, o.cold_starts
            );
        }
    }
}

/// The position method's lines: the grid, every branch, the choice, the SQP's stop.
fn position_lines(s: &mut String, res: &Resolution, pos: &PositionReport, seconds: f64) {
    let _ = writeln!(
        s,
        "{} samples x {} candidates, branch {}, {:.3} s",
        res.samples.len(),
        pos.grid.cols(),
        res.branch,
        seconds
    );
    for b in &pos.branches {
        let _ = writeln!(s, "{}", branch_line(b));
    }
    let _ = writeln!(s, "chose {}", pos.selection.why());
    let qp = &pos.qp;
    let last = qp
        .last_status
        .map_or_else(|| "no solve".to_string(), |st| st.to_string());
    let stop = serde_json::to_value(qp.stop)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default();
    if qp.stop == redres::resolver::qp::StopReason::MaxIterations {
        let _ = writeln!(
            s,
            "QP: stopped at the iteration cap ({}), not converged ({} steps accepted, last solve {last})",
            qp.iterations, qp.accepted
        );
    } else if qp.converged() {
        let _ = writeln!(
            s,
            "QP: converged ({stop}) in {} iterations ({} accepted, last solve {last})",
            qp.iterations, qp.accepted
        );
    } else {
        let _ = writeln!(
            s,
            "QP: stopped ({stop}), not converged, after {} iterations ({} accepted, last solve {last})",
            qp.iterations, qp.accepted
        );
    }
}

/// One line of the per-branch report.
fn branch_line(b: &redres::resolver::BranchReport) -> String {
    use redres::resolver::BranchOutcome;
    match &b.outcome {
        BranchOutcome::Feasible(f) => {
            let (c, w) = (&f.costs, &f.weighted);
            let stop = serde_json::to_value(f.qp_stop)
                .ok()
                .and_then(|v| v.as_str().map(String::from))
                .unwrap_or_default();
            format!(
                "branch {}: feasible, cost {:.6} (start {:.6}; weighted: manipulability {:.6}, travel {:.6}, theta2 hold {:.6}, smoothness {:.6}; unweighted: {:.6}, {:.6}, {:.6}, {:.6}), omega min {:.1} mean {:.1} mm^3, joint travel {:.4} rad, QP {stop}",
                b.branch, c.total, f.start_costs.total,
                w.manipulability, w.travel, w.theta2_hold, w.smoothness,
                c.manipulability, c.travel, c.theta2_hold, c.smoothness,
                f.omega_min, f.omega_mean, f.travel
            )
        }
        BranchOutcome::Infeasible { stage, reason } => {
            format!(
                "branch {}: infeasible at {}: {reason}",
                b.branch,
                stage.as_str()
            )
        }
    }
}

fn branch_count(p: &redres::config::Plan) -> u64 {
    p.settings.branch.branches(&p.robot.model_arm()).len() as u64
}
