//! Trajectories, config, the resolver on the paper's cases, weights, determinism, bad input.

use crate::util::number_after;
use redres::config::{self, RawConfig};
use redres::resolver::{self, HoldTheta2, ResolveError};
use redres::trajectory::{PathKind, Trajectory, TrajectoryError, Waypoint};
use redres::{plan, Error};
use std::path::{Path, PathBuf};

fn load(name: &str) -> config::Plan {
    config::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .join(name)
            .as_path(),
    )
    .unwrap()
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("redres-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn spline_interpolates_knots_with_consistent_derivative() {
    let w = |t, x: f64| Waypoint {
        t,
        pose: [x, 10.0 + x * 0.1, 10.0, 0.1 * x, 0.0, 0.0],
    };
    let tr = Trajectory::new(
        PathKind::CubicSpline,
        &[w(0.0, 30.0), w(1.0, 35.0), w(3.0, 31.0), w(4.0, 33.0)],
    )
    .unwrap();
    let x = |t: f64| tr.evaluate(t).unwrap().pose.position().x;
    let vx = |t: f64| tr.evaluate(t).unwrap().linear_velocity[0];
    for (t, want) in [(0.0, 30.0), (1.0, 35.0), (3.0, 31.0), (4.0, 33.0)] {
        assert!((x(t) - want).abs() < 1e-12);
    }
    for i in 1..80 {
        let t = i as f64 * 0.05;
        let h = 1e-6;
        let fd = (x(t + h) - x(t - h)) / (2.0 * h);
        assert!((fd - vx(t)).abs() < 1e-6, "t = {t}");
    }
    // Natural: zero second derivative at the ends.
    let h = 1e-4;
    let d2 = (x(2.0 * h) - 2.0 * x(h) + x(0.0)) / (h * h);
    assert!(d2.abs() < 1e-2, "{d2}");
    let lin = Trajectory::new(PathKind::Linear, &[w(0.0, 30.0), w(2.0, 40.0)]).unwrap();
    let mid = lin.evaluate(0.5).unwrap();
    assert!(
        (mid.pose.position().x - 32.5).abs() < 1e-12
            && (mid.linear_velocity[0] - 5.0).abs() < 1e-12
    );
    let s = lin.sample(5).unwrap();
    assert_eq!(s.len(), 5);
    assert_eq!(s[4].t, 2.0);
}

#[test]
fn trajectory_rejects_bad_waypoints() {
    let w = |t| Waypoint {
        t,
        pose: [30.0, 10.0, 10.0, 0.0, 0.0, 0.0],
    };
    assert!(matches!(
        Trajectory::new(PathKind::Linear, &[w(0.0)]),
        Err(TrajectoryError::TooFewWaypoints { got: 1 })
    ));
    assert!(matches!(
        Trajectory::new(PathKind::Linear, &[w(0.0), w(0.0)]),
        Err(TrajectoryError::NotIncreasing { index: 1, .. })
    ));
    let mut bad = w(1.0);
    bad.pose[2] = f64::NAN;
    assert!(matches!(
        Trajectory::new(PathKind::Linear, &[w(0.0), bad]),
        Err(TrajectoryError::Waypoint { index: 1, .. })
    ));
    let tr = Trajectory::new(PathKind::Linear, &[w(0.0), w(1.0)]).unwrap();
    assert!(tr.sample(1).is_err());
}

#[test]
fn case1_holds_theta2_and_tracks_exactly() {
    let p = load("case1.toml");
    assert_eq!(p.settings.hold_theta2, HoldTheta2::Exact);
    let r = plan::run(&p, &|| {}).unwrap().resolution;
    let v = r.verification;
    assert!(v.theta2_range <= 1e-6, "θ2 moves by {}", v.theta2_range);
    assert!(
        v.max_pos_err <= 1e-9 && v.max_rot_err <= 1e-9,
        "{} {}",
        v.max_pos_err,
        v.max_rot_err
    );
    assert!(
        v.min_singular_distance >= p.settings.singular_margin,
        "{}",
        v.min_singular_distance
    );
    // X_ef (R = I) has condition-2 singular φ: the path ends clear of them.
    let last = r.grid().unwrap().singular().last().unwrap();
    assert!(
        last.for_branch(r.branch).count() > 0,
        "no singular φ predicted at X_ef"
    );
    println!(
        "case1: θ2 range {:e}, min σ_min {}, min singular distance {}",
        v.theta2_range, v.min_sigma_min, v.min_singular_distance
    );
}

