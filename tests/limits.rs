//! The per-branch report of `branch = "auto"` and `[constraints] max_joint_acceleration`.

use crate::util::number_after;
use redres::config::{self, RawConfig};
use redres::plan;
use redres::Error;

fn case3_text() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"),
    )
    .unwrap()
}

/// Case 3 with `replace` applied (pairs of `from`, `to`), validated.
fn case3_with(replace: &[(&str, &str)]) -> redres::Result<config::Plan> {
    let mut text = case3_text();
    for (from, to) in replace {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    RawConfig::parse(&text)?.validate()
}

const LIMITS_LINE: &str = "# limits = [[-3.1416, 3.1416], ...]   # optional: 7 × [min, max] in rad";
const BRANCH_LINE: &str = "branch = [1, 1, 1]";
/// The commented acceleration key of case3.toml, up to its comment.
const ACC_LINE: &str = "# max_joint_acceleration = 0.01       #";

/// Seven joint limits ±`l` rad.
fn seven_limits(l: f64) -> String {
    format!(
        "limits = [{}]",
        vec![format!("[{}, {l}]", -l); 7].join(", ")
    )
}

/// The `ddq{j}` column (1-based joint) of a run's trajectory.csv, parsed back.
fn csv_column(run: &plan::PlanResult, name: &str) -> Vec<f64> {
    let csv = plan::trajectory_csv(run);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn auto_reports_every_branch_and_chooses_the_lowest_final_cost() {
    // Case 3 (shortened) under seven joint limits: all 8 branches are evaluated.
    let limits = seven_limits(2.96);
    let mut p = case3_with(&[(LIMITS_LINE, &limits), (BRANCH_LINE, "branch = \"auto\"")]).unwrap();
    p.samples = 301;
    p.settings = p.settings.modified(|s| s.grid = 720).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    let res = &run.resolution;
    let pos = res.position().unwrap();
    assert_eq!(pos.branches.len(), 8);
    let summary = plan::summary_json(&p, res);
    let branches = summary["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 8);
    let mut best: Option<(f64, serde_json::Value)> = None;
    let mut feasible = 0;
    for b in branches {
        match b["outcome"].as_str().unwrap() {
            "feasible" => {
                feasible += 1;
                let total = b["costs"]["total"].as_f64().unwrap();
                // The weighted terms sum to the total; each is weight × unweighted.
                let w = &b["weighted"];
                let sum: f64 = ["manipulability", "travel", "theta2_hold", "smoothness"]
                    .iter()
                    .map(|k| w[k].as_f64().unwrap())
                    .sum();
                assert!((sum - total).abs() < 1e-12, "{b}");
                let wt = w["travel"].as_f64().unwrap();
                let ut = b["costs"]["travel"].as_f64().unwrap();
                assert!((wt - p.settings.weights.travel * ut).abs() < 1e-12, "{b}");
                assert!(b["omega_min"].as_f64().unwrap() > 0.0, "{b}");
                assert!(b["travel"].as_f64().unwrap() > 0.0, "{b}");
                if best.as_ref().is_none_or(|(t, _)| total < *t) {
                    best = Some((total, b["branch"].clone()));
                }
            }
            "infeasible" => {
                let stage = b["stage"].as_str().unwrap();
                assert!(
                    ["candidates", "dp", "qp", "verification"].contains(&stage),
                    "{b}"
                );
                assert!(!b["reason"].as_str().unwrap().is_empty(), "{b}");
            }
            o => panic!("outcome {o}"),
        }
    }
    assert!(feasible >= 1);
    let (best_total, best_branch) = best.unwrap();
    assert_eq!(summary["branch"], best_branch);
    assert_eq!(summary["branch_choice"]["chosen"], best_branch);
    assert_eq!(summary["branch_choice"]["rule"], "lowest_final_cost");
    assert_eq!(summary["branch_choice"]["feasible"], feasible);
    assert_eq!(res.costs.total, best_total);
    // The chosen branch's joint travel is that of the output (Σ|Δθ| of the CSV joints).
    let travel: f64 = res
        .samples
        .windows(2)
        .map(|w| {
            (0..7)
                .map(|j| (w[1].joints[j] - w[0].joints[j]).abs())
                .sum::<f64>()
        })
        .sum();
    let chosen = pos
        .branches
        .iter()
        .find(|b| b.branch == res.branch)
        .unwrap();
    let reported = chosen.feasible().unwrap().travel;
    assert!((travel - reported).abs() < 1e-9, "{travel} vs {reported}");
    println!("{}", pos.selection.why());
}

#[test]
fn a_fixed_branch_reports_one_entry() {
    let mut p = case3_with(&[]).unwrap();
    p.samples = 101;
    p.settings = p.settings.modified(|s| s.grid = 360).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    let summary = plan::summary_json(&p, &run.resolution);
    let branches = summary["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 1);
    assert_eq!(branches[0]["branch"], summary["branch"]);
    assert_eq!(branches[0]["outcome"], "feasible");
    assert_eq!(summary["branch_choice"]["rule"], "fixed");
}

#[test]
fn no_feasible_branch_lists_every_branch_with_its_reason_on_one_line() {
    // Joint 1 held within ±0.05 rad: Case 3 needs more on every branch.
    let mut limits: Vec<String> = vec!["[-0.05, 0.05]".into()];
    limits.extend(vec!["[-3.1, 3.1]".to_string(); 6]);
    let limits = format!("limits = [{}]", limits.join(", "));
    let mut p = case3_with(&[(LIMITS_LINE, &limits), (BRANCH_LINE, "branch = \"auto\"")]).unwrap();
    p.samples = 101;
    p.settings = p.settings.modified(|s| s.grid = 360).unwrap();
    let e = plan::run(&p, &|| {}).unwrap_err();
    let Error::NoFeasibleBranch { tried } = &e else {
        panic!("{e}");
    };
    assert_eq!(tried.len(), 8);
    let msg = e.to_string();
    assert!(msg.starts_with("no feasible branch: "), "{msg}");
    assert!(!msg.contains('\n'), "{msg}");
    for (b, why) in tried {
        assert!(msg.contains(&format!("{b}: {why}")), "{b}: {msg}");
    }
}

#[test]
fn the_cli_prints_one_line_per_branch_and_one_error_line_when_none_is_feasible() {
    let dir = std::env::temp_dir().join(format!("redres-limits-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, extra: &[(&str, &str)]| {
        let mut text = case3_text()
            .replace(BRANCH_LINE, "branch = \"auto\"")
            .replace("samples = 1000 ", "samples = 101 ")
            .replace("count = 1440 ", "count = 360 ");
        for (from, to) in extra {
            assert!(text.contains(from), "{from}");
            text = text.replace(from, to);
        }
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    };
    let good = write("good.toml", &[]);
    let out_dir = dir.join("out");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["plan", good.to_str().unwrap(), "--no-figures", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Without limits, auto evaluates the two elbow sides.
    let lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("branch ("))
        .collect();
    assert_eq!(lines.len(), 2, "{stdout}");
    assert!(
        lines.iter().all(|l| l.contains(": feasible, cost ")),
        "{stdout}"
    );
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("chose branch ") && l.contains("lowest final cost")),
        "{stdout}"
    );
    let mut limits: Vec<String> = vec!["[-0.05, 0.05]".into()];
    limits.extend(vec!["[-3.1, 3.1]".to_string(); 6]);
    let limits = format!("limits = [{}]", limits.join(", "));
    let bad = write("bad.toml", &[(LIMITS_LINE, &limits)]);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(["plan", bad.to_str().unwrap(), "--no-figures", "--out"])
        .arg(dir.join("out_bad"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("error: no feasible branch: (+1,+1,+1): "),
        "{stderr}"
    );
    assert_eq!(stderr.matches("; (").count(), 7, "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 3 (full, 1000 samples) with `max_joint_acceleration` on joint 5 and `duration` s.
fn case3_acceleration(a5: f64, duration: f64) -> config::Plan {
    let line = format!("max_joint_acceleration = [inf, inf, inf, inf, {a5}, inf, inf] #");
    let d = format!("duration = {duration} ");
    case3_with(&[(ACC_LINE, &line), ("duration = 100.0 ", &d)]).unwrap()
}

#[test]
fn an_acceleration_limit_on_joint_5_plans_within_it_or_names_the_joint_and_a_duration_that_works() {
    let free = plan::run(&case3_with(&[]).unwrap(), &|| {}).unwrap();
    let free_ddq5 = max_abs(&csv_column(&free, "ddq5"));
    println!("Case 3 without a limit: max |ddq5| = {free_ddq5} rad/s²");
    // A limit the SQP reaches: the output keeps it, checked on the CSV's ddq5.
    let a5 = 0.0089;
    assert!(free_ddq5 > a5 * 1.05, "the limit must bind: {free_ddq5}");
    let run = match plan::run(&case3_acceleration(a5, 100.0), &|| {}) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    };
    let got = max_abs(&csv_column(&run, "ddq5"));
    println!(
        "limit {a5}: plans, max |ddq5| = {got}, cost {}",
        run.resolution.costs.total
    );
    assert!(got <= a5 * (1.0 + 1e-6), "{got}");
    // A tighter limit: it plans within it, or the error names joint 5, the acceleration
    // needed and allowed, and a duration; that duration then plans within the limit.
    let a5 = 0.008;
    let duration = match plan::run(&case3_acceleration(a5, 100.0), &|| {}) {
        Ok(r) => {
            let got = max_abs(&csv_column(&r, "ddq5"));
            assert!(got <= a5 * (1.0 + 1e-6), "{got}");
            println!("limit {a5}: plans, max |ddq5| = {got}");
            return;
        }
        Err(e) => {
            let msg = e.to_string();
            println!("{msg}");
            let Error::Config {
                key, reason, line, ..
            } = &e
            else {
                panic!("{msg}");
            };
            assert_eq!(key, "constraints.max_joint_acceleration");
            assert!(line.is_none()); // raised after validation: no line
            assert!(reason.starts_with("joint 5 needs "), "{msg}");
            let needed = number_after(reason, "joint 5 needs ");
            assert!(
                reason.contains(&format!("over its limit {a5} rad/s²")),
                "{msg}"
            );
            assert!((needed - free_ddq5).abs() < 1e-4, "{needed} vs {free_ddq5}");
            let duration = number_after(reason, "over a duration of at least ");
            // Accelerations scale with 1/T²: T = 100·√(needed / allowed).
            assert!(
                (duration - 100.0 * (free_ddq5 / a5).sqrt()).abs() < 1e-3,
                "{msg}"
            );
            duration
        }
    };
    let run = match plan::run(&case3_acceleration(a5, duration + 1e-3), &|| {}) {
        Ok(r) => r,
        Err(e) => panic!("over {duration} s: {e}"),
    };
    let got = max_abs(&csv_column(&run, "ddq5"));
    println!("over {duration} s: max |ddq5| = {got}");
    assert!(got <= a5 * (1.0 + 1e-6), "{got}");
}

#[test]
fn max_joint_acceleration_takes_a_number_or_seven_and_bad_input_names_the_key_and_line() {
    let with = |v: &str| {
        let text = case3_text().replace(ACC_LINE, &format!("max_joint_acceleration = {v} #"));
        let line = text
            .lines()
            .position(|l| l.starts_with("max_joint_acceleration = "))
            .unwrap()
            + 1;
        (RawConfig::parse(&text).and_then(RawConfig::validate), line)
    };
    let acc = |v: &str| with(v).0.unwrap().settings.qp.max_joint_acceleration;
    assert_eq!(acc("0.5"), Some([0.5; 7]));
    assert_eq!(
        acc("[1, 2, 3, 4, 5, 6, inf]"),
        Some([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, f64::INFINITY])
    );
    for (bad, key, what) in [
        (
            "[1, 2, 3, 4, 5, 6]",
            "constraints.max_joint_acceleration",
            "7 numbers",
        ),
        (
            "\"fast\"",
            "constraints.max_joint_acceleration",
            "7 numbers",
        ),
        ("true", "constraints.max_joint_acceleration", "rad/s²"),
        (
            "[1, 2, 3, 4, -5, 6, 7]",
            "constraints.max_joint_acceleration[4] = -5",
            "must be > 0",
        ),
        (
            "nan",
            "constraints.max_joint_acceleration[0] = NaN",
            "must be > 0",
        ),
        (
            "[1, 2, 0, 4, 5, 6, 7]",
            "constraints.max_joint_acceleration[2] = 0",
            "must be > 0",
        ),
    ] {
        let (r, line) = with(bad);
        let e = r.unwrap_err().to_string();
        assert!(e.contains(key) && e.contains(what), "{bad}: {e}");
        assert!(
            e.contains(&format!("line {line}: ")),
            "{bad}: line {line}: {e}"
        );
    }
    // Not with the online method (it does not enforce it).
    let text = case3_text()
        .replace(ACC_LINE, "max_joint_acceleration = 1.0 #")
        .replace("method = \"position\"", "method = \"online\"");
    let e = RawConfig::parse(&text)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("max_joint_acceleration") && e.contains("online"),
        "{e}"
    );
}
