//! The `redres` binary: its JSON output, negative numbers, one-line errors.

use serde_json::Value;
use std::process::{Command, Output};

pub fn redres(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(args)
        .output()
        .expect("run redres")
}

pub fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

/// Assert a failure with exit code 2 and exactly one stderr line starting `error: `.
pub fn assert_one_line_error(out: &Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "stderr: {err}");
    assert!(lines[0].starts_with("error: "), "stderr: {err}");
    assert!(lines[0].contains(needle), "expected {needle:?} in {err}");
    assert!(!err.contains("panicked") && !err.contains("backtrace"));
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn ik_all_branches_feed_back_through_fk() {
    let out = redres(&[
        "ik",
        "--pose",
        "30,0,10,0.2,0.3,0.5",
        "--phi",
        "0.5",
        "--branch",
        "all",
        "--json",
    ]);
    let v = json_of(&out);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 8);
    assert_eq!(v["phi_range"].as_array().unwrap().len(), 1);
    let target = redres::Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
    for s in sols {
        let q: Vec<String> = nums(&s["joints"])
            .iter()
            .map(|x| format!("{x:.17e}"))
            .collect();
        let f = json_of(&redres(&["fk", "--joints", &q.join(","), "--json"]));
        let p = nums(&f["position"]);
        let rows: Vec<f64> = f["rotation"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(nums)
            .collect();
        let pose = redres::Pose::from_slice(&[rows, p].concat()).unwrap();
        assert!(pose.position_error(&target) < 1e-9);
        assert!(pose.rotation_error(&target) < 1e-9);
        assert!((f["phi"].as_f64().unwrap() - 0.5).abs() < 1e-9);
        assert_eq!(f["branch"], s["branch"]);
        assert_eq!(f["jacobian"].as_array().unwrap().len(), 6);
        let w = f["manipulability"].as_f64().unwrap();
        assert!((f["singular_index"].as_f64().unwrap() - 1.0 / (w + 1.0)).abs() < 1e-12);
    }
}

#[test]
fn negative_numbers_as_typed() {
    for args in [
        vec![
            "ik",
            "--pose",
            "-30,-10,10,0,0,0",
            "--phi",
            "-0.5",
            "--branch",
            "1,-1,1",
            "--json",
        ],
        vec![
            "ik",
            "--pose=-30,-10,10,0,0,0",
            "--phi=-0.5",
            "--branch=1,-1,1",
            "--json",
        ],
    ] {
        let v = json_of(&redres(&args));
        assert_eq!(v["phi"].as_f64().unwrap(), -0.5);
        assert_eq!(v["solutions"].as_array().unwrap().len(), 1);
        assert!(v["solutions"][0]["joints"].is_array());
    }
}

#[test]
fn ik_accepts_twelve_number_pose() {
    let v = json_of(&redres(&[
        "ik",
        "--pose",
        "1,0,0,0,1,0,0,0,1,40,10,10",
        "--phi",
        "-0.3",
        "--json",
    ]));
    assert_eq!(v["solutions"].as_array().unwrap().len(), 8);
}

#[test]
fn bad_input_is_one_line_exit_2() {
    assert_one_line_error(
        &redres(&["fk", "--joints", "0,1"]),
        "expected 7 numbers, got 2",
    );
    assert_one_line_error(
        &redres(&["fk", "--joints", "0,0,0,nan,0,0,0"]),
        "joints[3] is not finite",
    );
    assert_one_line_error(
        &redres(&["ik", "--pose", "1,2,3", "--phi", "0"]),
        "pose: expected 6",
    );
    assert_one_line_error(
        &redres(&["ik", "--pose", "30,0,10,0,0,0", "--phi", "abc"]),
        "--phi",
    );
    assert_one_line_error(&redres(&["ik", "--pose", "30,0,10,0,0,0"]), "--phi");
    assert_one_line_error(
        &redres(&["ik", "--pose", "0,0,40,0,0,0", "--phi", "0"]),
        "joint-1 axis",
    );
    assert_one_line_error(
        &redres(&["ik", "--pose", "90,0,10,0,0,0", "--phi", "0"]),
        "unreachable",
    );
    assert_one_line_error(
        &redres(&["ik", "--pose", "1,0.1,0,0,1,0,0,0,1,40,10,10", "--phi", "0"]),
        "not a proper rotation",
    );
    assert_one_line_error(
        &redres(&[
            "ik",
            "--pose",
            "30,0,10,0,0,0",
            "--phi",
            "0",
            "--branch",
            "1,0,1",
        ]),
        "--branch",
    );
    assert_one_line_error(
        &redres(&[
            "fk",
            "--joints",
            "0,0,0,0,0,0,0",
            "--geometry",
            "10,20,-30,20",
        ]),
        "d3",
    );
    assert_one_line_error(&redres(&["frobnicate"]), "unrecognized subcommand");
}

