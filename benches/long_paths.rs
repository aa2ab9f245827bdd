//! Long, dense CSV paths planned coarse to fine (issue 24, "Long paths").
//!
//! Writes Case 3's path (configs/case3.toml: its rpy cubic spline through four poses in
//! 100 s) as CSV files of 10 000 and 100 000 rows (t = 100·i/(N − 1) s, ≈ 1 kHz for the
//! larger) and their configs into `target/long_paths/` (never committed: 10 MB), then
//! plans, in this process:
//!
//! - `full_10000.toml`: the position method on every one of the 10 000 rows (the
//!   full-resolution reference), with the default 30 SQP iterations, and
//!   `full_conv_10000.toml` the same with up to 400 (its SQP converges: the default stops
//!   at the iteration cap on this path);
//! - `c2f_10000.toml`, `c2f_100000.toml`: `method = "coarse_to_fine"` (1000 knots);
//!
//! and prints each plan's wall time, joint travel Σ|Δq| (rad), its difference from the
//! reference, the knots and refinements, the largest FK error, and whether the
//! coarse-to-fine 10 000-row plan gives the same `trajectory.csv` bytes at 1 and 2
//! threads. The peak RSS is measured outside, on the CLI:
//!
//! ```text
//! cargo bench --bench long_paths -- --write-only     # only the files
//! /usr/bin/time -v target/release/redres plan target/long_paths/c2f_100000.toml --no-figures --out /tmp/c2f
//! ```
//!
//! Without `--bench` (as in `cargo test --all-targets`) it writes and plans a 2000-row
//! path only.
#![allow(missing_docs)]

use redres::{config, plan, resolver};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Case 3's path as a CSV of `n` rows.
fn write_csv(dir: &Path, n: usize) -> PathBuf {
    let base =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    let samples = base.trajectory.sample(n).unwrap();
    let mut s = String::with_capacity(n * 120);
    s.push_str("t,x,y,z,roll,pitch,yaw\n");
    for x in &samples {
        let p = x.xyz_rpy;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            x.t, p[0], p[1], p[2], p[3], p[4], p[5]
        );
    }
    let path = dir.join(format!("case3_{n}.csv"));
    std::fs::write(&path, s).unwrap();
    path
}

/// A config of Case 3's tables on the CSV of `n` rows with `method`.
fn write_config(dir: &Path, n: usize, method: &str, name: &str, extra: &str) -> PathBuf {
    let text = format!(
        "[robot]\ngeometry = [10.0, 20.0, 30.0, 20.0]\n\
         [trajectory]\nkind = \"csv\"\nfile = \"case3_{n}.csv\"\n\
         [candidates]\ncount = 1440\nsingular_margin = 0.05\nmin_manipulability = 100.0\nbranch = [1, 1, 1]\n\
         [weights]\nmanipulability = 1.0\ntravel = 0.002\ntheta2_hold = 0.0\nsmoothness = 1e-7\n\
         [resolver]\nmethod = \"{method}\"\n\
         [dp]\nmax_phi_step = 0.02\n\
         [output]\ndir = \"out_{name}\"\nfigures = false\n{extra}"
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

struct Planned {
    seconds: f64,
    travel: f64,
    csv: String,
    max_pos_err: f64,
    knots: Option<(usize, usize)>,
}

fn run(config_path: &Path, threads: usize) -> Planned {
    let p = config::load(config_path).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let t = Instant::now();
    let r = pool.install(|| plan::run(&p, &|| {})).unwrap();
    let seconds = t.elapsed().as_secs_f64();
    let res = &r.resolution;
    Planned {
        seconds,
        travel: resolver::joint_travel(&res.samples),
        csv: plan::trajectory_csv(&r),
        max_pos_err: res.verification.max_pos_err,
        knots: res
            .coarse_to_fine()
            .map(|c| (c.knots.len(), c.refinements.len())),
    }
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let write_only = std::env::args().any(|a| a == "--write-only");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/long_paths");
    std::fs::create_dir_all(&dir).unwrap();
    let (small, large) = if full || write_only {
        (10_000, 100_000)
    } else {
        (1000, 2000)
    };
    for n in [small, large] {
        write_csv(&dir, n);
    }
    let reference = write_config(&dir, small, "position", &format!("full_{small}"), "");
    let converged = write_config(
        &dir,
        small,
        "position",
        &format!("full_conv_{small}"),
        "[qp]\nmax_iterations = 400\n",
    );
    let c2f_small = write_config(&dir, small, "coarse_to_fine", &format!("c2f_{small}"), "");
    let c2f_large = write_config(&dir, large, "coarse_to_fine", &format!("c2f_{large}"), "");
    println!("wrote {} (rows {small} and {large})", dir.display());
    if write_only {
        return;
    }
    let r = run(&reference, 2);
    println!(
        "full resolution, {small} rows, 30 SQP iterations: {:.3} s, travel {:.6} rad, max FK error {:.1e} mm",
        r.seconds, r.travel, r.max_pos_err
    );
    let rc = run(&converged, 2);
    println!(
        "full resolution, {small} rows, SQP converged: {:.3} s, travel {:.6} rad, max FK error {:.1e} mm",
        rc.seconds, rc.travel, rc.max_pos_err
    );
    for (path, n) in [(&c2f_small, small), (&c2f_large, large)] {
        let c = run(path, 2);
        let (knots, refinements) = c.knots.unwrap_or((0, 0));
        let pct = |x: f64| 100.0 * (c.travel - x) / x;
        println!(
            "coarse to fine, {n} rows: {:.3} s, {knots} knots, {refinements} refinement(s), travel {:.6} rad ({:+.4} % against the converged full {small}-row plan, {:+.4} % against the 30-iteration one), max FK error {:.1e} mm",
            c.seconds,
            c.travel,
            pct(rc.travel),
            pct(r.travel),
            c.max_pos_err
        );
        let one = run(path, 1);
        println!(
            "coarse to fine, {n} rows, 1 thread: {:.3} s; trajectory.csv the same bytes at 1 and 2 threads: {}",
            one.seconds,
            one.csv == c.csv
        );
    }
}
