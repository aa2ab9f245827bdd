//! A config needs only the path: every other table and key has a default (docs/CONFIG.md),
//! and a missing required key or table is named with its table and line.

use redres::config::RawConfig;
use redres::plan;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The smallest config that plans (docs/CONFIG.md's), with a `[robot]` table.
const MINIMAL: &str = "[robot]
geometry = [10.0, 20.0, 30.0, 20.0]

[trajectory]
kind = \"cubic_spline\"
waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0.6, 0.4, 1.2]]
";

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("redres-defaults-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `trajectory.csv` and `summary.json` of a config's plan (library route), by name.
fn outputs(text: &str) -> Vec<(String, Vec<u8>)> {
    let p = RawConfig::parse(text).unwrap().validate().unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    plan::output_files(&p, &run, Vec::new()).unwrap()
}

/// The TOML block of docs/CONFIG.md after `<!-- every default -->`.
fn every_default() -> String {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/CONFIG.md"))
        .unwrap();
    let (_, rest) = doc.split_once("<!-- every default -->\n```toml\n").unwrap();
    let (block, _) = rest.split_once("```").unwrap();
    block.to_string()
}

#[test]
fn the_minimal_config_plans_through_the_binary() {
    let dir = scratch("cli");
    std::fs::write(dir.join("min.toml"), MINIMAL).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["plan", "min.toml", "--no-figures"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The default output directory, relative to the working directory.
    let csv = std::fs::read_to_string(dir.join("out/trajectory.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + redres::config::DEFAULT_SAMPLES);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["method"], "position", "{summary}");
    // The binary wrote what the library plans from the same text.
    let lib = outputs(MINIMAL);
    let (_, bytes) = lib.iter().find(|(n, _)| n == "trajectory.csv").unwrap();
    assert_eq!(csv.as_bytes(), bytes.as_slice());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_minimal_config_takes_the_documented_defaults() {
    let p = RawConfig::parse(MINIMAL).unwrap().validate().unwrap();
    assert_eq!(p.samples, redres::config::DEFAULT_SAMPLES);
    assert!(!p.at_rows);
    assert_eq!(p.settings.grid, 1440);
    assert_eq!(p.settings.weights, redres::config::DEFAULT_WEIGHTS);
    assert_eq!(p.trajectory.time_span(), (0.0, 1.0)); // knots 1 s apart
    assert_eq!(p.robot, redres::robot::Robot::paper());
    assert_eq!(p.output.dir, PathBuf::from("out"));
    // Without [robot] too.
    let bare = MINIMAL.split_once("\n\n").unwrap().1;
    let q = RawConfig::parse(bare).unwrap().validate().unwrap();
    assert_eq!(q.robot, p.robot);
}

#[test]
fn every_default_written_out_plans_the_same_bytes() {
    let implicit = outputs(MINIMAL);
    // The documented defaults, plus the two that depend on the path.
    let explicit = format!(
        "{}times = [0.0, 1.0]\nsamples = {}\n\n{}",
        MINIMAL.trim_start_matches("[robot]\ngeometry = [10.0, 20.0, 30.0, 20.0]\n\n"),
        redres::config::DEFAULT_SAMPLES,
        every_default()
    );
    let p = RawConfig::parse(&explicit).unwrap().validate().unwrap();
    let q = RawConfig::parse(MINIMAL).unwrap().validate().unwrap();
    assert_eq!(*p.settings, *q.settings);
    assert_eq!(p.output, q.output);
    assert_eq!(p.robot, q.robot);
    let explicit = outputs(&explicit);
    assert_eq!(implicit.len(), explicit.len());
    for ((a, x), (b, y)) in implicit.iter().zip(&explicit) {
        assert_eq!(a, b);
        assert!(x == y, "{a} differs");
    }
}

fn error(text: &str) -> String {
    RawConfig::parse(text)
        .and_then(RawConfig::validate)
        .unwrap_err()
        .to_string()
}

#[test]
fn a_missing_trajectory_table_is_named_with_a_line() {
    let e = error("[robot]\ngeometry = [10.0, 20.0, 30.0, 20.0]\n");
    assert!(e.starts_with("config line 2: trajectory: "), "{e}");
    assert!(e.contains("[trajectory]"), "{e}");
    // Through the binary, with the file.
    let dir = scratch("missing");
    let path = dir.join("robot-only.toml");
    std::fs::write(&path, "[robot]\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["plan", path.to_str().unwrap()])
        .output()
        .unwrap();
    crate::cli::assert_one_line_error(&out, &format!("{}: line 1: trajectory: ", path.display()));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_key_of_the_trajectory_is_named_with_its_table_line() {
    let head = "[robot]\n\n[output]\ndir = \"x\"\n\n[trajectory]\n";
    let e = error(&format!(
        "{head}waypoints = [[30, 20, 10, 0, 0.6, 0.4], [30, 10, 10, 0, 0, 0]]\n"
    ));
    assert!(
        e.starts_with("config line 6: trajectory.kind: missing"),
        "{e}"
    );
    let e = error(&format!("{head}kind = \"linear\"\n"));
    assert!(
        e.starts_with("config line 6: trajectory.waypoints: missing"),
        "{e}"
    );
    let e = error(&format!("{head}kind = \"csv\"\n"));
    assert!(
        e.starts_with("config line 6: trajectory.file: missing"),
        "{e}"
    );
    // An inline table: its key's line.
    let e = error("trajectory = { kind = \"linear\" }\n");
    assert!(
        e.starts_with("config line 1: trajectory.waypoints: missing"),
        "{e}"
    );
}