#[test]
fn case3_passes_both_singular_poses_smoothly() {
    let p = load("case3.toml");
    let run = plan::run(&p, &|| {}).unwrap();
    let r = &run.resolution;
    let v = r.verification;
    // X_e1 and X_e2 are samples of the path, and each has predicted singular φ there.
    for (idx, t) in [(333usize, 100.0 / 3.0), (666, 200.0 / 3.0)] {
        assert!(
            (run.samples[idx].t - t).abs() < 1e-9,
            "sample {idx} at {}",
            run.samples[idx].t
        );
        assert!(
            r.grid().unwrap().singular()[idx]
                .for_branch(r.branch)
                .count()
                > 0,
            "nothing predicted at sample {idx}"
        );
        assert!(r.samples[idx].singular_distance >= p.settings.singular_margin);
    }
    assert!(v.min_sigma_min > 0.1, "min σ_min {}", v.min_sigma_min);
    assert!(v.max_dphi < 0.01, "largest φ step {}", v.max_dphi);
    assert!(
        v.omega_mean > 5e3 && v.omega_mean < 1e5,
        "mean ω {}",
        v.omega_mean
    );
    assert!(
        v.omega_fraction_of_max >= 0.9,
        "Σω is {} of the per-sample maximum",
        v.omega_fraction_of_max
    );
    assert!(v.max_pos_err <= 1e-9 && v.max_rot_err <= 1e-9);
    println!(
        "case3: min σ_min {:.4}, max |Δφ| {:.2e}, mean ω {:.0}, Σω/Σmax {:.3}",
        v.min_sigma_min, v.max_dphi, v.omega_mean, v.omega_fraction_of_max
    );
}

fn case3_small() -> config::Plan {
    let mut p = load("case3.toml");
    p.samples = 301;
    p.settings = p.settings.modified(|s| s.grid = 720).unwrap();
    p
}

#[test]
fn raising_theta2_hold_weight_lowers_theta2_travel() {
    let mut p = case3_small();
    let base = plan::run(&p, &|| {}).unwrap().resolution;
    p.settings = p
        .settings
        .modified(|s| s.weights.theta2_hold = 0.05)
        .unwrap();
    let held = plan::run(&p, &|| {}).unwrap().resolution;
    assert!(
        held.costs.theta2_hold < base.costs.theta2_hold,
        "θ2 travel {} → {}",
        base.costs.theta2_hold,
        held.costs.theta2_hold
    );
}

#[test]
fn raising_smoothness_lowers_second_differences() {
    let mut p = case3_small();
    p.settings = p
        .settings
        .modified(|s| s.weights.smoothness = 1e-9)
        .unwrap();
    let rough = plan::run(&p, &|| {}).unwrap().resolution;
    p.settings = p
        .settings
        .modified(|s| s.weights.smoothness = 1e-4)
        .unwrap();
    let smooth = plan::run(&p, &|| {}).unwrap().resolution;
    assert!(
        smooth.verification.max_d2phi < rough.verification.max_d2phi,
        "max |Δ²φ| {} → {}",
        rough.verification.max_d2phi,
        smooth.verification.max_d2phi
    );
}

#[test]
fn same_config_same_bytes_whatever_the_thread_count() {
    for case in ["case1", "case3"] {
        let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/{case}.toml"));
        let mut outs = Vec::new();
        for threads in ["1", "2"] {
            let dir = tmpdir(&format!("{case}-threads{threads}"));
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_redres"))
                .args([
                    "plan",
                    cfg.to_str().unwrap(),
                    "--no-figures",
                    "--out",
                    dir.to_str().unwrap(),
                ])
                .env("RAYON_NUM_THREADS", threads)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            outs.push((
                std::fs::read(dir.join("trajectory.csv")).unwrap(),
                std::fs::read(dir.join("summary.json")).unwrap(),
            ));
            let _ = std::fs::remove_dir_all(&dir);
        }
        assert!(outs[0].0.len() > 1000);
        assert!(
            outs[0].0 == outs[1].0,
            "{case}: trajectory.csv differs between 1 and 2 threads"
        );
        assert!(
            outs[0].1 == outs[1].1,
            "{case}: summary.json differs between 1 and 2 threads"
        );
    }
}

pub const GOOD_CONFIG: &str = r#"
[trajectory]
kind = "linear"
waypoints = [[30.0, 30.0, 30.0, 0.6, 0.4, 1.2], [40.0, 10.0, 10.0, 0.0, 0.0, 0.0]]
duration = 10.0
samples = 21

