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

// ---------------------------------------------------------------------------------------
// `trajectory.timing = "time_optimal"`: the plan's outputs.
// ---------------------------------------------------------------------------------------

use redres::config::RawConfig;
use redres::plan::PlanResult;

const SPEED_LINE: &str = "# max_joint_speed = 0.5 ";
const ACC_LINE: &str = "# max_joint_acceleration = 0.01 ";

/// Case 3's config timed time-optimally under these limits (TOML values), with `extra`
/// replacements (pairs of `from`, `to`).
fn case3_time_optimal(speed: &str, acc: &str, extra: &[(&str, &str)]) -> String {
    let mut text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap()
            .replace(
                "[trajectory]\n",
                "[trajectory]\ntiming = \"time_optimal\"\n",
            );
    if !speed.is_empty() {
        text = text.replace(SPEED_LINE, &format!("max_joint_speed = {speed} #"));
    }
    if !acc.is_empty() {
        text = text.replace(ACC_LINE, &format!("max_joint_acceleration = {acc} #"));
    }
    for (from, to) in extra {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    text
}

fn plan_text(text: &str) -> redres::Result<(redres::config::Plan, PlanResult)> {
    let p = RawConfig::parse(text)?.validate()?;
    let r = plan::run(&p, &|| {})?;
    Ok((p, r))
}

/// The columns of a `trajectory.csv`, by name.
fn columns(csv: &str) -> std::collections::HashMap<String, Vec<f64>> {
    let mut lines = csv.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for line in lines {
        for (c, f) in line.split(',').enumerate() {
            cols[c].push(f.parse().unwrap());
        }
    }
    header.into_iter().zip(cols).collect()
}

/// What the plan's output must show under `v`, `a` (rad/s, rad/s² per joint), checked on
/// the CSV itself: its dq, ddq columns within the limits (1e-6 relative), dq = 0 at both
/// ends, every row's FK on the path (≤ 1e-9 mm, recomputed here), the share of rows where
/// some limit is active within 1 %; then the same path resampled 10× finer (the exact IK
/// at each row), whose central differences of q keep the limits too. Returns the share.
fn check_outputs(
    p: &redres::config::Plan,
    r: &PlanResult,
    v: &[f64; 7],
    a: &[f64; 7],
    tag: &str,
) -> f64 {
    let timed = r.timed.as_ref().expect("a timed run");
    let csv = plan::trajectory_csv(r);
    let c = columns(&csv);
    let n = c["t"].len();
    assert_eq!(n, timed.rows.len());
    let col = |name: String| &c[&name];
    let (mut speed, mut acc) = (0.0f64, 0.0f64);
    let mut active = 0;
    for i in 0..n {
        let mut hit = false;
        for j in 0..7 {
            let us = col(format!("dq{}", j + 1))[i].abs() / v[j];
            let ua = col(format!("ddq{}", j + 1))[i].abs() / a[j];
            speed = speed.max(us);
            acc = acc.max(ua);
            hit |= us >= 0.99 || ua >= 0.99;
        }
        active += usize::from(hit);
    }
    let share = active as f64 / n as f64;
    println!(
        "{tag}: {n} rows over {:.4} s; CSV usage: speed {speed:.9}, acceleration {acc:.9}; a limit active within 1 % on {:.2} % of the rows",
        timed.retimed.duration(),
        100.0 * share
    );
    assert!(
        speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6,
        "{tag}: {speed} {acc}"
    );
    for j in 0..7 {
        let dq = col(format!("dq{}", j + 1));
        assert_eq!((dq[0], dq[n - 1]), (0.0, 0.0), "{tag}: joint {}", j + 1);
    }
    // FK of every row against the path at its s (the path in its own time).
    let fk_max = |cols: &std::collections::HashMap<String, Vec<f64>>| {
        let mut worst = 0.0f64;
        for i in 0..cols["t"].len() {
            let q: [f64; 7] = std::array::from_fn(|j| cols[&format!("q{}", j + 1)][i]);
            let tcp = p.robot.fk(&redres::Joints::try_new(q).unwrap()).tcp;
            let want = p.trajectory.evaluate(cols["s"][i]).unwrap().pose;
            worst = worst.max(tcp.position_error(&want));
        }
        worst
    };
    let fk = fk_max(&c);
    assert!(fk <= 1e-9, "{tag}: FK {fk} mm");
    // 10× finer in time, every row the exact IK: central differences of q.
    let settings = p.time_optimal.clone().unwrap();
    let rate = 10.0 * (n - 1) as f64 / timed.retimed.duration();
    let (_, fine) = plan::retime(p, r, settings, Some(rate)).unwrap();
    let f = columns(&plan::trajectory_csv(&fine));
    let t = &f["t"];
    let m = t.len();
    assert!(m >= 10 * (n - 1), "{m} rows");
    let fk_fine = fk_max(&f);
    assert!(fk_fine <= 1e-9, "{tag}: FK {fk_fine} mm at {rate} Hz");
    let (mut speed, mut acc) = (0.0f64, 0.0f64);
    // Rows 1..m−2: the last step is shorter, its neighbours are skipped.
    for i in 1..m - 2 {
        let dt = t[i + 1] - t[i];
        for j in 0..7 {
            let q = &f[&format!("q{}", j + 1)];
            let d1 = (q[i + 1] - q[i - 1]) / (2.0 * dt);
            let d2 = (q[i + 1] - 2.0 * q[i] + q[i - 1]) / (dt * dt);
            speed = speed.max(d1.abs() / v[j]);
            acc = acc.max(d2.abs() / a[j]);
        }
    }
    println!(
        "{tag}: {m} rows at {rate:.3} Hz, FK at most {fk_fine:.2e} mm; central differences: speed usage {speed:.9}, acceleration usage {acc:.9}"
    );
    assert!(
        speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6,
        "{tag}: {speed} {acc}"
    );
    share
}

/// The toppra duration of the plan's own dense path (its knots and joint spline values).
fn toppra_on_plan(r: &PlanResult, v: &[f64; 7], a: &[f64; 7], tag: &str) -> (f64, f64) {
    let retimed = &r.timed.as_ref().unwrap().retimed;
    let s = retimed.path.knots().to_vec();
    let q: Vec<[f64; 7]> = s
        .iter()
        .map(|&x| {
            let p = retimed.path.evaluate(x).q;
            std::array::from_fn(|j| p[j])
        })
        .collect();
    toppra_duration(&s, &q, &Limits::new(v.to_vec(), a.to_vec()), tag)
}

#[test]
fn the_time_optimal_plan_of_case3_keeps_joint_5_at_003_rad_per_s_and_matches_toppra() {
    let mut v = [1.0; 7];
    v[4] = 0.03;
    let a = [1.0; 7];
    let (p, r) = plan_text(&case3_time_optimal("[1, 1, 1, 1, 0.03, 1, 1]", "1.0", &[])).unwrap();
    let share = check_outputs(&p, &r, &v, &a, "joint5");
    assert!(share >= 0.95, "{share}");
    let retimed = &r.timed.as_ref().unwrap().retimed;
    let (theirs, seconds) = toppra_on_plan(&r, &v, &a, "plan-joint5");
    let ours = retimed.duration();
    let rel = (ours - theirs) / theirs;
    println!(
        "plan joint5: redres {ours:.4} s (grid {} points, retimed in {:.1} ms), toppra {theirs:.4} s in {:.1} ms on the same path and grid, relative difference {rel:+.2e}; uniform slow-down {:.4} s",
        retimed.law.s.len(),
        r.timed.as_ref().unwrap().seconds * 1e3,
        seconds * 1e3,
        retimed.uniform_duration()
    );
    assert!(rel.abs() <= 0.005, "{ours} vs {theirs}");
    // The summary: the duration beside the uniform one, and where joint 5's speed binds.
    let summary = plan::summary(&p, &r);
    let to = &summary["time_optimal"];
    assert_eq!(to["duration"].as_f64(), Some(ours));
    assert!(
        to["uniform_duration"].as_f64().unwrap() > 2.0 * ours,
        "{to}"
    );
    assert!(to["active_fraction"].as_f64().unwrap() >= 0.99, "{to}");
    let j5 = to["binding_time"]["joint 5 speed"].as_f64().unwrap();
    assert!(j5 >= 0.95 * ours, "{j5}");
    assert_eq!(summary["trajectory"]["timing"], "time_optimal");
    // The ROS joint trajectory: the same rows.
    let jt = plan::joint_trajectory(&r).unwrap();
    assert_eq!(jt.points.len(), r.timed.as_ref().unwrap().rows.len());
    assert_eq!(jt.points[0].velocities, vec![0.0; 7]);
}

#[test]
fn the_time_optimal_plan_of_case3_with_every_joint_limited_matches_toppra() {
    let v = [0.007, 0.009, 0.009, 0.009, 0.08, 0.023, 0.028];
    let a = [5e-4, 5e-4, 5e-4, 5e-4, 2e-3, 1e-3, 1e-3];
    let text = case3_time_optimal(
        "[0.007, 0.009, 0.009, 0.009, 0.08, 0.023, 0.028]",
        "[5e-4, 5e-4, 5e-4, 5e-4, 2e-3, 1e-3, 1e-3]",
        &[],
    );
    let (p, r) = plan_text(&text).unwrap();
    let share = check_outputs(&p, &r, &v, &a, "all");
    assert!(share >= 0.95, "{share}");
    let ours = r.timed.as_ref().unwrap().retimed.duration();
    let (theirs, seconds) = toppra_on_plan(&r, &v, &a, "plan-all");
    let rel = (ours - theirs) / theirs;
    println!(
        "plan all: redres {ours:.4} s, toppra {theirs:.4} s in {:.1} ms, relative difference {rel:+.2e}",
        seconds * 1e3
    );
    assert!(rel.abs() <= 0.005, "{ours} vs {theirs}");
}

#[test]
fn a_random_smooth_joint_path_matches_toppra() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2301);
    let waves: Vec<[(f64, f64, f64); 3]> = (0..7)
        .map(|_| {
            [(); 3].map(|_| {
                (
                    rng.gen_range(0.1..0.6),
                    rng.gen_range(0.2..2.0),
                    rng.gen_range(0.0..std::f64::consts::TAU),
                )
            })
        })
        .collect();
    let s: Vec<f64> = (0..600).map(|k| k as f64 * 10.0 / 599.0).collect();
    let q: Vec<[f64; 7]> = s
        .iter()
        .map(|&s| {
            std::array::from_fn(|j| waves[j].iter().map(|(a, f, p)| a * (f * s + p).sin()).sum())
        })
        .collect();
    let limits = Limits::new(
        (0..7).map(|_| rng.gen_range(0.3..1.5)).collect(),
        (0..7).map(|_| rng.gen_range(0.5..3.0)).collect(),
    );
    let path = JointPath::new(&s, &q).unwrap();
    let start = Instant::now();
    let law = parameterize(&path, &limits, path.knots()).unwrap();
    let ours_s = start.elapsed().as_secs_f64();
    let (theirs, theirs_s) = toppra_duration(&s, &q, &limits, "random");
    let rel = (law.duration() - theirs) / theirs;
    println!(
        "random path: redres {:.4} s in {:.2} ms ({} rounds), toppra {theirs:.4} s in {:.1} ms, relative difference {rel:+.2e}",
        law.duration(),
        ours_s * 1e3,
        law.rounds,
        theirs_s * 1e3
    );
    assert!(rel.abs() <= 0.005, "{} vs {theirs}", law.duration());
    let (speed, acc) = usage_on_finer_resampling(&path, &law, &limits, 10);
    assert!(speed <= 1.0 + 1e-6 && acc <= 1.0 + 1e-6, "{speed} {acc}");
}

