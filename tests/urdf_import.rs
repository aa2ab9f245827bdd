//! URDF import: a URDF with odd link frames imports and its FK (read independently by the
//! `k` crate) is the robot's; export → import is the identity; broken topologies are refused
//! naming the pair of axes.

use crate::robot::random_robot;
use crate::util::rng;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use redres::config::RobotSpec;
use redres::robot::Robot;
use redres::urdf_import::{import_urdf, import_urdf_toml, Defect, UrdfImportError};
use redres::{urdf, JointLimit, Joints, Pose, Sign};
use std::f64::consts::PI;
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn read(name: &str) -> String {
    std::fs::read_to_string(data(name)).unwrap()
}

/// k's serial chain ending at `end_joint`, from a URDF text (through a temporary file).
fn k_chain(text: &str, end_joint: &str, tag: &str) -> k::SerialChain<f64> {
    let path = std::env::temp_dir().join(format!("redres-imp-{tag}-{}.urdf", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let chain = k::Chain::<f64>::from_urdf_file(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    k::SerialChain::from_end(chain.find(end_joint).unwrap())
}

/// k's end pose (metres → mm; nalgebra 0.30 → 0.35 by components); limits not applied.
fn k_pose(chain: &k::SerialChain<f64>, q: &Joints) -> Pose {
    chain.set_joint_positions_unchecked(&q.to_array());
    let t = chain.end_transform();
    let r = t.rotation.to_rotation_matrix();
    let m = Matrix3::from_fn(|i, j| r[(i, j)]);
    let p = t.translation.vector;
    Pose::try_from_matrix(m, Vector3::new(p[0], p[1], p[2]) * 1000.0).unwrap()
}

fn max_fk_diff(robot: &Robot, chain: &k::SerialChain<f64>, n: usize, seed: u64) -> (f64, f64) {
    let mut g = rng(seed);
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let q = Joints::try_new(std::array::from_fn(|_| g.gen_range(-2.0 * PI..2.0 * PI))).unwrap();
        let ours = robot.fk(&q).tcp;
        let theirs = k_pose(chain, &q);
        pos = pos.max(ours.position_error(&theirs));
        rot = rot.max(ours.rotation_error(&theirs));
    }
    (pos, rot)
}

/// Two robots equal up to round-off (offsets compared mod 2π only if `exact_offsets` is off).
fn assert_same_robot(a: &Robot, b: &Robot, tol: f64) {
    let (ga, gb) = (a.arm().geometry().as_array(), b.arm().geometry().as_array());
    for i in 0..4 {
        assert!(
            (ga[i] - gb[i]).abs() <= tol * ga[i],
            "d{}: {} vs {}",
            i + 1,
            ga[i],
            gb[i]
        );
    }
    for (i, (ma, mb)) in a.joint_maps().iter().zip(b.joint_maps()).enumerate() {
        assert_eq!(
            ma.direction(),
            mb.direction(),
            "direction of joint {}",
            i + 1
        );
        assert!(
            (ma.offset() - mb.offset()).abs() <= tol,
            "offset {}: {} vs {}",
            i + 1,
            ma.offset(),
            mb.offset()
        );
    }
    assert_eq!(a.limits(), b.limits());
    for (pa, pb, what) in [(a.base(), b.base(), "base"), (a.tool(), b.tool(), "tool")] {
        let (dp, dr) = (pa.position_error(pb), pa.rotation_error(pb));
        assert!(
            dp <= tol * 1e3 && dr <= tol,
            "{what}: {dp:e} mm, {dr:e} rad"
        );
    }
}

#[test]
fn odd_frames_urdf_imports_and_its_fk_is_the_robots() {
    let text = read("paper_odd_frames.urdf");
    // Two leaves (the tool and a sensor): the tip must be named.
    let e = import_urdf(&text, None, None).unwrap_err();
    assert!(
        matches!(e, UrdfImportError::Ambiguous { flag: "tip", .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("sensor") && e.to_string().contains("flange_tool"),
        "{e}"
    );
    let imp = import_urdf(&text, None, Some("flange_tool")).unwrap();
    println!(
        "odd-frames URDF self-check: {:e} mm, {:e} rad",
        imp.self_check_position_mm, imp.self_check_rotation_rad
    );
    let robot = &imp.robot;
    assert_eq!(imp.joint_names, ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]);
    // The intrinsic lengths are the paper's (d1 is where the base link's origin projects on
    // axis 1: not intrinsic, see the module docs of `urdf_import`).
    let g = robot.arm().geometry();
    for (got, want) in [(g.d2(), 20.0), (g.d3(), 30.0), (g.d4(), 20.0)] {
        assert!((got - want).abs() < 1e-9, "{got} vs {want}");
    }
    // Joints 3 and 6 are written reversed; joint 4's and 7's axes as general vectors.
    let dirs: Vec<i8> = robot
        .joint_maps()
        .iter()
        .map(|m| m.direction().as_i8())
        .collect();
    assert_eq!(dirs, [1, 1, -1, 1, 1, -1, 1]);
    let lim = robot.limits();
    assert!(
        lim[2].is_none() && lim[5].is_none(),
        "3 and 6 are continuous"
    );
    assert_eq!(
        lim[0].map(|l| (l.min(), l.max())),
        Some((-2.0 * PI, 2.0 * PI))
    );
    assert_eq!(lim[3].map(|l| (l.min(), l.max())), Some((-3.2, 3.2)));
    // Independent FK: k reads the same file.
    let chain = k_chain(&text, "tool_joint", "odd");
    assert_eq!(chain.dof(), 7);
    let (pos, rot) = max_fk_diff(robot, &chain, 2000, 201);
    println!("odd-frames URDF: k FK vs imported robot FK over 2000 joint vectors: {pos:e} mm, {rot:e} rad");
    assert!(
        pos <= 1e-6 && rot <= 1e-9,
        "{pos:e} mm (1e-9 m), {rot:e} rad"
    );
    // And IK on the imported robot puts k's tool where it was asked.
    let mut g = rng(202);
    let mut worst = 0.0f64;
    for _ in 0..500 {
        let q = Joints::try_new(std::array::from_fn(|_| g.gen_range(-PI..PI))).unwrap();
        let tcp = k_pose(&chain, &q);
        let Ok(r) = robot.recover(&q) else { continue };
        for sol in robot.ik_all(&tcp, r.phi, None).unwrap() {
            let back = k_pose(&chain, &sol.joints);
            worst = worst
                .max(back.position_error(&tcp) * 1e-3 / 1e-9)
                .max(back.rotation_error(&tcp) / 1e-9);
        }
    }
    assert!(
        worst <= 1.0,
        "IK solutions off by {worst:e} × tolerance in k's FK"
    );
}

#[test]
fn import_export_import_is_the_identity() {
    let text = read("paper_odd_frames.urdf");
    let r1 = import_urdf(&text, None, Some("flange_tool")).unwrap().robot;
    let r2 = import_urdf(&urdf::robot_to_urdf(&r1), None, None)
        .unwrap()
        .robot;
    assert_same_robot(&r1, &r2, 1e-12);
    let r3 = import_urdf(&urdf::robot_to_urdf(&r2), None, None)
        .unwrap()
        .robot;
    assert_same_robot(&r2, &r3, 1e-12);
    // Random robots with random limits (some continuous, some beyond ±π): export → import.
    let mut g = rng(203);
    for i in 0..100 {
        let lim: [Option<JointLimit>; 7] = std::array::from_fn(|j| {
            g.gen_bool(0.6).then(|| {
                let lo = g.gen_range(-7.0..0.0);
                JointLimit::new_any(j + 1, lo, lo + g.gen_range(0.1..12.0)).unwrap()
            })
        });
        let robot = random_robot(&mut g).with_limits(lim);
        let text = urdf::robot_to_urdf(&robot);
        let back = import_urdf(&text, None, None).unwrap().robot;
        assert_same_robot(&robot, &back, 1e-12);
        if i < 10 {
            // The exported file itself, read by k, has the robot's FK.
            let chain = k_chain(&text, urdf::TOOL_JOINT, &format!("rnd{i}"));
            let (pos, rot) = max_fk_diff(&robot, &chain, 200, 204 + i);
            assert!(
                pos <= 1e-6 && rot <= 1e-9,
                "robot {i}: {pos:e} mm, {rot:e} rad"
            );
        }
    }
}

#[test]
fn broken_topologies_are_refused_naming_the_pair() {
    let cases = [
        (
            "broken_axes_3_4.urdf",
            3,
            4,
            Defect::NotParallel,
            0.12,
            "axes 3 and 4 are not parallel: 1.200e-1 rad",
        ),
        (
            "broken_axes_1_2.urdf",
            1,
            2,
            Defect::DoNotIntersect,
            5.0,
            "axes 1 and 2 do not intersect",
        ),
        (
            "broken_axes_2_4.urdf",
            2,
            4,
            Defect::OffsetAlongAxes,
            3.0,
            "axes 2 and 4 have an offset along them",
        ),
        (
            "broken_axes_5_7.urdf",
            5,
            7,
            Defect::NotConcurrent,
            2.0,
            "axes 5 and 7 do not meet axis 6 at one point",
        ),
    ];
    for (file, a, b, defect, amount, text) in cases {
        let e = import_urdf(&read(file), None, None).unwrap_err();
        println!("{file}: {e}");
        assert!(e.to_string().contains(text), "{file}: {e}");
        match e {
            UrdfImportError::Topology {
                first,
                second,
                defect: d,
                amount: x,
            } => {
                assert_eq!((first, second, d), (a, b, defect), "{file}");
                assert!(
                    (x - amount).abs() < 1e-9 * amount.max(1.0),
                    "{file}: {x} vs {amount}"
                );
            }
            other => panic!("{file}: {other}"),
        }
    }
}

#[test]
fn other_urdf_errors_name_what_and_where() {
    let plain = urdf::robot_to_urdf(&Robot::paper());
    let prismatic = plain.replacen(
        "name=\"joint4\" type=\"continuous\"",
        "name=\"joint4\" type=\"prismatic\"",
        1,
    );
    let e = import_urdf(&prismatic, None, None).unwrap_err().to_string();
    assert!(e.contains("joint4") && e.contains("prismatic"), "{e}");
    let e = import_urdf(&plain, None, Some("link6"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("6 revolute/continuous joints"), "{e}");
    let e = import_urdf(&plain, None, Some("nowhere"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no link named 'nowhere'"), "{e}");
    let e = import_urdf(&plain, Some("link3"), Some("link1"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not below"), "{e}");
    let e = import_urdf("<robot name=", None, None)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("URDF:"), "{e}");
    let zero_axis = plain.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    let e = import_urdf(&zero_axis, None, None).unwrap_err().to_string();
    assert!(e.contains("joint1") && e.contains("axis"), "{e}");
}

#[test]
fn import_urdf_toml_reads_back_as_the_imported_robot() {
    #[derive(serde::Deserialize)]
    struct File {
        robot: RobotSpec,
    }
    let text = read("paper_odd_frames.urdf");
    let toml_text = import_urdf_toml(&text, None, Some("flange_tool")).unwrap();
    println!("{toml_text}");
    for key in [
        "[robot]",
        "geometry = ",
        "base = ",
        "tool = ",
        "joint_offsets = ",
        "joint_directions = [1, 1, -1, 1, 1, -1, 1]",
        "\"continuous\"",
    ] {
        assert!(toml_text.contains(key), "{key} missing in\n{toml_text}");
    }
    let back: File = toml::from_str(&toml_text).unwrap();
    let robot = back.robot.to_robot().unwrap();
    let imported = import_urdf(&text, None, Some("flange_tool")).unwrap().robot;
    assert_same_robot(&imported, &robot, 1e-13);
    assert_eq!(robot.joint_maps()[2].direction(), Sign::Neg);
}

#[test]
fn the_arm_exporters_urdf_imports_as_the_paper_robot() {
    // `urdf::to_urdf(&Arm)` writes link i = D-H frame i, base_link = frame 0, tip = W: the
    // import rules must give back identity base and tool, zero offsets, directions +1.
    let arm = redres::Arm::new(redres::Geometry::new(12.0, 25.0, 25.0, 40.0).unwrap());
    let imp = import_urdf(&urdf::to_urdf(&arm), None, None).unwrap();
    assert_eq!(imp.tip_link, urdf::TIP_LINK);
    let want = Robot::new(*arm.geometry()).with_limits(std::array::from_fn(|j| {
        Some(JointLimit::new_any(j + 1, -PI, PI).unwrap())
    }));
    assert_same_robot(&want, &imp.robot, 1e-14);
}

/// The paper robot's URDF with one number of one joint origin changed by `delta`.
fn perturbed(joint: usize, field: usize, delta: f64) -> String {
    let text = urdf::robot_to_urdf(&Robot::paper());
    let tag = format!("<joint name=\"joint{joint}\"");
    let start = text.find(&tag).unwrap();
    let o = start + text[start..].find("<origin xyz=\"").unwrap();
    let end = o + text[o..].find("/>").unwrap();
    let origin = &text[o..end];
    let nums: Vec<f64> = origin
        .split('"')
        .filter(|s| {
            s.chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit() || c == '-')
        })
        .flat_map(|s| {
            s.split(' ')
                .map(|x| x.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    let mut n = nums.clone();
    n[field] += delta;
    let new = format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"",
        n[0], n[1], n[2], n[3], n[4], n[5]
    );
    format!("{}{}{}", &text[..o], new, &text[end..])
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Any small change to any joint origin: the import either refuses (naming a pair of
    /// axes, or the self-check) or gives a robot whose FK is the URDF's as k reads it.
    #[test]
    fn perturbed_urdfs_are_refused_or_exact(
        joint in 1usize..=7, field in 0usize..6, exp in -13.0f64..-2.0, neg: bool
    ) {
        let delta = if neg { -(10f64.powf(exp)) } else { 10f64.powf(exp) };
        let text = perturbed(joint, field, delta);
        match import_urdf(&text, None, None) {
            Ok(imp) => {
                let chain = k_chain(&text, urdf::TOOL_JOINT, &format!("p{joint}{field}"));
                let (pos, rot) = max_fk_diff(&imp.robot, &chain, 100, 300);
                proptest::prop_assert!(pos <= 1e-6 && rot <= 1e-9, "{pos:e} mm, {rot:e} rad");
            }
            Err(UrdfImportError::Topology { .. }) | Err(UrdfImportError::SelfCheck { .. }) => {}
            Err(other) => proptest::prop_assert!(false, "unexpected error {other}"),
        }
    }
}
