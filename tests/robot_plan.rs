//! The robot model wired through configs, the resolver, the figures and the CLI (issue 10):
//! continuous joints in every output, limits beyond ±π, 6- or 12-number waypoints, tool
//! and base frames, `--robot`, `fk` wrist, `ik --seed`, `import-urdf` and `urdf --robot`.

use crate::cli::{assert_one_line_error, json_of, redres};
use crate::util::rng;
use rand::Rng;
use redres::config::{self, RawConfig};
use redres::ik::Sign;
use redres::robot::Robot;
use redres::trajectory::Sample;
use redres::{plan, resolver, Joints, Pose};
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

fn config_text(name: &str) -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .join(name),
    )
    .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("robot_plan");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Case 3 with `limits = …` in its `[robot]` table (`None`: the file as it is).
fn case3_with_limits(limits: Option<&str>) -> config::Plan {
    let mut text = config_text("case3.toml");
    if let Some(l) = limits {
        text = text.replace(
            "# limits = [[-3.1416, 3.1416], ...]",
            &format!("limits = {l}\n#"),
        );
        assert!(text.contains(l));
    }
    RawConfig::parse(&text).unwrap().validate().unwrap()
}

fn all7(l: &str) -> String {
    format!("[{}]", [l; 7].join(", "))
}

/// The largest |Δq| between samples over all joints.
fn max_step(res: &resolver::Resolution) -> f64 {
    res.samples
        .windows(2)
        .flat_map(|w| (0..7).map(move |j| (w[1].joints[j] - w[0].joints[j]).abs()))
        .fold(0.0, f64::max)
}

/// The joint-angle figure draws the numbers of `trajectory.csv`, to the bit.
fn assert_figure_is_the_csv(run: &plan::PlanResult) {
    let res = &run.resolution;
    let csv = plan::trajectory_csv(run);
    let (angles, _) = redres::plot::figures::joint_charts("t", res, &[]);
    assert_eq!(angles.series.len(), 7);
    for (i, line) in csv.lines().skip(1).enumerate() {
        let cols: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        for j in 0..7 {
            let (t, q) = angles.series[j].points[i];
            assert_eq!(t.to_bits(), cols[0].to_bits());
            assert_eq!(q.to_bits(), cols[2 + j].to_bits(), "sample {i}, q{}", j + 1);
        }
    }
}

#[test]
fn case3_is_continuous_with_no_limits_with_two_pi_limits_and_with_3_2_rad() {
    let free = plan::run(&case3_with_limits(None), &|| {}).unwrap();
    // The wrapped model angle q5 jumps by 2π twice (samples 272 and 333); the CSV does not.
    let model = {
        let p = case3_with_limits(None);
        resolver::resolve_model(&p.robot.model_arm(), &free.samples, &p.settings, &|| {}).unwrap()
    };
    assert!(max_step(&model) > 6.0, "the wrapped path jumps");
    let cases = [
        ("none", None),
        ("±2π", Some(all7("[-6.283185307179586, 6.283185307179586]"))),
        ("±3.2", Some(all7("[-3.2, 3.2]"))),
    ];
    for (what, limits) in &cases {
        let p = case3_with_limits(limits.as_deref());
        let run = plan::run(&p, &|| {}).unwrap();
        let step = max_step(&run.resolution);
        println!("Case 3, limits {what}: max |Δq| per sample {step:.4} rad");
        assert!(step < 0.2, "limits {what}: max |Δq| {step}");
        assert!(run.resolution.verification.max_pos_err < 1e-9);
        assert_figure_is_the_csv(&run);
        // Every angle within the limits as written.
        for s in &run.resolution.samples {
            assert_eq!(
                p.robot.limit_violation(&Joints::try_new(s.joints).unwrap()),
                None
            );
        }
        // The same physical path as the unlimited one.
        for (a, b) in run.resolution.samples.iter().zip(&free.resolution.samples) {
            let q = Joints::try_new(a.joints).unwrap();
            assert!(q.max_angle_diff(&Joints::try_new(b.joints).unwrap()) < 1e-9);
        }
    }
    // ±3.14159 cannot hold q5's continuous path: an error naming the sample and the joint.
    let p = case3_with_limits(Some(&all7("[-3.14159, 3.14159]")));
    let e = plan::run(&p, &|| {}).unwrap_err().to_string();
    assert!(e.contains("joint 5") || e.contains("joint limits"), "{e}");
    println!("limits ±3.14159: {e}");
}

