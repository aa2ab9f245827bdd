//! URDF export: loaded by the `k` crate (openrr), its FK must be redres's FK.

use crate::cli::{assert_one_line_error, json_of, redres};
use crate::util::{random_joints, rng};
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use redres::{fk, urdf, Arm, Geometry, JointLimit, Joints, Pose};

/// Load a URDF text with k (through a temporary file, as a ROS tool would).
fn load(text: &str, tag: &str) -> k::SerialChain<f64> {
    let path = std::env::temp_dir().join(format!("redres-{tag}-{}.urdf", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let chain = k::Chain::<f64>::from_urdf_file(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let tip = chain.find(urdf::TIP_JOINT).unwrap();
    k::SerialChain::from_end(tip)
}

/// k's end transform as a redres pose (metres → mm; nalgebra 0.30 → 0.35 by components).
fn k_pose(arm: &k::SerialChain<f64>, q: &Joints) -> Pose {
    arm.set_joint_positions(&q.to_array()).unwrap();
    let t = arm.end_transform();
    let r = t.rotation.to_rotation_matrix();
    let m = Matrix3::from_fn(|i, j| r[(i, j)]);
    let p = t.translation.vector;
    Pose::try_from_matrix(m, Vector3::new(p[0], p[1], p[2]) * 1000.0).unwrap()
}

fn max_errors(arm: &Arm, chain: &k::SerialChain<f64>, n: usize, seed: u64) -> (f64, f64) {
    let mut g = rng(seed);
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let q = random_joints(&mut g);
        let ours = fk::fk(arm, &q);
        let theirs = k_pose(chain, &q);
        pos = pos.max(ours.position_error(&theirs));
        rot = rot.max(ours.rotation_error(&theirs));
    }
    (pos, rot)
}

#[test]
fn urdf_fk_equals_redres_fk_on_random_joints() {
    let arm = Arm::paper();
    let chain = load(&urdf::to_urdf(&arm), "paper");
    assert_eq!(chain.dof(), 7);
    let names: Vec<String> = chain.iter_joints().map(|j| j.name.clone()).collect();
    assert_eq!(names, urdf::JOINT_NAMES);
    let (pos, rot) = max_errors(&arm, &chain, 2000, 11);
    println!("URDF vs redres FK, paper geometry, 2000 joint vectors: max {pos:e} mm, {rot:e} rad");
    assert!(pos <= 1e-9 && rot <= 1e-9, "{pos:e} mm, {rot:e} rad");
    // Other geometries, including d2 = d3 and a long d4.
    let mut g = rng(12);
    for (i, d) in [[10.0, 25.0, 25.0, 20.0], [3.0, 7.5, 11.0, 40.0]]
        .into_iter()
        .chain((0..2).map(|_| std::array::from_fn(|_| g.gen_range(1.0..100.0))))
        .enumerate()
    {
        let arm = Arm::new(Geometry::new(d[0], d[1], d[2], d[3]).unwrap());
        let chain = load(&urdf::to_urdf(&arm), &format!("g{i}"));
        let (pos, rot) = max_errors(&arm, &chain, 500, 20 + i as u64);
        println!("  geometry {d:?}: max {pos:e} mm, {rot:e} rad");
        assert!(pos <= 1e-9 && rot <= 1e-9, "{d:?}: {pos:e} mm, {rot:e} rad");
    }
}

#[test]
fn urdf_carries_the_joint_limits() {
    let lims: [JointLimit; 7] = std::array::from_fn(|j| {
        JointLimit::new(j + 1, -1.0 - j as f64 * 0.1, 0.5 + j as f64 * 0.2).unwrap()
    });
    let arm = Arm::paper().with_limits(lims);
    let chain = load(&urdf::to_urdf(&arm), "limits");
    for (j, joint) in chain.iter_joints().enumerate() {
        let r = joint.limits.unwrap();
        assert_eq!(
            (r.min, r.max),
            (lims[j].min(), lims[j].max()),
            "joint {}",
            j + 1
        );
    }
    // Outside the limits k refuses the position.
    assert!(chain.set_joint_positions(&[2.0; 7]).is_err());
    // Free joints: the whole circle.
    let free = load(&urdf::to_urdf(&Arm::paper()), "free");
    for joint in free.iter_joints() {
        let r = joint.limits.unwrap();
        assert_eq!(
            (r.min, r.max),
            (-std::f64::consts::PI, std::f64::consts::PI)
        );
    }
}

#[test]
fn cli_urdf_writes_the_library_text() {
    let out = redres(&["urdf", "--geometry", "10,25,25,20"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let arm = Arm::new(Geometry::new(10.0, 25.0, 25.0, 20.0).unwrap());
    assert_eq!(String::from_utf8_lossy(&out.stdout), urdf::to_urdf(&arm));
    let limits = "-3,3,-1.5,1.5,-3,3,-2,2,-3,3,-2,2,-3,3";
    let out = redres(&["urdf", &format!("--limits={limits}")]);
    let text = String::from_utf8(out.stdout).unwrap();
    let chain = load(&text, "cli");
    let got: Vec<f64> = chain
        .iter_joints()
        .flat_map(|j| {
            let r = j.limits.unwrap();
            [r.min, r.max]
        })
        .collect();
    let want: Vec<f64> = limits.split(',').map(|s| s.parse().unwrap()).collect();
    assert_eq!(got, want);
    let v = json_of(&redres(&["urdf", "--json"]));
    assert!(v["urdf"].as_str().unwrap().starts_with("<?xml"));
    assert_eq!(v["joints"].as_array().unwrap().len(), 7);
    assert_one_line_error(
        &redres(&["urdf", "--limits", "-1,1,2"]),
        "limits: expected 14",
    );
    assert_one_line_error(
        &redres(&["urdf", "--limits", "1,-1,0,1,0,1,0,1,0,1,0,1,0,1"]),
        "invalid limits for joint 1",
    );
    assert_one_line_error(&redres(&["urdf", "--geometry", "10,-20,30,20"]), "d2");
}
