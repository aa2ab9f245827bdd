//! The velocity-level baseline: it runs on Case 3, reports its drift, the feedback holds
//! the drift down, and the position method stays exact on the same path.

use crate::cli::{assert_one_line_error, redres};
use redres::config::{self, RawConfig};
use redres::resolver::velocity::sample_twist;
use redres::resolver::{Integrator, Method, VelocitySettings};
use redres::trajectory::so3::rpy_angular_velocity as angular_velocity;
use redres::{plan, Pose};
use std::path::{Path, PathBuf};

fn case3_short(samples: usize) -> config::Plan {
    let mut p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    p.samples = samples;
    p.settings = p.settings.modified(|s| s.grid = 360).unwrap();
    p
}

fn velocity(p: &config::Plan, v: VelocitySettings) -> plan::PlanResult {
    let mut q = p.clone();
    q.settings = q
        .settings
        .modified(|s| s.method = Method::Velocity)
        .unwrap();
    q.settings = q.settings.modified(|s| s.velocity = v).unwrap();
    plan::run(&q, &|| {}).unwrap()
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("velocity-{tag}"));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn velocity_baseline_drifts_and_reports_it_while_position_stays_exact() {
    let p = case3_short(301);
    let pos = plan::run(&p, &|| {}).unwrap();
    let pv = pos.resolution.verification;
    assert!(pv.max_pos_err <= 1e-9 && pv.max_rot_err <= 1e-9);
    // Same start as the position method.
    let start = VelocitySettings {
        start_phi: Some(pos.resolution.samples[0].phi),
        ..VelocitySettings::default()
    };
    // The drift of the integration alone: no null-space self-motion (k_ω = 0).
    let plain = VelocitySettings {
        null_space_gain: 0.0,
        ..start
    };
    let open = velocity(
        &p,
        VelocitySettings {
            feedback_gain: 0.0,
            ..plain
        },
    );
    let closed = velocity(&p, plain);
    let euler = velocity(
        &p,
        VelocitySettings {
            feedback_gain: 0.0,
            integrator: Integrator::Euler,
            ..plain
        },
    );
    let default = velocity(&p, start);
    for r in [&open, &closed, &euler, &default] {
        let res = &r.resolution;
        assert_eq!(res.method(), Method::Velocity);
        assert!(res.grid().is_none() && res.qp().is_none());
        assert_eq!(res.samples.len(), 301);
        let v = res.verification;
        assert!(v.max_pos_err.is_finite() && v.max_rot_err.is_finite());
        assert!(v.min_sigma_min > 0.0 && v.omega_fraction_of_max.is_nan());
        let rep = res.velocity().copied().unwrap();
        assert_eq!(rep.final_pos_err, res.samples[300].pos_err);
        assert_eq!(rep.steps, 300);
        // Sample 0 is exact IK; the start is the position method's.
        assert!(res.samples[0].pos_err < 1e-9);
        assert!((res.samples[0].phi - pos.resolution.samples[0].phi).abs() < 1e-9);
    }
    let (o, c, e) = (
        open.resolution.verification,
        closed.resolution.verification,
        euler.resolution.verification,
    );
    println!(
        "Case 3, 301 samples: max pos err position {:.1e}, velocity open loop {:.1e} (final {:.1e}), with feedback {:.1e} (final {:.1e}), Euler open loop {:.1e} mm",
        pv.max_pos_err,
        o.max_pos_err,
        open.resolution.samples[300].pos_err,
        c.max_pos_err,
        closed.resolution.samples[300].pos_err,
        e.max_pos_err
    );
    // Without feedback the error grows from the exact start far above the position method's.
    assert!(o.max_pos_err > 1e-7 && o.max_pos_err > 1e4 * pv.max_pos_err.max(1e-14));
    let err: Vec<f64> = open.resolution.samples.iter().map(|s| s.pos_err).collect();
    println!(
        "open loop, k_ω = 0: pos err at samples 1, 10, 100, 200, 300: {:.1e} {:.1e} {:.1e} {:.1e} {:.1e}; defaults: max {:.1e}, final {:.1e} mm",
        err[1], err[10], err[100], err[200], err[300],
        default.resolution.verification.max_pos_err,
        default.resolution.samples[300].pos_err
    );
    // The running maximum grows along the path (errors can partly cancel, so not each one).
    let upto = |k: usize| err[..=k].iter().copied().fold(0.0, f64::max);
    assert!(upto(1) < upto(10) && upto(10) < upto(100) && 10.0 * upto(10) < upto(300));
    // Feedback holds it down; Euler drifts more than Heun.
    assert!(closed.resolution.samples[300].pos_err < open.resolution.samples[300].pos_err);
    assert!(e.max_pos_err > o.max_pos_err);

    // Outputs: the CSV shows the drift, summary.json says which method, figures skip the
    // heatmap.
    let q = {
        let mut q = p.clone();
        q.settings = q
            .settings
            .modified(|s| s.method = Method::Velocity)
            .unwrap();
        q.settings = q
            .settings
            .modified(|s| s.velocity.feedback_gain = 0.0)
            .unwrap();
        q
    };
    let csv = plan::trajectory_csv(&open);
    let last = csv.lines().last().unwrap();
    let pos_err: f64 = last.split(',').nth(11).unwrap().parse().unwrap();
    assert_eq!(pos_err, open.resolution.samples[300].pos_err);
    let js = plan::summary_json(&q, &open.resolution);
    assert_eq!(js["method"], "velocity");
    assert_eq!(js["status"], "integrated");
    assert!(js["velocity"]["final_pos_err"].as_f64().unwrap() > 0.0);
    assert!(js["verification"]["omega_fraction_of_max"].is_null());
    assert!(js.get("qp").is_none() && js.get("candidates_per_sample").is_none());
    let dir = tmpdir("figures");
    let knots: Vec<f64> = q.trajectory.waypoints().iter().map(|w| w.t).collect();
    let figures = redres::plot::figures::figure_files(
        &q.output.name,
        &q.robot,
        &open.samples,
        &open.resolution,
        &knots,
    )
    .unwrap();
    let files = plan::write_outputs(&dir, &q, &open, figures).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains("heatmap")), "{names:?}");
    assert!(names.iter().any(|n| n.ends_with("_omega.png")), "{names:?}");
    assert!(names.iter().any(|n| n.ends_with("_path.svg")), "{names:?}");
}