#[test]
fn a_shifted_limit_past_pi_is_enforced_on_the_continuous_angle() {
    // q5 of Case 3 runs continuously through +π; a limit [0.5, 4.5] holds that path and
    // excludes its wrapped negative angles, which only the right representative admits.
    let free = plan::run(&case3_with_limits(None), &|| {}).unwrap();
    let (lo, hi) = free
        .resolution
        .samples
        .iter()
        .map(|s| s.joints[4])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    println!("Case 3 q5 in [{lo:.3}, {hi:.3}]");
    assert!(hi > PI, "q5 passes π");
    let mut l = vec!["\"continuous\"".to_string(); 7];
    l[4] = format!("[{}, {}]", lo - 0.01, hi + 0.01);
    let p = case3_with_limits(Some(&format!("[{}]", l.join(", "))));
    let run = plan::run(&p, &|| {}).unwrap();
    for s in &run.resolution.samples {
        assert!(s.joints[4] >= lo - 0.01 && s.joints[4] <= hi + 0.01);
    }
    // The limit holds the free path, so it changes nothing: the QP's limit rows are
    // measured on the representative within [lo, hi] (on the wrapped angle, q5 ≈ −3.1
    // would read as 2.8 rad below the limit and make the QP infeasible).
    assert_eq!(
        run.resolution.qp().unwrap().stop,
        free.resolution.qp().unwrap().stop
    );
    let mut worst: f64 = 0.0;
    for (a, b) in run.resolution.samples.iter().zip(&free.resolution.samples) {
        for j in 0..7 {
            worst = worst.max((a.joints[j] - b.joints[j]).abs());
        }
    }
    let (c, c0) = (run.resolution.costs.total, free.resolution.costs.total);
    println!(
        "shifted limit [{:.3}, {:.3}] on q5: joints differ from the free plan by {worst:.2e} rad, cost {c} vs {c0}",
        lo - 0.01,
        hi + 0.01
    );
    // The grid excludes the cells beyond the limit, so the DP's intervals (and the SQP's
    // local optimum) may move a little; the cost is the free plan's to 1e-6.
    assert!((c - c0).abs() <= 1e-6 * c0.abs(), "cost {c} vs {c0}");
    assert!(worst < 1e-3, "{worst}");
}

fn case1_with_waypoint(w: &str) -> redres::Result<config::Plan> {
    let text = config_text("case1.toml");
    let old = "[40.0, 10.0, 10.0, 0.0, 0.0, 0.0],  # X_ef";
    assert!(text.contains(old));
    RawConfig::parse(&text.replace(old, &format!("{w},  # X_ef"))).and_then(RawConfig::validate)
}

#[test]
fn waypoints_have_6_or_12_numbers() {
    let e = case1_with_waypoint("[40.0, 10.0, 10.0, 0.0, 0.0, 0.0, 0.5]")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("trajectory.waypoints[1]") && e.contains("7 numbers"),
        "{e}"
    );
    assert!(e.contains("line "), "{e}");
    // The 12-number twin of X_ef with a non-trivial rotation: the same path.
    let six = [40.0, 10.0, 10.0, 0.3, -0.2, 0.9];
    let pose = Pose::from_xyz_rpy(six).unwrap();
    let r = pose.rotation();
    let mut twelve: Vec<String> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| format!("{:?}", r[(i, j)]))
        .collect();
    twelve.extend(["40.0", "10.0", "10.0"].map(String::from));
    let a = case1_with_waypoint(&format!("{six:?}")).unwrap();
    let b = case1_with_waypoint(&format!("[{}]", twelve.join(", "))).unwrap();
    let (ra, rb) = (
        plan::run(&a, &|| {}).unwrap(),
        plan::run(&b, &|| {}).unwrap(),
    );
    let mut worst: f64 = 0.0;
    for (x, y) in ra.resolution.samples.iter().zip(&rb.resolution.samples) {
        for j in 0..7 {
            worst = worst.max((x.joints[j] - y.joints[j]).abs());
        }
    }
    println!("12- vs 6-number waypoint: largest joint difference {worst:.2e} rad");
    assert!(worst < 1e-9, "{worst}");
    // Not a rotation: refused, naming the waypoint.
    let bad = "[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.1, 40.0, 10.0, 10.0]";
    let e = case1_with_waypoint(bad).unwrap_err().to_string();
    assert!(
        e.contains("trajectory.waypoints[1]") && e.contains("rotation"),
        "{e}"
    );
}