#[test]
fn phi_outside_range_is_reported_per_branch() {
    // No branch has a solution: exit 2 with one line on stderr, the JSON still on stdout.
    let out = redres(&[
        "ik",
        "--pose",
        "30,10,10,0,0,0",
        "--phi",
        "3.0",
        "--branch",
        "all",
        "--json",
    ]);
    assert_one_line_error(&out, "outside the feasible set");
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for s in v["solutions"].as_array().unwrap() {
        assert!(s["error"]
            .as_str()
            .unwrap()
            .contains("outside the feasible set"));
    }
}

#[test]
fn help_teaches_with_an_example() {
    let out = redres(&["ik", "--help"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("redres ik --pose 30,0,10,0.2,0.3,0.5 --phi 0.5"));
}

#[test]
fn singular_lists_phis_with_conditions_and_branches() {
    let v = json_of(&redres(&[
        "singular",
        "--pose",
        "30,0,10,0.2,0.3,0.5",
        "--json",
    ]));
    let phis = v["singular_phis"].as_array().unwrap();
    let mut found = phis
        .iter()
        .map(|p| (p["phi"].as_f64().unwrap(), p["condition"].as_u64().unwrap()))
        .collect::<Vec<_>>();
    found.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(found.len(), 2, "{v}");
    assert!(found[0].0.abs() < 1e-9 && (found[1].0 - std::f64::consts::PI).abs() < 1e-9);
    assert!(found.iter().all(|f| f.1 == 4));
    assert_eq!(phis[0]["type"], "II");
    assert_eq!(phis[0]["branches"].as_array().unwrap().len(), 8);
    let axis = json_of(&redres(&["singular", "--pose", "0,0,40,0,0,0", "--json"]));
    assert_eq!(axis["pose_conditions"], serde_json::json!([3]));
}

#[test]
fn fk_reports_conditions() {
    let v = json_of(&redres(&[
        "fk",
        "--joints",
        "0.3,0.2,0,0.5,0.7,0,0.1",
        "--json",
    ]));
    assert_eq!(v["conditions"], serde_json::json!([1]));
    assert!(v["manipulability"].as_f64().unwrap() < 1e-9);
    let v = json_of(&redres(&[
        "fk",
        "--joints",
        "0.3,0.2,0.4,0.5,0.7,0.6,0.1",
        "--json",
    ]));
    assert_eq!(v["conditions"], serde_json::json!([]));
}

#[test]
fn no_subcommand_is_a_usage_error() {
    let out = redres(&[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("Usage"));
}

#[test]
fn plan_geometry_overrides_the_config() {
    let cfg = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml");
    // With d2 = d3 = d4 = 10 mm (reach 30 mm) the start pose X_e0 is out of reach.
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--no-figures",
        "--out",
        "/tmp/redres-geom-unused",
        "--geometry",
        "10,10,10,10",
    ]);
    assert_one_line_error(&out, "unreachable");
}

/// A reader that closes the pipe early (`redres … | head -1`) must not make redres panic.
#[test]
fn closed_stdout_pipe_is_not_a_panic() {
    use std::io::Read as _;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_redres"))
        .args([
            "ik",
            "--pose",
            "30,0,10,0.2,0.3,0.5",
            "--phi",
            "0.5",
            "--branch",
            "all",
            "--json",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close our end of stdout at once: every write of the child hits a broken pipe.
    drop(child.stdout.take());
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "stderr: {err}");
    assert!(status.success(), "status {status:?}, stderr: {err}");
}

/// Stage wall times go into summary.json only when asked for (they differ run to run).
#[test]
fn plan_timings_are_in_the_summary_only_with_timings() {
    let dir = std::env::temp_dir().join(format!("redres-cli-timings-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/case1.toml");
    let summary = || -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let out = redres(&["plan", config, "--no-figures", "--out", d]);
    assert!(out.status.success());
    assert!(summary().get("timings").is_none());
    let out = redres(&["plan", config, "--no-figures", "--timings", "--out", d]);
    assert!(out.status.success());
    let t = summary()["timings"].clone();
    for key in [
        "sampling",
        "prediction",
        "candidates",
        "dp",
        "qp",
        "integration",
        "verification",
        "figures",
    ] {
        let v = t[key].as_f64().unwrap_or(f64::NAN);
        assert!(v.is_finite() && v >= 0.0, "{key}: {t}");
    }
    assert!(t["candidates"].as_f64().unwrap() > 0.0, "{t}");
    std::fs::remove_dir_all(&dir).unwrap();
}
