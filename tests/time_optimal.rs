//! Time-optimal parameterisation (issue 23) on Case 3's resolved joint path, against the
//! `toppra` Python package (TOPP-RA, its SplineInterpolator with natural end conditions
//! through the same samples, the same grid, JointVelocityConstraint and
//! JointAccelerationConstraint, at rest at both ends). `toppra` is pip-installed when
//! python3 lacks it (`.ci/python.sh deps`); the test never skips.

use redres::time_optimal::{parameterize, JointPath, Limit, Limits, TimeLaw};
use redres::{config, plan};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::Instant;

/// (t, q1..q7) of Case 3's `trajectory.csv`, planned once per test process.
fn case3_joint_path() -> &'static (Vec<f64>, Vec<[f64; 7]>) {
    static PATH: OnceLock<(Vec<f64>, Vec<[f64; 7]>)> = OnceLock::new();
    PATH.get_or_init(|| {
        let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
        let run = plan::run(&config::load(&config).unwrap(), &|| {}).unwrap();
        let csv = plan::trajectory_csv(&run);
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        let (ct, cq) = (col("t"), col("q1"));
        assert_eq!(
            &header[cq..cq + 7],
            ["q1", "q2", "q3", "q4", "q5", "q6", "q7"]
        );
        let mut t = Vec::new();
        let mut q = Vec::new();
        for line in lines {
            let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
            t.push(f[ct]);
            q.push(std::array::from_fn(|j| f[cq + j]));
        }
        (t, q)
    })
}

/// python3 with `toppra` importable: `setup::python_packages` pip-installs it when missing
/// (once per test process, shared with the Python suite).
fn ensure_toppra() {
    crate::setup::python_packages();
    let ok = Command::new("python3")
        .args(["-c", "import toppra, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(ok, "toppra does not import after .ci/python.sh deps");
}

/// toppra's duration on the same samples, grid and limits, and its best wall time, s.
fn toppra_duration(s: &[f64], q: &[[f64; 7]], limits: &Limits, tag: &str) -> (f64, f64) {
    ensure_toppra();
    let input = serde_json::json!({
        "s": s,
        "q": q,
        "max_joint_speed": limits.max_joint_speed,
        "max_joint_acceleration": limits.max_joint_acceleration,
    });
    let file: PathBuf =
        std::env::temp_dir().join(format!("redres-toppra-{}-{tag}.json", std::process::id()));
    std::fs::write(&file, input.to_string()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/toppra_duration.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(&file)
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    assert!(
        out.status.success(),
        "toppra failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        v["duration"].as_f64().unwrap(),
        v["seconds"].as_f64().unwrap(),
    )
}

/// The largest |dq_j|/v_j and |ddq_j|/a_j by central differences of q(s(t)) on a
/// resampling `factor` times finer than the grid.
fn usage_on_finer_resampling(
    path: &JointPath,
    law: &TimeLaw,
    limits: &Limits,
    factor: usize,
) -> (f64, f64) {
    let m = factor * (law.s.len() - 1);
    let dt = law.duration() / m as f64;
    let q: Vec<Vec<f64>> = (0..=m)
        .map(|k| path.joint_state(law.state_at(k as f64 * dt)).q)
        .collect();
    let (mut speed, mut acc) = (0.0f64, 0.0f64);
    for k in 1..m {
        for j in 0..7 {
            let dq = (q[k + 1][j] - q[k - 1][j]) / (2.0 * dt);
            let ddq = (q[k + 1][j] - 2.0 * q[k][j] + q[k - 1][j]) / (dt * dt);
            speed = speed.max(dq.abs() / limits.max_joint_speed[j]);
            acc = acc.max(ddq.abs() / limits.max_joint_acceleration[j]);
        }
    }
    (speed, acc)
}

/// Ours and toppra's duration on Case 3 under `limits`; our limits are checked on a 10×
/// finer resampling; returns the law.
fn compare(limits: &Limits, tag: &str) -> TimeLaw {
    let (s, q) = case3_joint_path();
    let path = JointPath::new(s, q).unwrap();
    // Best of 3 wall times, as for toppra.
    let mut ours_s = f64::INFINITY;
    let mut law = None;
    for _ in 0..3 {
        let start = Instant::now();
        law = Some(parameterize(&path, limits, path.knots()).unwrap());
        ours_s = ours_s.min(start.elapsed().as_secs_f64());
    }
    let law = law.unwrap();
    let (theirs, theirs_s) = toppra_duration(s, q, limits, tag);
    let rel = (law.duration() - theirs) / theirs;
    println!(
        "{tag}: redres {:.4} s in {:.2} ms ({} rounds), toppra {theirs:.4} s in {:.1} ms, relative difference {rel:+.2e}",
        law.duration(),
        ours_s * 1e3,
        law.rounds,
        theirs_s * 1e3
    );
    assert!(
        rel.abs() <= 0.005,
        "{tag}: {} s vs toppra {theirs} s",
        law.duration()
    );
    let (speed, acc) = usage_on_finer_resampling(&path, &law, limits, 10);
    assert!(
        speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6,
        "{tag}: usage {speed} {acc}"
    );
    law
}

#[test]
fn case3_with_joint_5_at_003_rad_per_s_matches_toppra() {
    // Joint 5 at most 0.03 rad/s; the others 1 rad/s and every joint 1 rad/s² (not binding).
    let mut speed = vec![1.0; 7];
    speed[4] = 0.03;
    let limits = Limits::new(speed, vec![1.0; 7]);
    let law = compare(&limits, "joint5");
    // Joint 5's speed binds almost everywhere.
    let j5 = law
        .binding
        .iter()
        .filter(|b| b.limit == Limit::Speed { joint: 5 } && b.usage >= 0.99)
        .count();
    assert!(j5 as f64 >= 0.95 * law.binding.len() as f64, "{j5} stages");
}

#[test]
fn case3_with_every_joint_limited_matches_toppra() {
    // Each joint at about half the largest speed the 100 s plan asks of it, and a low
    // acceleration limit: several different limits bind along the path.
    let limits = Limits::new(
        vec![0.007, 0.009, 0.009, 0.009, 0.08, 0.023, 0.028],
        vec![5e-4, 5e-4, 5e-4, 5e-4, 2e-3, 1e-3, 1e-3],
    );
    let law = compare(&limits, "all");
    let mut kinds: Vec<Limit> = law
        .binding
        .iter()
        .filter(|b| b.usage >= 0.99)
        .map(|b| b.limit)
        .collect();
    kinds.sort_by_key(|l| format!("{l:?}"));
    kinds.dedup();
    println!("binding limits: {kinds:?}");
    assert!(kinds.len() >= 3, "{kinds:?}");
    let active = law.binding.iter().filter(|b| b.usage >= 0.99).count();
    assert!(
        active as f64 >= 0.95 * law.binding.len() as f64,
        "{active} active stages"
    );
}
