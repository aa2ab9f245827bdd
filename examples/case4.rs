//! Case 4 (issue 22): `cargo run --release --example case4 [CONFIG]`.
//! Reads `configs/case4.toml` (Case 3's path with obstacles), plans it with the collision
//! check and without it (the same config, obstacles and `min_clearance` removed), measures
//! both plans' clearance against the same obstacles, writes `out/case4/`, the figures in
//! `plots/` (`case4_clearance.png` shows both plans; `case4_arm.gif` the collision-aware
//! plan with the obstacles and its capsules coloured by clearance) and prints the mean ω
//! of both.

use redres::collision::Skeleton;
use redres::plot::clearance::{clearance_files, ClearanceCurve};
use redres::{config, plan, Joints};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "configs/case4.toml".to_string());
    match run(PathBuf::from(path)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(path: PathBuf) -> Result<(), Box<dyn std::error::Error>> {
    let p = config::load(&path)?;
    let check = p
        .collision
        .clone()
        .ok_or("the config has no collision check ([[obstacles]] or min_clearance)")?;
    let aware = plan::run(&p, &|| {})?;
    let free_plan = config::Plan {
        collision: None,
        ..p.clone()
    };
    let free = plan::run(&free_plan, &|| {})?;
    // The free plan's clearance against the same obstacles (and its own links).
    let free_clear = free
        .resolution
        .samples
        .iter()
        .map(|s| {
            let sk = Skeleton::of(&p.robot, &Joints::try_new(s.joints)?)?;
            let c = check.scene().clearance(&sk)?.ok_or("nothing to check")?;
            Ok((s.t, c.distance, c.pair.to_string()))
        })
        .collect::<Result<Vec<_>, Box<dyn std::error::Error>>>()?;
    let aware_clear = aware
        .resolution
        .clearance
        .as_ref()
        .ok_or("the collision-aware plan has no clearance")?;

    let res = &aware.resolution;
    let knots: Vec<f64> = p.trajectory.waypoints().iter().map(|w| w.t).collect();
    let mut files =
        redres::plot::figures::figure_files(&p.output.name, &p.robot, &aware.samples, res, &knots)?;
    let curves = [
        ClearanceCurve {
            label: "collision-aware plan".to_string(),
            points: res
                .samples
                .iter()
                .zip(aware_clear)
                .map(|(s, c)| (s.t, c.distance))
                .collect(),
        },
        ClearanceCurve {
            label: "obstacle-free plan (Case 3's φ), same obstacles".to_string(),
            points: free_clear.iter().map(|c| (c.0, c.1)).collect(),
        },
    ];
    files.extend(clearance_files(
        &p.output.name,
        &curves,
        check.min_clearance(),
        &knots,
    )?);
    // The GIF of the collision-aware plan: the obstacles and the link capsules coloured by
    // their clearance.
    files.push(redres::plot::animation::gif_file(
        &p.robot,
        res,
        Some(&check),
        &p.output.name,
    )?);
    let mut written = plan::write_outputs(&p.output.dir, &p, &aware, Vec::new())?;
    written.extend(redres::output::write_set(Path::new("plots"), &files, &[])?);

    let worst = |v: &mut dyn Iterator<Item = (usize, f64)>| {
        v.fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
    };
    let (fi, fw) = worst(&mut free_clear.iter().map(|c| c.1).enumerate());
    let (ai, aw) = worst(&mut aware_clear.iter().map(|c| c.distance).enumerate());
    let colliding = free_clear.iter().filter(|c| c.1 < 0.0).count();
    println!(
        "obstacle-free plan: least clearance {fw:.3} mm at sample {fi} (t = {:.1} s, {}); {colliding} of {} samples in collision",
        free_clear[fi].0,
        free_clear[fi].2,
        free_clear.len()
    );
    println!(
        "collision-aware plan: least clearance {aw:.3} mm at sample {ai} (t = {:.1} s, {}); min_clearance {} mm",
        res.samples[ai].t,
        aware_clear[ai].pair,
        check.min_clearance()
    );
    let (mf, ma) = (
        free.resolution.verification.omega_mean,
        res.verification.omega_mean,
    );
    println!(
        "mean omega: obstacle-free {mf:.1} mm^3, collision-aware {ma:.1} mm^3, ratio {:.4}",
        ma / mf
    );
    println!("cost final {:?}", res.costs);
    for w in written {
        println!("wrote {}", w.display());
    }
    Ok(())
}