#[test]
fn angular_velocity_matches_the_derivative_of_the_rpy_rotation() {
    let rpy = [0.7, -0.4, 2.1];
    let rate = [0.3, -0.8, 0.5];
    let h = 1e-6;
    let at = |s: f64| {
        Pose::from_xyz_rpy([
            0.0,
            0.0,
            0.0,
            rpy[0] + s * rate[0],
            rpy[1] + s * rate[1],
            rpy[2] + s * rate[2],
        ])
        .unwrap()
    };
    // Ṙ Rᵀ = [ω]×, by central differences.
    let d = (at(h).rotation() - at(-h).rotation()) / (2.0 * h) * at(0.0).rotation().transpose();
    let w = angular_velocity(rpy, rate);
    let fd = [d[(2, 1)], d[(0, 2)], d[(1, 0)]];
    for i in 0..3 {
        assert!((w[i] - fd[i]).abs() < 1e-8, "{w:?} vs {fd:?}");
    }
    // The sample twist is [ω; v] in the Jacobian's row order.
    let p = case3_short(11);
    let s = &p.trajectory.sample(11).unwrap()[3];
    let tw = sample_twist(s);
    assert_eq!(&tw[3..], &s.linear_velocity[..]);
    assert_eq!(&tw[..3], &s.angular_velocity[..]);
}

#[test]
fn velocity_plan_from_the_cli_is_the_same_whatever_the_thread_count() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap()
            .replace("method = \"position\"", "method = \"velocity\"")
            .replace("samples = 1000 ", "samples = 201 ");
    assert!(text.contains("method = \"velocity\"") && text.contains("samples = 201 "));
    let dir = tmpdir("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("case3v.toml");
    std::fs::write(&cfg, &text).unwrap();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out_dir = dir.join(format!("out{threads}"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_redres"))
            .args(["plan", cfg.to_str().unwrap(), "--no-figures", "--out"])
            .arg(&out_dir)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(stdout.contains("velocity method: 201 samples"), "{stdout}");
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["method"], "velocity");
        assert_eq!(summary["settings"]["velocity"]["integrator"], "heun");
        outs.push(std::fs::read(out_dir.join("trajectory.csv")).unwrap());
    }
    assert!(
        outs[0] == outs[1],
        "trajectory.csv differs between 1 and 2 threads"
    );
    let rows = String::from_utf8_lossy(&outs[0]).lines().count();
    assert_eq!(rows, 202);
}

#[test]
fn velocity_config_errors_name_the_key() {
    let base =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap();
    let p = RawConfig::parse(&base).unwrap().validate().unwrap();
    assert_eq!(p.settings.method, Method::Position);
    assert_eq!(p.settings.velocity, VelocitySettings::default());
    let bad = |from: &str, to: &str, needle: &str| {
        assert!(base.contains(from), "{from}");
        let e = RawConfig::parse(&base.replace(from, to))
            .and_then(RawConfig::validate)
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{e}");
    };
    bad(
        "method = \"position\"",
        "method = \"speed\"",
        "resolver.method",
    );
    bad(
        "integrator = \"heun\"",
        "integrator = \"rk4\"",
        "velocity.integrator",
    );
    bad(
        "feedback_gain = 1.0",
        "feedback_gain = -1.0",
        "velocity.feedback_gain",
    );
    bad(
        "null_space_gain = 1e-4",
        "null_space_gain = nan",
        "velocity.null_space_gain",
    );
    bad(
        "integrator = \"heun\"",
        "integrator = \"heun\"\ngain = 2",
        "unknown field `gain`",
    );
    // An unreachable start φ is a one-line CLI error.
    let dir = tmpdir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("bad.toml");
    std::fs::write(
        &cfg,
        base.replace("method = \"position\"", "method = \"velocity\"")
            .replace("# start_phi = 1.63", "start_phi = 3.1"),
    )
    .unwrap();
    let out = redres(
        &["plan", cfg.to_str().unwrap(), "--no-figures", "--out"]
            .iter()
            .copied()
            .chain([dir.join("out").to_str().unwrap()])
            .collect::<Vec<_>>(),
    );
    assert_one_line_error(&out, "velocity.start_phi = 3.1");
}