fn odd_robot() -> Robot {
    Robot::paper()
        .with_base(Pose::from_xyz_rpy([100.0, -20.0, 30.0, 0.2, -0.1, 0.7]).unwrap())
        .with_tool(Pose::from_xyz_rpy([1.0, -2.0, 5.0, 0.3, 0.2, -0.4]).unwrap())
        .with_joint_offsets([0.3, -0.5, 1.0, 0.2, -2.0, 0.1, 3.0])
        .unwrap()
        .with_joint_directions([
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
            Sign::Neg,
        ])
}

#[test]
fn tool_and_base_frames_resolve_the_model_path_and_track_the_tcp() {
    let p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml")).unwrap();
    let wrist = p.trajectory.sample(p.samples).unwrap();
    let robot = odd_robot();
    // The TCP samples whose wrist poses are Case 1's.
    let tcp: Vec<Sample> = wrist
        .iter()
        .map(|s| {
            let pose = robot.tcp_pose(&s.pose);
            Sample {
                xyz_rpy: pose.to_xyz_rpy(),
                pose,
                ..*s
            }
        })
        .collect();
    let model = resolver::resolve_model(robot.arm(), &wrist, &p.settings, &|| {}).unwrap();
    let res = resolver::resolve(&robot, &tcp, &p.settings, &|| {}).unwrap();
    assert!(
        res.verification.max_pos_err < 1e-9,
        "{:?}",
        res.verification
    );
    assert!(res.verification.max_rot_err < 1e-9);
    let mut worst: f64 = 0.0;
    for (u, m) in res.samples.iter().zip(&model.samples) {
        let q = Joints::try_new(u.joints).unwrap();
        let theta = robot.to_model(&q);
        worst = worst.max(theta.max_angle_diff(&Joints::try_new(m.joints).unwrap()));
    }
    // The reported errors are the TCP's.
    for (s, planned) in res.samples.iter().zip(&tcp) {
        let q = Joints::try_new(s.joints).unwrap();
        let e = robot.fk(&q).tcp.position_error(&planned.pose);
        assert_eq!(e.to_bits(), s.pos_err.to_bits());
    }
    println!("robot vs model resolution: largest model-joint difference {worst:.2e} rad");
    assert!(worst < 1e-7, "{worst}");
    assert!(max_step(&res) < 0.2);
}

#[test]
fn wrist_sample_twist_is_the_derivative_of_the_wrist_pose() {
    let p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    let robot = odd_robot();
    let samples = p.trajectory.sample(4001).unwrap();
    let w: Vec<Sample> = samples
        .iter()
        .map(|s| resolver::wrist_sample(&robot, s))
        .collect();
    let mut worst: f64 = 0.0;
    for i in (1..w.len() - 1).step_by(97) {
        let dt = w[i + 1].t - w[i - 1].t;
        let v = (w[i + 1].pose.position() - w[i - 1].pose.position()) / dt;
        let dr = w[i + 1].pose.rotation() * w[i - 1].pose.rotation().transpose();
        let om = nalgebra::Rotation3::from_matrix_unchecked(dr).scaled_axis() / dt;
        for c in 0..3 {
            worst = worst
                .max((v[c] - w[i].linear_velocity[c]).abs() / (1.0 + v[c].abs()))
                .max((om[c] - w[i].angular_velocity[c]).abs() / (1.0 + om[c].abs()));
        }
    }
    println!("wrist twist vs central differences: worst relative error {worst:.2e}");
    assert!(worst < 1e-4, "{worst}");
}

