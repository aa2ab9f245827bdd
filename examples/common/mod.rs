//! Shared driver of the case examples: load a config, run it, write outputs, print a report.

use redres::{config, plan};
use std::path::PathBuf;
use std::process::ExitCode;

/// Run the config given on the command line, or `default`.
pub fn main_for(default: &str) -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| default.to_string());
    match run(PathBuf::from(path)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(path: PathBuf) -> Result<(), redres::Error> {
    let p = config::load(&path)?;
    let r = plan::run(&p, &|| {})?;
    let mut written = plan::write_outputs(&p.output.dir, &p, &r, Vec::new())?;
    let res = &r.resolution;
    let t_fig = std::time::Instant::now();
    if p.output.figures {
        let knots: Vec<f64> = p.trajectory.waypoints().iter().map(|w| w.t).collect();
        let mut files =
            redres::plot::figures::figure_files(&p.output.name, &p.robot, &r.samples, res, &knots)?;
        // The case examples draw the GIF of the arm whatever `[output] animation` says (it
        // is off in the configs so that `redres plan` stays fast).
        files.push(redres::plot::animation::gif_file(
            &p.robot,
            res,
            p.collision.as_ref(),
            &p.output.name,
        )?);
        written.extend(redres::output::write_set(
            std::path::Path::new("plots"),
            &files,
            &[],
        )?);
    }
    let t_fig = t_fig.elapsed().as_secs_f64();
    let v = &res.verification;
    match (res.grid(), res.qp()) {
        (Some(grid), Some(qp)) => {
            println!(
                "{}: {} samples × {} candidates, branch {}",
                path.display(),
                res.samples.len(),
                grid.cols(),
                res.branch
            );
            println!(
                "time {:.3} s (prepare {:.3}, candidates {:.3}, DP {:.3}, QP {:.3} in {} iterations, verify {:.3})",
                r.seconds, res.timings.prepare, res.timings.candidates, res.timings.global, res.timings.qp, qp.iterations, res.timings.verify
            );
            println!(
                "QP: {} iterations, {} accepted, last status {}, converged {}",
                qp.iterations,
                qp.accepted,
                qp.last_status.map_or("none".to_string(), |s| s.to_string()),
                qp.converged()
            );
            println!("cost start {:?}", qp.initial);
        }
        _ => {
            println!(
                "{}: {} samples, velocity method, start branch {}",
                path.display(),
                res.samples.len(),
                res.branch
            );
            println!(
                "time {:.3} s (prepare {:.3}, start {:.3}, integrate {:.3}, verify {:.3}); {:?}",
                r.seconds,
                res.timings.prepare,
                res.timings.candidates,
                res.timings.integrate,
                res.timings.verify,
                res.velocity()
            );
        }
    }
    println!("cost final {:?}", res.costs);
    println!(
        "tracking: max pos err {:.2e} mm, max rot err {:.2e} rad; min sigma_min {:.4}; min distance to singular phi {:.4} rad",
        v.max_pos_err, v.max_rot_err, v.min_sigma_min, v.min_singular_distance
    );
    println!(
        "phi: max |dphi| {:.4} rad, max |d2phi| {:.2e} rad; theta2 range {:.2e} rad",
        v.max_dphi, v.max_d2phi, v.theta2_range
    );
    println!(
        "omega: min {:.1}, mean {:.1}, max {:.1} mm^3; sum = {:.3} of the per-sample maximum",
        v.omega_min, v.omega_mean, v.omega_max, v.omega_fraction_of_max
    );
    if p.output.figures {
        println!("figures drawn in {t_fig:.2} s");
    }
    for w in written {
        println!("wrote {}", w.display());
    }
    Ok(())
}