[candidates]
count = 360
singular_margin = 0.05
min_manipulability = 100.0
branch = [1, 1, 1]

[weights]
manipulability = 1.0
travel = 1.0
joint_weights = [1, 1, 1, 1, 1, 1, 1]
theta2_hold = 0.0
smoothness = 0.0
"#;

#[test]
fn config_errors_name_the_key_and_line() {
    // GOOD_CONFIG with `from` replaced by `to`: the parse error, or else the validation error.
    let error_of = |from: &str, to: &str| -> String {
        match RawConfig::parse(&GOOD_CONFIG.replace(from, to)) {
            Err(e) => e.to_string(),
            Ok(raw) => raw.validate().unwrap_err().to_string(),
        }
    };
    assert!(RawConfig::parse(GOOD_CONFIG).unwrap().validate().is_ok());
    let e = error_of("count = 360", "count = 360\ncolour = 3");
    assert!(
        e.contains("line 10") && e.contains("unknown field `colour`"),
        "{e}"
    );
    let e = error_of("samples = 21", "samples = \"many\"");
    assert!(e.contains("line 6"), "{e}");
    let e = error_of("kind = \"linear\"\n", "");
    assert!(e.contains("line 2: trajectory.kind: missing"), "{e}");
    let e = error_of("travel = 1.0", "travel = -1.0");
    assert!(e.contains("weights.travel"), "{e}");
    let e = error_of("count = 360", "count = 0");
    assert!(e.contains("candidates.count"), "{e}");
    let e = error_of("duration = 10.0", "duration = 0.0");
    assert!(e.contains("trajectory.duration"), "{e}");
    let e = error_of("duration = 10.0", "times = [0.0, 0.0]");
    assert!(e.contains("trajectory.times[1]"), "{e}");
    let zero = GOOD_CONFIG
        .replace("manipulability = 1.0", "manipulability = 0.0")
        .replace("travel = 1.0", "travel = 0.0");
    let e = RawConfig::parse(&zero)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("all weights are zero"), "{e}");
    let e = error_of("branch = [1, 1, 1]", "branch = [1, 2, 1]");
    assert!(e.contains("candidates.branch"), "{e}");
}

#[test]
fn resolver_rejects_too_few_samples() {
    let p = load("case1.toml");
    let samples = p.trajectory.sample(2).unwrap();
    assert!(
        resolver::resolve_model(&p.robot.model_arm(), &samples[..1], &p.settings, &|| {}).is_err()
    );
}

#[test]
fn joint_speed_limit_is_met_or_reported() {
    // Unlimited, the fastest joint of this short Case 3 moves at ~0.165 rad/s (θ5).
    let mut p = case3_small();
    let free = plan::run(&p, &|| {}).unwrap().resolution;
    let speed = |r: &resolver::Resolution| {
        r.samples
            .windows(2)
            .flat_map(|w| {
                (0..7).map(move |j| {
                    redres::wrap_to_pi(w[1].joints[j] - w[0].joints[j]).abs() / (w[1].t - w[0].t)
                })
            })
            .fold(0.0f64, f64::max)
    };
    let v_free = speed(&free);
    assert!(v_free > 0.15, "{v_free}");
    p.settings = p
        .settings
        .modified(|s| s.qp.max_joint_speed = Some([0.145; 7]))
        .unwrap();
    let limited = plan::run(&p, &|| {}).unwrap().resolution;
    assert!(
        speed(&limited) <= 0.145 * (1.0 + 1e-6),
        "limited speed {}",
        speed(&limited)
    );
    p.settings = p
        .settings
        .modified(|s| s.qp.max_joint_speed = Some([0.01; 7]))
        .unwrap();
    let e = plan::run(&p, &|| {}).unwrap_err();
    assert!(
        matches!(&e, Error::Config { key, reason, .. }
            if key == "constraints.max_joint_speed" && reason.contains("over its limit 0.01 rad/s")),
        "{e}"
    );
}

#[test]
fn automatic_branch_is_no_worse_than_a_fixed_one() {
    let mut p = case3_small();
    let fixed = plan::run(&p, &|| {}).unwrap().resolution;
    p.settings = p
        .settings
        .modified(|s| s.branch = resolver::BranchChoice::Auto)
        .unwrap();
    let auto = plan::run(&p, &|| {}).unwrap().resolution;
    // Auto refines both elbow sides and keeps the lower final cost.
    assert!(
        auto.costs.total <= fixed.costs.total + 1e-9,
        "{} vs {}",
        auto.costs.total,
        fixed.costs.total
    );
    println!(
        "auto picked {} (total {}), fixed (+,+,+) total {}",
        auto.branch, auto.costs.total, fixed.costs.total
    );
}