const ROBOT_TOML: &str = r#"
[robot]
geometry = [10.0, 20.0, 30.0, 20.0]
base = [100.0, -20.0, 30.0, 0.2, -0.1, 0.7]
tool = [1.0, -2.0, 5.0, 0.3, 0.2, -0.4]
joint_offsets = [0.3, -0.5, 1.0, 0.2, -2.0, 0.1, 3.0]
joint_directions = [1, -1, 1, -1, 1, 1, -1]
limits = [[-6.283185307179586, 6.283185307179586], [-2.0, 2.0], "continuous", [-3.2, 3.2], "continuous", "continuous", [0.5, 1.0]]
"#;

fn robot_file() -> (PathBuf, Robot) {
    let path = tmp("robot.toml");
    std::fs::write(&path, ROBOT_TOML).unwrap();
    (path.clone(), config::load_robot(&path).unwrap())
}

fn arr(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn csv(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn cli_fk_with_a_robot_gives_the_tcp_and_the_wrist_in_the_world() {
    let (path, robot) = robot_file();
    let q = [0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.7];
    let p = path.to_str().unwrap();
    let out = json_of(&redres(&[
        "fk",
        "--robot",
        p,
        "--joints",
        &csv(&q),
        "--json",
    ]));
    let f = robot.fk(&Joints::try_new(q).unwrap());
    let pos = arr(&out["position"]);
    let wrist = arr(&out["wrist"]["position"]);
    for c in 0..3 {
        assert_eq!(pos[c], f.tcp.position()[c]);
        assert_eq!(wrist[c], f.wrist.position()[c]);
    }
    let lever = (f.tcp.position() - f.wrist.position()).norm();
    assert!(
        (lever - (1.0f64 + 4.0 + 25.0).sqrt()).abs() < 1e-12,
        "{lever}"
    );
    assert!(out["jacobian_tcp"].is_array() && out["wrist"]["rpy"].is_array());
    // --robot and --geometry together: one line.
    let out = redres(&[
        "fk",
        "--robot",
        p,
        "--geometry",
        "10,20,30,20",
        "--joints",
        &csv(&q),
    ]);
    assert_one_line_error(&out, "cannot be used with");
    // A bad robot file: the key and its line.
    let bad = tmp("bad_robot.toml");
    std::fs::write(&bad, ROBOT_TOML.replace("[0.5, 1.0]", "[1.0, 0.5]")).unwrap();
    let out = redres(&["fk", "--robot", bad.to_str().unwrap(), "--joints", &csv(&q)]);
    assert_one_line_error(&out, "robot.limits[6]");
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 8"));
    // Every command takes --robot.
    for cmd in ["fk", "ik", "singular", "plan", "urdf"] {
        let help = String::from_utf8_lossy(&redres(&[cmd, "--help"]).stdout).into_owned();
        assert!(help.contains("--robot"), "{cmd} --help has no --robot");
    }
}

#[test]
fn cli_ik_returns_the_representative_near_the_seed_and_names_a_joint_outside() {
    let (path, robot) = robot_file();
    let p = path.to_str().unwrap();
    // q1 = 4 (beyond π, within ±2π) and q7 = 0.7 (within [0.5, 1]).
    let q = Joints::try_new([4.0, -0.4, 0.9, 0.2, -1.0, 0.8, 0.7]).unwrap();
    let r = robot.recover(&q).unwrap();
    let pose = r.tcp.to_xyz_rpy();
    let b = r.branch.to_ints();
    let branch = format!("{},{},{}", b[0], b[1], b[2]);
    let ik = |seed: Option<&str>| {
        let (pose, phi) = (csv(&pose), format!("{:?}", r.phi));
        let mut args = vec![
            "ik", "--robot", p, "--pose", &pose, "--phi", &phi, "--branch", &branch, "--json",
        ];
        if let Some(s) = seed {
            args.extend(["--seed", s]);
        }
        let out = json_of(&redres(&args));
        out["solutions"][0].clone()
    };
    let near0 = ik(None);
    assert_eq!(near0["within_limits"], true);
    let j = arr(&near0["joints"]);
    assert!((j[0] - (4.0 - TAU)).abs() < 1e-9, "{j:?}");
    let seeded = ik(Some("4,0,0,0,0,0,0"));
    let j = arr(&seeded["joints"]);
    assert!((j[0] - 4.0).abs() < 1e-9, "{j:?}");
    for k in 1..7 {
        assert!(
            (j[k] - q.as_vector()[k]).abs() < 1e-9,
            "joint {}: {j:?}",
            k + 1
        );
    }
    // q7 = 2 is outside [0.5, 1] whatever the representative.
    let q = Joints::try_new([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 2.0]).unwrap();
    let r = robot.recover(&q).unwrap();
    let b = r.branch.to_ints();
    let out = json_of(&redres(&[
        "ik",
        "--robot",
        p,
        "--pose",
        &csv(&r.tcp.to_xyz_rpy()),
        "--phi",
        &format!("{:?}", r.phi),
        "--branch",
        &format!("{},{},{}", b[0], b[1], b[2]),
        "--json",
    ]));
    let s = &out["solutions"][0];
    assert_eq!(s["within_limits"], false);
    assert_eq!(s["outside_limits_joint"], 7);
}

fn fk_agree(a: &Robot, b: &Robot) -> f64 {
    let mut r = rng(10);
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        let q = Joints::try_new(std::array::from_fn(|_| r.gen_range(-2.0 * PI..2.0 * PI))).unwrap();
        let (fa, fb) = (a.fk(&q).tcp, b.fk(&q).tcp);
        worst = worst
            .max(fa.position_error(&fb))
            .max(fa.rotation_error(&fb));
    }
    worst
}

#[test]
fn cli_import_urdf_and_urdf_export_give_the_same_robot_back() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let odd = data.join("paper_odd_frames.urdf");
    let out = redres(&[
        "import-urdf",
        odd.to_str().unwrap(),
        "--tip-link",
        "flange_tool",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let toml1 = String::from_utf8(out.stdout).unwrap();
    let r1 = config::parse_robot(&toml1).unwrap();
    let lib = redres::urdf_import::import_urdf(
        &std::fs::read_to_string(&odd).unwrap(),
        None,
        Some("flange_tool"),
    )
    .unwrap()
    .robot;
    assert!(fk_agree(&r1, &lib) < 1e-9);
    // Export with --robot, import again: the same robot.
    let f1 = tmp("imported.toml");
    std::fs::write(&f1, &toml1).unwrap();
    let out = redres(&["urdf", "--robot", f1.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let urdf = tmp("exported.urdf");
    std::fs::write(&urdf, &out.stdout).unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("type=\"continuous\""),
        "continuous joints exported"
    );
    let out = redres(&["import-urdf", urdf.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r2 = config::parse_robot(&String::from_utf8(out.stdout).unwrap()).unwrap();
    let worst = fk_agree(&r1, &r2);
    println!("import → export → import: FK differs by {worst:.2e}");
    assert!(worst < 1e-9);
    assert_eq!(r1.limits(), r2.limits());
    for (a, b) in r1.joint_maps().iter().zip(r2.joint_maps()) {
        assert_eq!(a.direction(), b.direction());
        assert!((a.offset() - b.offset()).abs() < 1e-12);
    }
    // A broken topology: one line naming the pair.
    let out = redres(&[
        "import-urdf",
        data.join("broken_axes_3_4.urdf").to_str().unwrap(),
    ]);
    assert_one_line_error(&out, "axes 3 and 4 are not parallel");
}

#[test]
fn cli_plan_takes_a_robot_file() {
    let (path, _) = robot_file();
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case1.toml");
    let out_dir = tmp("plan_robot");
    // Case 1's TCP poses with this robot's base are out of reach: an error, not a silent plan.
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--robot",
        path.to_str().unwrap(),
        "--no-figures",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    // A robot file with only a tool: the plan runs and tracks the TCP.
    let tool = tmp("tool.toml");
    std::fs::write(&tool, "[robot]\ntool = [0.0, 0.0, 2.0, 0.0, 0.0, 0.0]\n").unwrap();
    let out = redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--robot",
        tool.to_str().unwrap(),
        "--no-figures",
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]);
    let js = json_of(&out);
    assert!(js["verification"]["max_pos_err"].as_f64().unwrap() < 1e-9);
    assert_eq!(js["robot"]["tool"][2], 2.0);
}