#[test]
fn a_time_optimal_plan_is_the_same_bytes_at_1_and_2_threads() {
    let text = case3_time_optimal(
        "[1, 1, 1, 1, 0.03, 1, 1]",
        "1.0",
        &[("animation = false", "animation = false\nrate_hz = 20.0")],
    );
    let dir = std::env::temp_dir().join(format!("redres-to-threads-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("case3_to.toml");
    std::fs::write(&cfg, text).unwrap();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.join(format!("out{threads}"));
        let out = Command::new(env!("CARGO_BIN_EXE_redres"))
            .args([
                "plan",
                cfg.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(stdout.contains("time-optimal timing: "), "{stdout}");
        let files: Vec<Vec<u8>> = [
            "trajectory.csv",
            "joint_trajectory.json",
            "summary.json",
            "case3_mvc.png",
            "case3_mvc.svg",
        ]
        .iter()
        .map(|f| std::fs::read(out_dir.join(f)).unwrap())
        .collect();
        outs.push(files);
    }
    assert!(outs[0][0].len() > 10_000);
    for (k, name) in [
        "trajectory.csv",
        "joint_trajectory.json",
        "summary.json",
        "case3_mvc.png",
        "case3_mvc.svg",
    ]
    .iter()
    .enumerate()
    {
        assert!(
            outs[0][k] == outs[1][k],
            "{name} differs between 1 and 2 threads"
        );
    }
    let summary: serde_json::Value = serde_json::from_slice(&outs[0][2]).unwrap();
    assert_eq!(summary["time_optimal"]["rate_hz"], 20.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The one-line error of a config, validated (and planned when it validates).
fn config_error(text: &str) -> String {
    match plan_text(text) {
        Ok(_) => panic!("planned"),
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains('\n'), "{msg}");
            msg
        }
    }
}

#[test]
fn bad_time_optimal_input_is_a_one_line_error_naming_the_key() {
    // Both joint limits are required.
    let e = config_error(&case3_time_optimal("0.5", "", &[]));
    assert!(
        e.contains("constraints.max_joint_acceleration") && e.contains("missing"),
        "{e}"
    );
    assert!(e.contains("line 10"), "{e}"); // the line of `timing`
    let e = config_error(&case3_time_optimal("", "0.5", &[]));
    assert!(
        e.contains("constraints.max_joint_speed") && e.contains("missing"),
        "{e}"
    );
    // Zero or negative limits.
    let e = config_error(&case3_time_optimal("0", "0.5", &[]));
    assert!(
        e.contains("constraints.max_joint_speed = 0") && e.contains("> 0"),
        "{e}"
    );
    let e = config_error(&case3_time_optimal("[1, 1, 1, 1, -0.03, 1, 1]", "0.5", &[]));
    assert!(e.contains("constraints.max_joint_speed[4] = -0.03"), "{e}");
    let e = config_error(&case3_time_optimal("1", "[1, 1, 0, 1, 1, 1, 1]", &[]));
    assert!(
        e.contains("constraints.max_joint_acceleration[2] = 0"),
        "{e}"
    );
    let tcp = |key: &str, v: &str| {
        case3_time_optimal(
            "1",
            "1",
            &[(
                "hold_theta2 = \"weighted\"",
                &format!("hold_theta2 = \"weighted\"\n{key} = {v}"),
            )],
        )
    };
    let e = config_error(&tcp("max_tcp_speed", "-1.0"));
    assert!(e.contains("constraints.max_tcp_speed = -1"), "{e}");
    let e = config_error(&tcp("max_tcp_angular_speed", "0.0"));
    assert!(e.contains("constraints.max_tcp_angular_speed = 0"), "{e}");
    // Path speeds at the ends: ≥ 0; one the TCP limit cannot allow from the first sample.
    let speeds = |key: &str, v: &str, more: &str| {
        case3_time_optimal(
            "1",
            "1",
            &[
                (
                    "timing = \"time_optimal\"",
                    &format!("timing = \"time_optimal\"\n{key} = {v}"),
                ),
                (
                    "hold_theta2 = \"weighted\"",
                    &format!("hold_theta2 = \"weighted\"\n{more}"),
                ),
            ],
        )
    };
    let e = config_error(&speeds("start_path_speed", "-0.5", ""));
    assert!(e.contains("trajectory.start_path_speed = -0.5"), "{e}");
    let e = config_error(&speeds("start_path_speed", "1.0", "max_tcp_speed = 1e-3"));
    assert!(
        e.contains("trajectory.start_path_speed")
            && e.contains("over constraints.max_tcp_speed = 0.001 mm/s"),
        "{e}"
    );
    let e = config_error(&speeds("end_path_speed", "1000.0", ""));
    assert!(
        e.contains("trajectory.end_path_speed") && e.contains("constraints.max_joint_speed"),
        "{e}"
    );
    // output.rate_hz: > 0.
    let e = config_error(&case3_time_optimal(
        "1",
        "1",
        &[("animation = false", "animation = false\nrate_hz = 0")],
    ));
    assert!(e.contains("output.rate_hz = 0"), "{e}");
    // The keys only this timing reads, with another timing.
    let plain =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap();
    for (from, to, key) in [
        (
            "animation = false",
            "animation = false\nrate_hz = 100",
            "output.rate_hz",
        ),
        (
            "hold_theta2 = \"weighted\"",
            "hold_theta2 = \"weighted\"\nmax_tcp_speed = 5",
            "constraints.max_tcp_speed",
        ),
        (
            "duration = 100.0",
            "duration = 100.0\nstart_path_speed = 0.5",
            "trajectory.start_path_speed",
        ),
    ] {
        let e = config_error(&plain.replace(from, to));
        assert!(e.contains(key) && e.contains("time_optimal"), "{e}");
    }
    // A grid too coarse for the path's curvature says what to raise: Case 3 at 6 samples,
    // where the joint spline stays 3.6e-10 rad from the exact IK even at 256 pieces per
    // sample interval (it is within 1e-12 rad from about 31 samples).
    let e = config_error(&case3_time_optimal(
        "1",
        "1",
        &[("samples = 1000 ", "samples = 6 ")],
    ));
    assert!(
        e.starts_with("config trajectory.samples: ")
            && e.contains("cut into 256 pieces")
            && e.contains("raise the sample count"),
        "{e}"
    );
    // The stage check's own error, after its refinement rounds, says so too.
    let e = redres::config::field_error_to_key(redres::Error::Timing(
        redres::time_optimal::TimingError::GridTooCoarse {
            limit: Limit::Acceleration { joint: 3 },
            s: 4.5,
            usage: 1.001,
            rounds: 10,
        },
    ))
    .to_string();
    assert!(
        e.contains("trajectory.samples") && e.contains("raise"),
        "{e}"
    );
}

#[test]
fn tcp_limits_slow_the_path_and_hold() {
    // The TCP at most 0.05 mm/s and 0.004 rad/s (Case 3 in its own 100 s moves it faster).
    let text = case3_time_optimal(
        "1",
        "1",
        &[(
            "hold_theta2 = \"weighted\"",
            "hold_theta2 = \"weighted\"\nmax_tcp_speed = 0.05\nmax_tcp_angular_speed = 0.004",
        )],
    );
    let (p, r) = plan_text(&text).unwrap();
    let timed = r.timed.as_ref().unwrap();
    let (mut lin, mut ang) = (0.0f64, 0.0f64);
    let tr = p.trajectory.clone();
    for row in timed
        .retimed
        .resample(5000.0 / timed.retimed.duration())
        .unwrap()
    {
        let x = tr.evaluate(row.state.s).unwrap();
        let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        lin = lin.max(n(x.linear_velocity) * row.state.sdot / 0.05);
        ang = ang.max(n(x.angular_velocity) * row.state.sdot / 0.004);
    }
    let summary = plan::summary(&p, &r);
    let bt = &summary["time_optimal"]["binding_time"];
    println!(
        "TCP limits: {:.3} s, usage linear {lin:.9}, angular {ang:.9}; binding {bt}",
        timed.retimed.duration()
    );
    assert!(lin <= 1.0 + 1e-6 && ang <= 1.0 + 1e-6, "{lin} {ang}");
    assert!(lin >= 0.999 && ang >= 0.999, "{lin} {ang}");
    assert!(
        bt["tcp speed"].as_f64().unwrap() > 0.0 && bt["tcp angular speed"].as_f64().unwrap() > 0.0,
        "{bt}"
    );
}

#[test]
fn a_calibrated_robot_is_retimed_exactly_on_its_true_chain() {
    use redres::time_optimal::RetimeSettings;
    let mut p =
        redres::config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap();
    // Every joint origin moved by up to 0.2 mm and 0.001 rad (fixed numbers).
    let c: [[f64; 6]; 7] = std::array::from_fn(|j| {
        let x = j as f64 + 1.0;
        [
            0.2 * x.sin(),
            0.2 * (2.0 * x).cos(),
            -0.1 * (3.0 * x).sin(),
            0.001 * (0.5 * x).cos(),
            -0.001 * (1.5 * x).sin(),
            0.0007 * x.cos(),
        ]
    });
    p.robot = p.robot.with_corrections(&c).unwrap();
    assert!(p.robot.is_calibrated());
    p.trajectory = p
        .trajectory
        .clone()
        .with_timing(redres::trajectory::Timing::TimeOptimal);
    let mut v = [1.0; 7];
    v[4] = 0.03;
    p.time_optimal = Some(RetimeSettings::new(v, [1.0; 7]));
    p.output.rate_hz = Some(20.0);
    let r = plan::run(&p, &|| {}).unwrap();
    let timed = r.timed.as_ref().unwrap();
    let chain = p.robot.chain().unwrap();
    let mut worst = (0.0f64, 0.0f64);
    for row in &timed.rows {
        let tcp = chain.fk(&row.joints);
        let want = p.trajectory.evaluate(row.state.s).unwrap().pose;
        worst.0 = worst.0.max(tcp.position_error(&want));
        worst.1 = worst.1.max(tcp.rotation_error(&want));
        for j in 0..7 {
            assert!(row.dq[j].abs() <= v[j] * (1.0 + 1e-6), "{row:?}");
        }
    }
    println!(
        "calibrated Case 3: {:.4} s, {} rows at 20 Hz, FK on the true chain ≤ {:.2e} mm, {:.2e} rad",
        timed.retimed.duration(),
        timed.rows.len(),
        worst.0,
        worst.1
    );
    assert!(worst.0 <= 1e-9 && worst.1 <= 1e-9, "{worst:?}");
}