#[test]
fn joint_limits_are_respected() {
    let mut p = case3_small();
    let free = plan::run(&p, &|| {}).unwrap().resolution;
    let range = |r: &resolver::Resolution, j: usize| {
        r.samples
            .iter()
            .map(|s| s.joints[j])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let (lo, hi) = range(&free, 5);
    // Tighten θ6's upper limit below what the free plan uses.
    let cap = hi - 0.2 * (hi - lo);
    let mut limits = [redres::JointLimit::FREE; 7];
    limits[5] = redres::JointLimit::new(6, 0.0, cap).unwrap();
    p.robot = p
        .robot
        .clone()
        .with_limits(limits.map(|l| (!l.is_free()).then_some(l)));
    let run = plan::run(&p, &|| {}).unwrap();
    let (lo2, hi2) = range(&run.resolution, 5);
    assert!(
        hi2 <= cap + 1e-9 && lo2 >= 0.0,
        "θ6 in [{lo2}, {hi2}], limit [0, {cap}]"
    );
    println!("θ6 capped at {cap:.3} (free plan reached {hi:.3}); limited plan reaches {hi2:.3}");
    // A limit no φ can meet at some sample is an error naming it.
    limits[5] = redres::JointLimit::new(6, 0.0, 0.1).unwrap();
    p.robot = p
        .robot
        .clone()
        .with_limits(limits.map(|l| (!l.is_free()).then_some(l)));
    let e = plan::run(&p, &|| {}).unwrap_err();
    assert!(
        matches!(&e, Error::Resolve(r) if matches!(**r, ResolveError::NoAdmissiblePhi { .. }))
            && e.to_string().contains("joint limits"),
        "{e}"
    );
}

#[test]
fn time_step_sets_the_sample_count() {
    let p = RawConfig::parse(&GOOD_CONFIG.replace("samples = 21", "time_step = 0.5"))
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(p.samples, 21); // 10 s / 0.5 s = 20 steps
    let p = RawConfig::parse(&GOOD_CONFIG.replace("samples = 21", "time_step = 0.3"))
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(p.samples, 35); // ⌈33.3⌉ = 34 steps of 0.294 s
    let both = GOOD_CONFIG.replace("samples = 21", "samples = 21\ntime_step = 0.5");
    assert!(RawConfig::parse(&both)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string()
        .contains("not both"));
    let e = RawConfig::parse(&GOOD_CONFIG.replace("samples = 21", "time_step = -1.0"))
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("trajectory.time_step"), "{e}");
}

#[test]
fn admissible_intervals_match_the_cells_and_exclude_singular_phi() {
    let p = load("case3.toml");
    let run = plan::run(&p, &|| {}).unwrap();
    let g = run.resolution.grid().unwrap();
    for i in [0usize, 333, 666, 999] {
        let iv = g.admissible_intervals(i);
        let count: usize = (0..g.cols()).filter(|&k| g.admissible(i, k)).count();
        let dphi = 2.0 * std::f64::consts::PI / g.cols() as f64;
        let covered: usize = iv
            .iter()
            .map(|[a, b]| ((b - a) / dphi).round() as usize + 1)
            .sum();
        assert_eq!(covered, count, "sample {i}");
        // No predicted singular φ lies inside an interval (margin 0.05 rad).
        for s in g.singular()[i].for_branch(g.branch()) {
            assert!(
                iv.iter().all(|[a, b]| s.phi < a - 0.04 || s.phi > b + 0.04),
                "singular φ {} inside {iv:?}",
                s.phi
            );
        }
    }
    // X_e2 (sample 666) is singular at φ = 0 and π: its admissible set has two pieces.
    assert!(g.admissible_intervals(666).len() >= 2);
}

