//! One CLI test per class of bad input (issue 6): exit code 2, one line on stderr naming
//! the problem, no backtrace, and no output file left behind.

use crate::cli::{assert_one_line_error, redres};
use crate::resolver::GOOD_CONFIG;
use std::path::PathBuf;

struct Case {
    name: &'static str,
    args: Vec<String>,
    needle: &'static str,
}

fn case(name: &'static str, args: &[&str], needle: &'static str) -> Case {
    Case {
        name,
        args: args.iter().map(|s| s.to_string()).collect(),
        needle,
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("redres-errors-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `redres plan` on `text`; checks the error and that the output directory stays empty.
fn plan_case(name: &str, text: &str, needle: &str) {
    let dir = scratch(name);
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, text).unwrap();
    let out_dir = dir.join("out");
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_one_line_error(&out, needle);
    let left: Vec<_> = std::fs::read_dir(&out_dir)
        .map(|d| d.map(|e| e.unwrap().path()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "{name}: files left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn command_line_classes() {
    let x_e2 = "30,0,10,0.2,0.3,0.5";
    let cases = [
        case(
            "non-finite joint",
            &["fk", "--joints", "0,0,0,inf,0,0,0"],
            "joints[3] is not finite",
        ),
        case(
            "non-finite pose",
            &["ik", "--pose", "30,0,nan,0,0,0", "--phi", "0"],
            "pose[2] is not finite",
        ),
        case(
            "non-finite phi",
            &["ik", "--pose", x_e2, "--phi", "-inf"],
            "phi is not finite",
        ),
        case(
            "joint count",
            &["fk", "--joints", "1,2,3,4,5,6"],
            "expected 7 numbers, got 6",
        ),
        case(
            "pose count",
            &["ik", "--pose", "1,2,3,4,5,6,7", "--phi", "0"],
            "got 7",
        ),
        case(
            "not a number",
            &["fk", "--joints", "0,0,x,0,0,0,0"],
            "item 3",
        ),
        case(
            "unreachable",
            &["ik", "--pose", "100,0,10,0,0,0", "--phi", "0"],
            "unreachable",
        ),
        case(
            "joint-1 axis",
            &["ik", "--pose", "0,0,30,0,0,0", "--phi", "0"],
            "joint-1 axis",
        ),
        case(
            "singular on axis",
            &["singular", "--pose", "0,0,30,0,0,0,1"],
            "got 7",
        ),
        case(
            "phi outside",
            &[
                "ik",
                "--pose",
                "30,10,10,0,0,0",
                "--phi",
                "2.7",
                "--branch",
                "1,1,1",
            ],
            "outside the feasible set",
        ),
        case(
            "non-orthonormal",
            &[
                "ik",
                "--pose",
                "1,0,0,0,1,0,0,0,1.01,40,10,10",
                "--phi",
                "0",
            ],
            "not a proper rotation",
        ),
        case(
            "reflection",
            &["ik", "--pose", "1,0,0,0,1,0,0,0,-1,40,10,10", "--phi", "0"],
            "det = -1",
        ),
        case(
            "geometry ≤ 0",
            &[
                "fk",
                "--joints",
                "0,0,0,0,0,0,0",
                "--geometry",
                "10,0,30,20",
            ],
            "d2 = 0",
        ),
        case(
            "geometry count",
            &["fk", "--joints", "0,0,0,0,0,0,0", "--geometry", "10,20,30"],
            "geometry",
        ),
        case(
            "geometry NaN",
            &["singular", "--pose", x_e2, "--geometry", "10,20,nan,20"],
            "d3 = NaN",
        ),
        case(
            "bad branch",
            &["ik", "--pose", x_e2, "--phi", "0", "--branch", "1,1"],
            "--branch",
        ),
        case("missing argument", &["ik", "--pose", x_e2], "--phi"),
        case(
            "unknown flag",
            &["fk", "--joints", "0,0,0,0,0,0,0", "--colour"],
            "--colour",
        ),
        case(
            "missing config",
            &["plan", "/nonexistent/x.toml"],
            "/nonexistent/x.toml",
        ),
    ];
    for c in cases {
        let args: Vec<&str> = c.args.iter().map(String::as_str).collect();
        let out = redres(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: {:?}",
            c.name,
            String::from_utf8_lossy(&out.stderr)
        );
        assert_one_line_error(&out, c.needle);
    }
}

#[test]
fn config_classes() {
    let g = GOOD_CONFIG;
    plan_case("malformed", "[trajectory\n", "line 1");
    plan_case(
        "unknown key",
        &g.replace("[weights]", "[weights]\nspeed = 1.0"),
        "unknown field `speed`",
    );
    plan_case(
        "missing key",
        &g.replace("kind = \"linear\"\n", ""),
        "line 2: trajectory.kind: missing",
    );
    plan_case(
        "wrong type",
        &g.replace("samples = 21", "samples = \"21\""),
        "invalid type",
    );
    plan_case("limits min > max", &format!("[robot]\nlimits = [[1.0, -1.0], [-3, 3], [-3, 3], [-3, 3], [-3, 3], [-3, 3], [-3, 3]]\n{g}"), "joint 1");
    plan_case(
        "one waypoint",
        &g.replace(
            "waypoints = [[30.0, 30.0, 30.0, 0.6, 0.4, 1.2], [40.0, 10.0, 10.0, 0.0, 0.0, 0.0]]",
            "waypoints = [[30.0, 30.0, 30.0, 0.6, 0.4, 1.2]]",
        ),
        "at least 2 waypoints",
    );
    plan_case(
        "empty trajectory",
        &g.replace(
            "waypoints = [[30.0, 30.0, 30.0, 0.6, 0.4, 1.2], [40.0, 10.0, 10.0, 0.0, 0.0, 0.0]]",
            "waypoints = []",
        ),
        "got 0",
    );
    plan_case(
        "duplicate times",
        &g.replace("duration = 10.0", "times = [1.0, 1.0]"),
        "trajectory.times[1]",
    );
    plan_case(
        "zero duration",
        &g.replace("duration = 10.0", "duration = 0.0"),
        "trajectory.duration",
    );
    plan_case(
        "zero candidates",
        &g.replace("count = 360", "count = 0"),
        "candidates.count",
    );
    plan_case(
        "negative weight",
        &g.replace("travel = 1.0", "travel = -0.5"),
        "weights.travel",
    );
    plan_case(
        "all weights zero",
        &g.replace("manipulability = 1.0", "manipulability = 0.0")
            .replace("travel = 1.0", "travel = 0.0"),
        "all weights are zero",
    );
    plan_case(
        "unreachable waypoint",
        &g.replace("[40.0, 10.0, 10.0,", "[90.0, 10.0, 10.0,"),
        "unreachable",
    );
    plan_case(
        "no admissible phi",
        &g.replace("min_manipulability = 100.0", "min_manipulability = 1e12"),
        "no admissible phi at sample 0",
    );
    plan_case(
        "NaN in config",
        &g.replace("singular_margin = 0.05", "singular_margin = nan"),
        "candidates.singular_margin",
    );
}

#[test]
fn unwritable_output_directory() {
    let dir = scratch("unwritable");
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, GOOD_CONFIG).unwrap();
    // A regular file where the output directory should be.
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let out_dir = blocker.join("out");
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_one_line_error(&out, "file/out");
    let _ = std::fs::remove_dir_all(&dir);
}

fn names_in(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_run_replaces_the_previous_output_set() {
    let dir = scratch("replace");
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, GOOD_CONFIG).unwrap();
    let out_dir = dir.join("out");
    let plan = |extra: &[&str]| {
        let mut args = vec![
            "plan",
            cfg.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = redres(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    plan(&[]);
    let with_figures = names_in(&out_dir);
    assert!(
        with_figures.iter().any(|n| n.ends_with("_omega.png")) && with_figures.len() > 2,
        "{with_figures:?}"
    );
    // A file of someone else's in the folder is not the run's: it stays.
    std::fs::write(out_dir.join("notes.txt"), b"mine").unwrap();
    plan(&["--no-figures"]);
    assert_eq!(
        names_in(&out_dir),
        [
            "joint_trajectory.json",
            "notes.txt",
            "summary.json",
            "trajectory.csv"
        ],
        "stale figures of the previous run left behind"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["files"],
        serde_json::json!(["trajectory.csv", "joint_trajectory.json", "summary.json"])
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_directory_in_the_way_of_an_output_writes_nothing() {
    let dir = scratch("blocked");
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, GOOD_CONFIG).unwrap();
    let out_dir = dir.join("out");
    std::fs::create_dir_all(out_dir.join("summary.json")).unwrap();
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_one_line_error(&out, "out/summary.json");
    assert_eq!(
        names_in(&out_dir),
        ["summary.json"],
        "part of the set was written"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