#[test]
fn branch_and_time_keys_say_what_they_expect() {
    for bad in ["[1, 1]", "[1, 0, 1]", "\"sometimes\"", "3", "[1.0, 1, 1]"] {
        let e = RawConfig::parse(
            &GOOD_CONFIG.replace("branch = [1, 1, 1]", &format!("branch = {bad}")),
        )
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("candidates.branch") && e.contains("expected \"auto\" or [g1, g2, g3]"),
            "{bad}: {e}"
        );
    }
    let auto = RawConfig::parse(&GOOD_CONFIG.replace("branch = [1, 1, 1]", "branch = \"auto\""))
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(auto.settings.branch, resolver::BranchChoice::Auto);
    let both = GOOD_CONFIG.replace("duration = 10.0", "duration = 10.0\ntimes = [0.0, 10.0]");
    assert!(RawConfig::parse(&both)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string()
        .contains("not both"));
}

/// Case 3 with `constraints.max_joint_speed` set by `limit` and `duration` s.
fn case3_text(limit: &str, duration: f64) -> String {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"),
    )
    .unwrap();
    text.replace(
        "# max_joint_speed = 0.5",
        &format!("max_joint_speed = {limit}"),
    )
    .replace("duration = 100.0", &format!("duration = {duration}"))
}

fn joint5_speed(res: &redres::resolver::Resolution) -> f64 {
    res.samples
        .windows(2)
        .map(|w| redres::wrap_to_pi(w[1].joints[4] - w[0].joints[4]).abs() / (w[1].t - w[0].t))
        .fold(0.0f64, f64::max)
}

#[test]
fn a_speed_limit_on_joint_5_plans_within_it_or_names_the_joint_the_speed_and_a_duration() {
    let plan_with = |v5: f64, duration: f64| {
        let limit = format!("[inf, inf, inf, inf, {v5}, inf, inf]");
        let p = RawConfig::parse(&case3_text(&limit, duration))
            .unwrap()
            .validate()
            .unwrap();
        assert_eq!(p.settings.qp.max_joint_speed.unwrap()[4], v5);
        assert!(p.settings.qp.max_joint_speed.unwrap()[3].is_infinite());
        plan::run(&p, &|| {}).map(|r| r.resolution)
    };
    // 0.12 rad/s (the issue's case): Case 3 plans, and the output keeps the limit.
    let res = match plan_with(0.12, 100.0) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let v = joint5_speed(&res);
    println!("0.12 rad/s on joint 5: plans, joint 5 at most {v} rad/s");
    assert!(v <= 0.12 * (1.0 + 1e-6), "{v}");
    // A limit the path cannot keep in 100 s: the error names joint 5, the speed needed and
    // a duration; that duration then plans within the limit.
    let msg = match plan_with(0.03, 100.0) {
        Ok(r) => panic!("planned at {} rad/s", joint5_speed(&r)),
        Err(e) => e.to_string(),
    };
    println!("{msg}");
    let reason = msg.split("constraints.max_joint_speed: ").nth(1).unwrap();
    assert!(reason.starts_with("joint 5 needs "), "{msg}");
    let needed = number_after(reason, "joint 5 needs ");
    let duration = number_after(reason, "over a duration of at least ");
    assert!(needed > 0.03 && duration > 100.0, "{msg}");
    // Beside it, the time-optimal timing of the same path: slowed only where joint 5's
    // speed binds, far shorter (toppra: 231.1 s, issue 23).
    let fastest = number_after(reason, "it takes ");
    assert!(fastest > 100.0 && fastest < 0.5 * duration, "{msg}");
    let res = match plan_with(0.03, duration + 1e-3) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let v = joint5_speed(&res);
    println!("over {duration} s: joint 5 at most {v} rad/s");
    assert!(v <= 0.03 * (1.0 + 1e-6), "{v}");
}

#[test]
fn max_joint_speed_takes_a_number_or_seven_and_a_wrong_type_names_the_key() {
    let with = |v: &str| RawConfig::parse(&case3_text(v, 100.0)).and_then(RawConfig::validate);
    assert_eq!(
        with("0.5").unwrap().settings.qp.max_joint_speed,
        Some([0.5; 7])
    );
    assert_eq!(
        with("[1, 2, 3, 4, 5, 6, 7]")
            .unwrap()
            .settings
            .qp
            .max_joint_speed,
        Some([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    );
    for bad in ["[1, 2]", "\"fast\"", "[1, 2, 3, 4, 5, 6, \"x\"]"] {
        let e = with(bad).unwrap_err().to_string();
        assert!(
            e.contains("constraints.max_joint_speed") && e.contains("7 numbers"),
            "{bad}: {e}"
        );
    }
    let e = with("[1, 2, 3, 4, -5, 6, 7]").unwrap_err().to_string();
    assert!(e.contains("constraints.max_joint_speed[4] = -5"), "{e}");
}
