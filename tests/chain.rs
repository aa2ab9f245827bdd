//! The true chain (issue 21): FK against the `k` crate, the Jacobian against finite
//! differences, φ and the branches on ideal chains against the closed form, and exact IK
//! on random calibrated chains (every joint origin moved by up to 2 mm and 0.01 rad).

use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::chain::{Chain, Transform};
use redres::robot::Robot;
use redres::{Branch, Geometry, Joints, Pose, Sign};
use std::f64::consts::PI;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn random_q(g: &mut ChaCha8Rng) -> [f64; 7] {
    std::array::from_fn(|_| g.gen_range(-PI..PI))
}

/// A random ideal robot on a 0.1–0.3 m arm: links 100–300 mm, a base within 200 mm, a
/// tool within 100 mm, any offsets and directions.
fn random_ideal(g: &mut ChaCha8Rng) -> Robot {
    let d: [f64; 4] = std::array::from_fn(|_| g.gen_range(100.0..300.0));
    let pose = |g: &mut ChaCha8Rng, r: f64| {
        Pose::from_xyz_rpy([
            g.gen_range(-r..r),
            g.gen_range(-r..r),
            g.gen_range(-r..r),
            g.gen_range(-PI..PI),
            g.gen_range(-1.5..1.5),
            g.gen_range(-PI..PI),
        ])
        .unwrap()
    };
    let base = pose(g, 200.0);
    let tool = pose(g, 100.0);
    let offs: [f64; 7] = std::array::from_fn(|_| g.gen_range(-PI..PI));
    let dirs: [Sign; 7] = std::array::from_fn(|_| {
        if g.gen_bool(0.5) {
            Sign::Pos
        } else {
            Sign::Neg
        }
    });
    Robot::new(Geometry::new(d[0], d[1], d[2], d[3]).unwrap())
        .with_base(base)
        .with_tool(tool)
        .with_joint_offsets(offs)
        .unwrap()
        .with_joint_directions(dirs)
}

/// Corrections of every joint origin: a translation of up to `mm` and a rotation of up to
/// `rad` (random directions), as [dx, dy, dz, droll, dpitch, dyaw].
fn random_corrections(g: &mut ChaCha8Rng, mm: f64, rad: f64) -> [[f64; 6]; 7] {
    std::array::from_fn(|_| {
        let dir = |g: &mut ChaCha8Rng| -> Vector3<f64> {
            loop {
                let v = Vector3::new(
                    g.gen_range(-1.0..1.0),
                    g.gen_range(-1.0..1.0),
                    g.gen_range(-1.0..1.0),
                );
                let n = v.norm();
                if n > 0.1 && n <= 1.0 {
                    return v / n;
                }
            }
        };
        let t = dir(g) * g.gen_range(0.0..mm);
        let w = dir(g) * g.gen_range(0.0..rad);
        let r = Rotation3::new(w);
        let (roll, pitch, yaw) = r.euler_angles();
        [t.x, t.y, t.z, roll, pitch, yaw]
    })
}

fn calibrated(seed: u64) -> (Robot, Robot) {
    let mut g = rng(seed);
    let ideal = random_ideal(&mut g);
    let c = random_corrections(&mut g, 2.0, 0.01);
    let cal = ideal.with_corrections(&c).unwrap();
    (ideal, cal)
}

/// k's chain of the same joints (origins by xyz/rpy, axes), FK in mm.
fn k_fk(chain: &Chain, q: &[f64; 7]) -> Pose {
    use k::nalgebra as kn;
    let iso = |t: &Transform| {
        let (xyz, rpy) = t.xyz_rpy();
        kn::Isometry3::from_parts(
            kn::Translation3::new(xyz[0], xyz[1], xyz[2]),
            kn::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
        )
    };
    let mut nodes = Vec::new();
    for (i, j) in chain.joints().iter().enumerate() {
        let a = j.axis();
        let node: k::Node<f64> = k::NodeBuilder::new()
            .name(&format!("j{i}"))
            .origin(iso(j.origin()))
            .joint_type(k::JointType::Rotational {
                axis: kn::Unit::new_normalize(kn::Vector3::new(a[0], a[1], a[2])),
            })
            .into_node();
        nodes.push(node);
    }
    let tip: k::Node<f64> = k::NodeBuilder::new()
        .name("tip")
        .origin(iso(chain.tool()))
        .joint_type(k::JointType::Fixed)
        .into_node();
    nodes.push(tip);
    for i in 1..nodes.len() {
        nodes[i].set_parent(&nodes[i - 1]);
    }
    let kc = k::Chain::from_root(nodes[0].clone());
    kc.set_joint_positions_unchecked(q);
    kc.update_transforms();
    let t = nodes[7].world_transform().unwrap();
    let r = t.rotation.to_rotation_matrix();
    let m = Matrix3::from_fn(|i, j| r[(i, j)]);
    let p = t.translation.vector;
    Pose::try_from_matrix(m, Vector3::new(p[0], p[1], p[2])).unwrap()
}

#[test]
fn fk_agrees_with_the_k_crate_on_calibrated_chains() {
    let mut worst = (0.0f64, 0.0f64);
    for seed in 0..5 {
        let (_, cal) = calibrated(seed);
        let chain = cal.chain().expect("calibrated");
        let mut g = rng(100 + seed);
        for _ in 0..1000 {
            let q = random_q(&mut g);
            let ours = cal.fk(&Joints::try_new(q).unwrap()).tcp;
            let theirs = k_fk(chain, &q);
            worst.0 = worst.0.max(ours.position_error(&theirs));
            worst.1 = worst.1.max(ours.rotation_error(&theirs));
        }
    }
    println!(
        "FK vs k over 5000 q: {:.2e} mm, {:.2e} rad",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-9 && worst.1 < 1e-12, "{worst:?}");
}

#[test]
fn ideal_chain_is_the_robot() {
    for seed in 0..20 {
        let mut g = rng(seed);
        let robot = random_ideal(&mut g);
        let chain = robot.true_chain().unwrap();
        let mut worst = 0.0f64;
        for _ in 0..200 {
            let q = Joints::try_new(random_q(&mut g)).unwrap();
            let a = robot.fk(&q).tcp;
            let b = chain.fk(&q.to_array());
            worst = worst.max(a.position_error(&b)).max(a.rotation_error(&b));
            // φ of the chain is the closed form's φ; the branch signature is recover's.
            let r = robot.recover(&q).unwrap();
            let phi = chain.phi(&q.to_array()).unwrap();
            assert!(
                redres::wrap_to_pi(phi - r.phi).abs() < 1e-10,
                "{phi} {}",
                r.phi
            );
            assert_eq!(robot.chain_branch(&chain, &q).unwrap(), r.branch);
        }
        assert!(worst < 1e-9, "seed {seed}: {worst}");
        // The robot of an ideal chain is ideal (no chain kept), and the fit gives it back
        // (d2..d4; d1 trades with the base along axis 1, the gauge the fit fixes).
        let back = Robot::from_chain(chain).unwrap();
        assert!(!back.is_calibrated(), "seed {seed}");
        let (ga, gb) = (
            robot.arm().geometry().as_array(),
            back.arm().geometry().as_array(),
        );
        for k in 1..4 {
            assert!((ga[k] - gb[k]).abs() < 1e-9, "{ga:?} {gb:?}");
        }
        // Same results as the robot itself: the nominal closed form.
        let q = Joints::try_new(random_q(&mut g)).unwrap();
        let r = robot.recover(&q).unwrap();
        let s1 = robot.ik(&r.tcp, r.phi, r.branch, None).unwrap();
        let s2 = back.ik(&r.tcp, r.phi, r.branch, None).unwrap();
        assert!(s1.joints.max_angle_diff(&s2.joints) < 1e-9);
    }
}

#[test]
fn paper_robot_unchanged_bit_for_bit() {
    // A robot never given a chain takes the closed-form path: the same bits as crate::ik.
    let robot = Robot::paper();
    assert!(!robot.is_calibrated());
    let pose = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
    let a = robot.ik(&pose, 0.5, Branch::ALL[0], None).unwrap();
    let b = redres::ik::solve(robot.arm(), &pose, 0.5, Branch::ALL[0]).unwrap();
    assert_eq!(a.joints, b.joints);
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut worst = 0.0f64;
    for seed in 0..10 {
        let (_, cal) = calibrated(seed);
        let chain = cal.chain().unwrap();
        let mut g = rng(200 + seed);
        for _ in 0..50 {
            let q = random_q(&mut g);
            let j = chain.jacobian(&q);
            let t0 = Transform::of(&chain.fk(&q));
            let h = 1e-6;
            for c in 0..7 {
                let mut qp = q;
                let mut qm = q;
                qp[c] += h;
                qm[c] -= h;
                let (tp, tm) = (Transform::of(&chain.fk(&qp)), Transform::of(&chain.fk(&qm)));
                let dp = (tp.p - tm.p) / (2.0 * h);
                let dr = (tp.r - tm.r) / (2.0 * h) * t0.r.transpose();
                let w = Vector3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
                for k in 0..3 {
                    worst = worst.max((w[k] - j[(k, c)]).abs());
                    worst = worst.max((dp[k] - j[(3 + k, c)]).abs() / 1000.0);
                }
            }
        }
    }
    println!("Jacobian vs central differences: {worst:.2e} (rad; mm/1000)");
    assert!(worst < 1e-6, "{worst}");
}

/// What is near a failure: the distances to the singular sets.
/// `branch`: the branch whose distance to the nominal singular set is given (default q's).
fn singular_report(cal: &Robot, q: &Joints, branch: Option<Branch>) -> String {
    let rec = cal.recover(q);
    let predicted = rec
        .as_ref()
        .ok()
        .and_then(|r| {
            redres::singularity::predict(cal.arm(), &cal.wrist_pose(&r.tcp))
                .ok()
                .map(|set| set.distance(r.phi, branch.unwrap_or(r.branch)))
        })
        .unwrap_or(f64::NAN);
    let nominal = cal.nominal();
    let m = nominal.to_model(q).to_array();
    let d = cal.dexterity(q);
    let w = cal.fk(q).wrist;
    let s = cal.chain().unwrap().shoulder();
    let r = (w.position() - s).cross(&cal.chain().unwrap().z0()).norm() / (w.position() - s).norm();
    format!(
        "nominal singular set {predicted:.2e} rad away, σ_min {:.2e}, |sin θ6| {:.2e}, |cos θ4| {:.2e} (elbow), W off axis 1 {:.2e} (sin)",
        d.sigma_min,
        m[5].sin().abs(),
        m[3].cos().abs(),
        r
    )
}

/// The nominal arm's distance (mm) of a (pose, φ) pair from the fold of φ: how far |AW|
/// is from d3 + d4 (elbow straight) and from |d3 − d4| (elbow folded). On the true chain
/// the folds move by about the chain's deviation, so a branch may have no solution there.
fn fold_distance(cal: &Robot, tcp: &Pose, phi: f64) -> f64 {
    let g = cal.arm().geometry();
    let Ok(p) = cal.ik_problem(tcp) else {
        return 0.0;
    };
    let Ok(a) = p.point_a(phi) else { return 0.0 };
    let w = *cal.wrist_pose(tcp).position();
    let aw = (w - a).norm();
    ((g.d3() + g.d4()) - aw).min(aw - (g.d3() - g.d4()).abs())
}

/// Pairs at least this far (mm) from the nominal fold must converge on all 8 branches.
const FOLD_MARGIN: f64 = 10.0;
/// ... and W at least this far (mm) from axis 1 (the nominal's; φ's k is undefined on it)
const AXIS1_MARGIN: f64 = 10.0;
/// ... and the nominal wrist at least this far from aligned (|sin θ6|).
const WRIST_MARGIN: f64 = 0.05;

/// Newton starts from random joints in [`random_start_solution`].
const RANDOM_STARTS: usize = 64;

/// An independent check that (tcp, φ, branch) has no solution on the chain: Newton on the
/// true chain from random joints; the first solution found on the branch, if any.
fn random_start_solution(
    cal: &Robot,
    chain: &Chain,
    tcp: &Pose,
    phi: f64,
    b: Branch,
    g: &mut ChaCha8Rng,
) -> Option<Joints> {
    for _ in 0..RANDOM_STARTS {
        let q0 = random_q(g);
        if let Ok(ex) = redres::chain::solve(chain, tcp, phi, &q0) {
            let q = Joints::try_new(ex.joints).ok()?;
            if cal.chain_branch(chain, &q).ok() == Some(b) {
                return Some(q);
            }
        }
    }
    None
}

#[test]
fn exact_ik_on_random_calibrated_chains() {
    use redres::chain::ChainError;
    use redres::robot::RobotError;
    let chains = 100u64;
    let pairs_per_chain = 100;
    let (mut ok, mut total, mut ok_far, mut total_far) = (0usize, 0usize, 0usize, 0usize);
    let (mut own_ok, mut own_total) = (0usize, 0usize);
    let mut nonexistent = 0usize;
    let mut absent_fold = Vec::new();
    let (mut worst_pos, mut worst_rot, mut worst_phi) = (0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    for seed in 0..chains {
        let (_, cal) = calibrated(1000 + seed);
        let chain = cal.chain().unwrap().clone();
        let mut g = rng(5000 + seed);
        let mut starts_rng = rng(9000 + seed);
        let mut pairs = 0;
        while pairs < pairs_per_chain {
            let q = Joints::try_new(random_q(&mut g)).unwrap();
            let Ok(rec) = cal.recover(&q) else { continue };
            pairs += 1;
            let fold = fold_distance(&cal, &rec.tcp, rec.phi);
            let w0 = *cal.wrist_pose(&rec.tcp).position();
            let axis1 = w0.x.hypot(w0.y);
            for b in Branch::ALL {
                let wrist = cal
                    .nominal()
                    .ik(&rec.tcp, rec.phi, b, None)
                    .map_or(0.0, |s| cal.to_model(&s.joints).to_array()[5].sin().abs());
                let far = fold >= FOLD_MARGIN && axis1 >= AXIS1_MARGIN && wrist >= WRIST_MARGIN;
                let own = b == rec.branch;
                total += 1;
                total_far += usize::from(far);
                own_total += usize::from(own);
                match cal.ik(&rec.tcp, rec.phi, b, None) {
                    Ok(sol) => {
                        let a = sol.joints.to_array();
                        let back = chain.fk(&a);
                        let pe = back.position_error(&rec.tcp);
                        let re = back.rotation_error(&rec.tcp);
                        let fe = redres::wrap_to_pi(chain.phi(&a).unwrap() - rec.phi).abs();
                        worst_pos = worst_pos.max(pe);
                        worst_rot = worst_rot.max(re);
                        worst_phi = worst_phi.max(fe);
                        assert_eq!(cal.recover(&sol.joints).unwrap().branch, b);
                        assert!(
                            pe <= 1e-9 && re <= 1e-9 && fe <= 1e-9,
                            "inexact: {pe:e} {re:e} {fe:e}"
                        );
                        ok += 1;
                        ok_far += usize::from(far);
                        own_ok += usize::from(own);
                    }
                    // The global fallback walked every self-motion curve it found from
                    // starts on all 8 branches, each once around, and met no solution at φ
                    // on this branch: the (pose, φ, branch) does not exist on the chain —
                    // checked here independently by Newton from random starts.
                    Err(RobotError::Chain(ChainError::NoSolutionOnSelfMotion {
                        curves,
                        closed,
                        ..
                    })) if !own && curves > 0 && closed == curves => {
                        match random_start_solution(&cal, &chain, &rec.tcp, rec.phi, b, &mut starts_rng) {
                            None => {
                                nonexistent += 1;
                                absent_fold.push(fold);
                            }
                            Some(found) => failures.push((0.0, format!(
                                "chain {seed}, branch {b}: the sweep reported no solution, random starts found one: {}",
                                singular_report(&cal, &found, None)
                            ))),
                        }
                    }
                    Err(e) => {
                        failures.push((fold.min(axis1).min(wrist * 100.0), format!(
                            "chain {seed}, branch {b}{}: {} fold {fold:.2} mm, W from axis 1 {axis1:.2} mm, |sin θ6| {wrist:.3}; {}; {e}",
                            if own { " (own)" } else { "" },
                            if far { "FAR" } else { "near" },
                            singular_report(&cal, &q, Some(b))
                        )));
                    }
                }
            }
        }
    }
    let existing = total - nonexistent;
    println!(
        "exact IK over {} (pose, φ) pairs × 8 branches: {ok}/{total} converged ({:.3} %); \
         {nonexistent} (pose, φ, branch) do not exist on the true chain (every self-motion curve \
         walked from starts on all 8 branches closed without a solution at φ on the branch, \
         and Newton from {RANDOM_STARTS} random starts found none); {ok}/{existing} ({:.3} %) of \
         those that exist; own branch {own_ok}/{own_total} ({:.3} %); {ok_far}/{total_far} \
         ({:.3} %) of those at least {FOLD_MARGIN} mm from the nominal fold, {AXIS1_MARGIN} mm \
         from axis 1 and |sin θ6| ≥ {WRIST_MARGIN}; worst {worst_pos:.2e} mm, {worst_rot:.2e} \
         rad, φ {worst_phi:.2e} rad",
        chains as usize * pairs_per_chain,
        100.0 * ok as f64 / total as f64,
        100.0 * ok as f64 / existing as f64,
        100.0 * own_ok as f64 / own_total as f64,
        100.0 * ok_far as f64 / total_far as f64
    );
    absent_fold.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (absent_fold.first(), absent_fold.last()) {
        let near = absent_fold.iter().filter(|f| **f < 10.0).count();
        println!(
            "  the non-existent ones: nominal fold distance {lo:.2} to {hi:.2} mm (median {:.2}); \
             {near} within 10 mm of it",
            absent_fold[absent_fold.len() / 2]
        );
    }
    failures.sort_by(|a, b| a.0.total_cmp(&b.0));
    println!("  the other failures by min(fold mm, axis-1 mm, 100·|sin θ6|):");
    let hist = [0.5, 1.0, 2.0, 5.0, 10.0, f64::INFINITY];
    let mut lo = 0.0;
    for h in hist {
        let n = failures.iter().filter(|f| f.0 >= lo && f.0 < h).count();
        println!("    in [{lo}, {h}): {n}");
        lo = h;
    }
    for f in failures.iter().rev().take(25) {
        println!("  {}", f.1);
    }
    println!("  on the pairs' own branches:");
    for f in failures.iter().filter(|f| f.1.contains("(own)")) {
        println!("  {}", f.1);
    }
    assert!(worst_pos <= 1e-9 && worst_rot <= 1e-9);
    assert!(
        ok_far as f64 >= 0.999 * total_far as f64,
        "{ok_far}/{total_far}"
    );
    // The issue's target, over the (pose, φ, branch) that exist on the true chain.
    assert!(ok as f64 >= 0.999 * existing as f64, "{ok}/{existing}");
    assert!(
        own_ok as f64 >= 0.999 * own_total as f64,
        "{own_ok}/{own_total}"
    );
}

/// A URDF of `chain` with odd link frames (each link frame turned by a random rotation, the
/// kinematics unchanged), its numbers printed with `digits` decimals (metres, radians).
/// `tilt`: joint 3's axis tilted by this angle; `miss`: joint 7's origin moved this far (mm)
/// perpendicular to its axis.
fn odd_urdf(chain: &Chain, seed: u64, digits: usize, tilt: f64, miss: f64) -> String {
    let mut g = rng(seed);
    let frames: Vec<Matrix3<f64>> = (0..7)
        .map(|_| {
            let w = Vector3::new(
                g.gen_range(-PI..PI),
                g.gen_range(-1.5..1.5),
                g.gen_range(-PI..PI),
            );
            *Rotation3::from_euler_angles(w.x, w.y, w.z).matrix()
        })
        .collect();
    let f = |x: f64| format!("{x:.digits$}");
    let mut s =
        String::from("<?xml version=\"1.0\"?>\n<robot name=\"odd\">\n  <link name=\"link0\"/>\n");
    let mut prev = Matrix3::identity();
    for (i, j) in chain.joints().iter().enumerate() {
        // Link i+1's frame is the joint frame turned by frames[i]: origin' = prev⁻¹·O·F,
        // axis' = Fᵀ·axis.
        let o = j.origin();
        let r = prev.transpose() * o.r * frames[i];
        let mut p = prev.transpose() * o.p;
        let mut axis = frames[i].transpose() * Vector3::from(j.axis());
        if i == 2 && tilt != 0.0 {
            let perp = axis.cross(&Vector3::new(0.3, -0.7, 0.2)).normalize();
            axis = Rotation3::new(perp * tilt) * axis;
        }
        if i == 6 && miss != 0.0 {
            let a = r * axis;
            let perp = a.cross(&Vector3::new(0.3, -0.7, 0.2)).normalize();
            p += perp * miss;
        }
        let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(r).euler_angles();
        s += &format!(
            "  <link name=\"link{}\"/>\n  <joint name=\"j{}\" type=\"continuous\">\n    <parent link=\"link{i}\"/>\n    <child link=\"link{}\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n    <axis xyz=\"{} {} {}\"/>\n  </joint>\n",
            i + 1, i + 1, i + 1,
            f(p.x / 1000.0), f(p.y / 1000.0), f(p.z / 1000.0),
            f(roll), f(pitch), f(yaw),
            f(axis.x), f(axis.y), f(axis.z)
        );
        prev = frames[i];
    }
    let t = chain.tool();
    let r = prev.transpose() * t.r;
    let p = prev.transpose() * t.p;
    let (roll, pitch, yaw) = Rotation3::from_matrix_unchecked(r).euler_angles();
    s += &format!(
        "  <link name=\"tip\"/>\n  <joint name=\"tool_joint\" type=\"fixed\">\n    <parent link=\"link7\"/>\n    <child link=\"tip\"/>\n    <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>\n  </joint>\n</robot>\n",
        f(p.x / 1000.0), f(p.y / 1000.0), f(p.z / 1000.0), f(roll), f(pitch), f(yaw)
    );
    s
}

/// The 0.1 / 0.3 / 0.25 / 0.08 m arm of the issue, with a base, a tool and offsets.
fn issue_arm() -> Chain {
    Robot::new(Geometry::new(100.0, 300.0, 250.0, 80.0).unwrap())
        .with_base(Pose::from_xyz_rpy([20.0, -10.0, 35.0, 0.02, -0.01, 0.4]).unwrap())
        .with_tool(Pose::from_xyz_rpy([0.0, 0.0, 45.0, 0.0, 0.0, 0.3]).unwrap())
        .with_joint_offsets([0.2, -0.4, 0.9, 0.3, -1.1, 0.5, 0.7])
        .unwrap()
        .true_chain()
        .unwrap()
}

#[test]
fn rounded_cad_urdfs_import_as_near_ideal_and_keep_their_fk() {
    use redres::urdf_import::{deviation_lines, import_urdf, ChainClass};
    let chain = issue_arm();
    for digits in [6, 5, 4] {
        let text = odd_urdf(&chain, 42, digits, 0.0, 0.0);
        // Today's tolerance (1e-9 rad) refuses these; the near-ideal class takes them.
        let imp =
            import_urdf(&text, None, None).unwrap_or_else(|e| panic!("{digits} decimals: {e}"));
        assert_eq!(imp.class, ChainClass::NearIdeal, "{digits} decimals");
        assert!(imp.robot.is_calibrated());
        println!("{digits} decimals:\n{}", deviation_lines(&imp.deviations));
        // FK of the imported robot equals the URDF's as the k crate reads it.
        let mut g = rng(digits as u64);
        let (mut pos, mut rot) = (0.0f64, 0.0f64);
        let path = std::env::temp_dir().join(format!(
            "redres-chain-r{digits}-{}.urdf",
            std::process::id()
        ));
        std::fs::write(&path, &text).unwrap();
        let kc = k::Chain::<f64>::from_urdf_file(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        let sc = k::SerialChain::from_end(kc.find("tool_joint").unwrap());
        for _ in 0..1000 {
            let q = random_q(&mut g);
            sc.set_joint_positions_unchecked(&q);
            let t = sc.end_transform();
            let r = t.rotation.to_rotation_matrix();
            let theirs = Pose::try_from_matrix(
                Matrix3::from_fn(|i, j| r[(i, j)]),
                Vector3::new(
                    t.translation.vector[0],
                    t.translation.vector[1],
                    t.translation.vector[2],
                ) * 1000.0,
            )
            .unwrap();
            let ours = imp.robot.fk(&Joints::try_new(q).unwrap()).tcp;
            pos = pos.max(ours.position_error(&theirs));
            rot = rot.max(ours.rotation_error(&theirs));
        }
        println!("{digits} decimals: FK vs k over 1000 q: {pos:.2e} mm, {rot:.2e} rad");
        assert!(pos < 1e-9 && rot < 1e-12, "{pos:e} {rot:e}");
        // And the exact IK works on it.
        let q = Joints::try_new([0.3, -0.6, 1.2, 0.7, -0.5, 0.9, 0.2]).unwrap();
        let r = imp.robot.recover(&q).unwrap();
        let s = imp.robot.ik(&r.tcp, r.phi, r.branch, None).unwrap();
        assert!(imp.robot.fk(&s.joints).tcp.position_error(&r.tcp) < 1e-9);
    }
}

#[test]
fn far_from_ideal_urdfs_are_refused_naming_the_pair() {
    use redres::urdf_import::{import_urdf, UrdfImportError};
    let chain = issue_arm();
    let tilted = odd_urdf(&chain, 42, 9, 0.12, 0.0);
    let e = import_urdf(&tilted, None, None).unwrap_err();
    println!("tilted 0.12 rad: {e}");
    assert!(matches!(e, UrdfImportError::Topology { .. }), "{e}");
    let reach = 100.0 + 300.0 + 250.0 + 80.0;
    let missing = odd_urdf(&chain, 42, 9, 0.0, 0.1 * reach);
    let e = import_urdf(&missing, None, None).unwrap_err();
    println!("wrist axis 7 missing W by {:.0} mm: {e}", 0.1 * reach);
    assert!(matches!(e, UrdfImportError::Topology { .. }), "{e}");
}

/// k's FK of a URDF text (the chain ending at `tool_joint`), TCP in mm.
fn k_urdf_fk(text: &str, tag: &str) -> impl Fn(&[f64; 7]) -> Pose {
    let path = std::env::temp_dir().join(format!("redres-chain-{tag}-{}.urdf", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let kc = k::Chain::<f64>::from_urdf_file(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let sc = k::SerialChain::from_end(kc.find("tool_joint").unwrap());
    move |q: &[f64; 7]| {
        sc.set_joint_positions_unchecked(q);
        let t = sc.end_transform();
        let r = t.rotation.to_rotation_matrix();
        Pose::try_from_matrix(
            Matrix3::from_fn(|i, j| r[(i, j)]),
            Vector3::new(
                t.translation.vector[0],
                t.translation.vector[1],
                t.translation.vector[2],
            ) * 1000.0,
        )
        .unwrap()
    }
}

#[test]
fn rounded_cad_urdfs_write_robot_files_with_their_true_chain() {
    use redres::urdf_import::import_urdf_toml;
    let chain = issue_arm();
    for digits in [6, 5, 4] {
        let text = odd_urdf(&chain, 7 + digits as u64, digits, 0.0, 0.0);
        let toml_text = import_urdf_toml(&text, None, None)
            .unwrap_or_else(|e| panic!("{digits} decimals: {e}"));
        for want in [
            "[robot.chain]",
            "joint7 = { xyz = ",
            "tool = { xyz = ",
            "axes 2-3 (parallel): ",
        ] {
            assert!(toml_text.contains(want), "{want} missing in\n{toml_text}");
        }
        if digits == 5 {
            println!("{toml_text}");
        }
        let robot = redres::config::parse_robot(&toml_text).unwrap();
        assert!(robot.is_calibrated(), "{digits} decimals");
        let theirs = k_urdf_fk(&text, &format!("file{digits}"));
        let mut g = rng(100 + digits as u64);
        let (mut pos, mut rot) = (0.0f64, 0.0f64);
        for _ in 0..1000 {
            let q = random_q(&mut g);
            let ours = robot.fk(&Joints::try_new(q).unwrap()).tcp;
            let t = theirs(&q);
            pos = pos.max(ours.position_error(&t));
            rot = rot.max(ours.rotation_error(&t));
        }
        println!("{digits} decimals: robot file FK vs k over 1000 q: {pos:.2e} mm, {rot:.2e} rad");
        assert!(
            pos < 1e-9 && rot < 1e-12,
            "{digits} decimals: {pos:e} mm {rot:e} rad"
        );
        // The file written back from the loaded robot loads as the same robot.
        let again = redres::urdf_import::robot_toml(&robot, "");
        let back = redres::config::parse_robot(&again).unwrap();
        let q = Joints::try_new([0.3, -0.6, 1.2, 0.7, -0.5, 0.9, 0.2]).unwrap();
        assert!(back.fk(&q).tcp.position_error(&robot.fk(&q).tcp) < 1e-9);
    }
}

/// A robot file: the issue arm's nominal fields and a calibration table.
fn calibrated_file(calibration: &str) -> String {
    format!(
        "[robot]\ngeometry = [100.0, 300.0, 250.0, 80.0]\nbase = [20.0, -10.0, 35.0, 0.02, -0.01, 0.4]\n\
         joint_offsets = [0.2, -0.4, 0.9, 0.3, -1.1, 0.5, 0.7]\n\n[robot.calibration]\n{calibration}"
    )
}

#[test]
fn calibration_tables_apply_the_corrections() {
    let text = calibrated_file(
        "joint2 = { dx = 0.8, dpitch = 0.002 }\njoint4 = { dy = -1.5, droll = -0.004, dyaw = 0.003 }\n\
         joint6 = { dz = 0.3, dx = -0.2, dy = 0.1, droll = 0.001, dpitch = -0.0012, dyaw = 0.0 }\n",
    );
    let robot = redres::config::parse_robot(&text).unwrap();
    assert!(robot.is_calibrated());
    let ideal = Robot::new(Geometry::new(100.0, 300.0, 250.0, 80.0).unwrap())
        .with_base(Pose::from_xyz_rpy([20.0, -10.0, 35.0, 0.02, -0.01, 0.4]).unwrap())
        .with_joint_offsets([0.2, -0.4, 0.9, 0.3, -1.1, 0.5, 0.7])
        .unwrap();
    let mut c = [[0.0; 6]; 7];
    c[1] = [0.8, 0.0, 0.0, 0.0, 0.002, 0.0];
    c[3] = [0.0, -1.5, 0.0, -0.004, 0.0, 0.003];
    c[5] = [-0.2, 0.1, 0.3, 0.001, -0.0012, 0.0];
    let want = ideal.with_corrections(&c).unwrap();
    let mut g = rng(5);
    for _ in 0..200 {
        let q = Joints::try_new(random_q(&mut g)).unwrap();
        assert_eq!(robot.fk(&q).tcp, want.fk(&q).tcp);
        // And it is not the ideal arm.
        assert!(robot.fk(&q).tcp.position_error(&ideal.fk(&q).tcp) > 1e-3);
    }
    // All-zero corrections: the ideal robot itself (byte-identical results).
    let zero = redres::config::parse_robot(&calibrated_file("joint3 = { dx = 0.0 }\n")).unwrap();
    assert!(!zero.is_calibrated());
    assert_eq!(zero, ideal);
    // A calibrated robot's file (RobotSpec::of) carries its chain.
    let again = redres::urdf_import::robot_toml(&robot, "");
    assert!(again.contains("[robot.chain]"), "{again}");
    let back = redres::config::parse_robot(&again).unwrap();
    let q = Joints::try_new([0.3, -0.6, 1.2, 0.7, -0.5, 0.9, 0.2]).unwrap();
    assert!(back.fk(&q).tcp.position_error(&robot.fk(&q).tcp) < 1e-9);
}

#[test]
fn bad_chain_and_calibration_tables_name_key_and_line() {
    let parse = |t: &str| redres::config::parse_robot(t).unwrap_err().to_string();
    // Line 7 of the file is the calibration's joint3 line.
    let cases = [
        (
            calibrated_file("joint1 = { dx = 0.1 }\njoint3 = { dpitch = nan }\n"),
            "line 8",
            "robot.calibration.joint3.dpitch",
            "not finite",
        ),
        (
            calibrated_file("joint3 = { dpitch = inf }\n"),
            "line 7",
            "robot.calibration.joint3.dpitch",
            "not finite",
        ),
        (
            calibrated_file("joint3 = { dtheta = 0.1 }\n"),
            "line 7",
            "robot.calibration.joint3",
            "unknown field `dtheta`",
        ),
        (
            calibrated_file("joint3 = { dx = \"1 mm\" }\n"),
            "line 7",
            "robot.calibration.joint3.dx",
            "invalid type",
        ),
        (
            calibrated_file("joint8 = { dx = 0.1 }\n"),
            "line 7",
            "robot.calibration",
            "unknown field `joint8`",
        ),
        (
            calibrated_file("joint3 = { dpitch = 0.2 }\n"),
            "line 6",
            "robot.calibration",
            "not near-ideal",
        ),
    ];
    for (text, line, key, why) in cases {
        let e = parse(&text);
        assert!(
            e.contains(line) && e.contains(key) && e.contains(why),
            "{e}\nwants {line}, {key}, {why}"
        );
    }
    // [robot.chain]: fitted fields beside it, missing joints, bad entries.
    let imported =
        redres::urdf_import::import_urdf_toml(&odd_urdf(&issue_arm(), 3, 5, 0.0, 0.0), None, None)
            .unwrap();
    let with = |from: &str, to: &str| {
        assert!(imported.contains(from), "{from}");
        imported.replacen(from, to, 1)
    };
    let line_of =
        |text: &str, pat: &str| text.lines().position(|l| l.starts_with(pat)).unwrap() + 1;
    let t = with(
        "[robot]\n",
        "[robot]\ngeometry = [100.0, 300.0, 250.0, 80.0]\n",
    );
    let e = parse(&t);
    assert!(
        e.contains("robot.geometry")
            && e.contains(&format!("line {}", line_of(&t, "geometry")))
            && e.contains("beside [robot.chain]"),
        "{e}"
    );
    let t = with("joint4 = { xyz = [", "joint4 = { xyz = [nan, ");
    let e = parse(&t);
    assert!(e.contains("robot.chain.joint4.xyz"), "{e}");
    let t = with("joint4 = {", "joint4x = {");
    let e = parse(&t);
    assert!(
        e.contains("unknown field `joint4x`")
            && e.contains(&format!("line {}", line_of(&t, "joint4x"))),
        "{e}"
    );
    let t = with("joint5 = { xyz = [", "joint5 = { xyz = [0.1, 0.2, ");
    let e = parse(&t);
    assert!(
        e.contains("robot.chain.joint5.xyz: expected 3 entries, got 5")
            && e.contains(&format!("line {}", line_of(&t, "joint5"))),
        "{e}"
    );
    let t = with("joint7 = {", "# joint7 = {");
    let e = parse(&t);
    assert!(
        e.contains("robot.chain.joint7") && e.contains("missing"),
        "{e}"
    );
}

/// Case 3 (configs/case3.toml) on the paper arm with every joint origin moved by up to
/// `mm` and `rad` (seeded): the ideal and the calibrated resolutions.
fn case3_calibrated(mm: f64, rad: f64) -> (redres::config::Plan, Robot, [[f64; 6]; 7]) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
    let plan = redres::config::load(&path).unwrap();
    let c = random_corrections(&mut rng(2021), mm, rad);
    let cal = plan.robot.with_corrections(&c).unwrap();
    assert!(cal.is_calibrated());
    (plan, cal, c)
}

#[test]
fn case3_on_a_calibrated_arm_is_exact_on_the_true_chain() {
    use redres::resolver;
    for (mm, rad) in [(0.2, 0.001), (2.0, 0.01)] {
        let (plan, cal, _) = case3_calibrated(mm, rad);
        let samples = plan.trajectory.sample(plan.samples).unwrap();
        let ideal = resolver::resolve(&plan.robot, &samples, &plan.settings, &|| {}).unwrap();
        let res = match resolver::resolve(&cal, &samples, &plan.settings, &|| {}) {
            Ok(r) => r,
            Err(e) => panic!("{mm} mm / {rad} rad: {e}"),
        };
        let nominal = resolver::resolve(&cal.nominal(), &samples, &plan.settings, &|| {}).unwrap();
        // Every sample exact on the true chain, checked here by the chain's own FK.
        let chain = cal.chain().unwrap();
        let mut worst = (0.0f64, 0.0f64);
        for (s, want) in res.samples.iter().zip(&samples) {
            let tcp = chain.fk(&s.joints);
            worst.0 = worst.0.max(tcp.position_error(&want.pose));
            worst.1 = worst.1.max(tcp.rotation_error(&want.pose));
        }
        assert!(worst.0 <= 1e-9 && worst.1 <= 1e-9, "{worst:?}");
        assert!(res.verification.max_pos_err <= 1e-9);
        // The nominal path's cost against the true one: ω per sample and the joints.
        let (mut dw, mut dq) = (0.0f64, 0.0f64);
        for (a, b) in res.samples.iter().zip(&nominal.samples) {
            assert_eq!(a.phi, b.phi);
            dw = dw.max((a.manipulability - b.manipulability).abs() / b.manipulability);
            for j in 0..7 {
                dq = dq.max((a.joints[j] - b.joints[j]).abs());
            }
        }
        let rel = (res.verification.omega_mean - ideal.verification.omega_mean).abs()
            / ideal.verification.omega_mean;
        println!(
            "{mm} mm / {rad} rad: FK on the chain {:.2e} mm {:.2e} rad; mean ω {:.4} vs ideal {:.4} ({:.3} %); \
             per-sample |ω_true − ω_nominal|/ω_nominal ≤ {dw:.3e}, |q_true − q_nominal| ≤ {dq:.3e} rad",
            worst.0,
            worst.1,
            res.verification.omega_mean,
            ideal.verification.omega_mean,
            rel * 100.0
        );
        // 2 mm and 0.01 rad on a 300 mm arm is 0.2 mm and 0.001 rad on the paper's 30 mm
        // arm: there mean ω stays within 1 % of the ideal arm's. At 2 mm on the 30 mm arm
        // (links changed by up to 10 %, ω ∝ size³) it does not; the path stays exact.
        if mm <= 0.2 {
            assert!(
                rel < 0.01,
                "{mm} mm / {rad} rad: mean ω off by {:.3} %",
                rel * 100.0
            );
        }
    }
}

#[test]
fn case3_plans_with_a_robot_file_holding_a_calibration() {
    let (_, cal, c) = case3_calibrated(0.2, 0.001);
    let names = ["dx", "dy", "dz", "droll", "dpitch", "dyaw"];
    let mut table = String::from("\n[robot.calibration]\n");
    for (i, row) in c.iter().enumerate() {
        let items: Vec<String> = names
            .iter()
            .zip(row)
            .map(|(n, v)| format!("{n} = {v:?}"))
            .collect();
        table += &format!("joint{} = {{ {} }}\n", i + 1, items.join(", "));
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
    let text = std::fs::read_to_string(&path).unwrap() + &table;
    let file = std::env::temp_dir().join(format!("redres-case3-cal-{}.toml", std::process::id()));
    std::fs::write(&file, &text).unwrap();
    let plan = redres::config::load(&file);
    let _ = std::fs::remove_file(&file);
    let plan = plan.unwrap();
    assert!(plan.robot.is_calibrated());
    let q = Joints::try_new([0.3, -0.6, 1.2, 0.7, -0.5, 0.9, 0.2]).unwrap();
    assert_eq!(plan.robot.fk(&q).tcp, cal.fk(&q).tcp);
    let out = redres::plan::run(&plan, &|| {}).unwrap();
    let chain = plan.robot.chain().unwrap();
    for (s, want) in out.resolution.samples.iter().zip(&out.samples) {
        assert!(chain.fk(&s.joints).position_error(&want.pose) <= 1e-9);
    }
    println!(
        "plan with [robot.calibration]: {:?}",
        out.resolution.verification
    );
}

/// Largest difference between two chains' joint origins (rotation entries, translation mm)
/// and axes, and the tools.
fn chain_difference(a: &Chain, b: &Chain) -> f64 {
    let t = |x: &Transform, y: &Transform| (x.r - y.r).amax().max((x.p - y.p).amax());
    let mut d = t(a.tool(), b.tool());
    for (x, y) in a.joints().iter().zip(b.joints()) {
        d = d.max(t(x.origin(), y.origin()));
        for k in 0..3 {
            d = d.max((x.axis()[k] - y.axis()[k]).abs());
        }
    }
    d
}

#[test]
fn urdf_export_of_a_true_chain_round_trips() {
    use redres::urdf_import::{import_urdf, ChainClass};
    // A rounded CAD URDF and a calibrated arm with limits.
    let cad = import_urdf(&odd_urdf(&issue_arm(), 11, 5, 0.0, 0.0), None, None)
        .unwrap()
        .robot;
    let (_, cal) = calibrated(77);
    let lim = std::array::from_fn(|j| {
        (j % 2 == 0)
            .then(|| redres::JointLimit::new_any(j + 1, -2.5 - j as f64 * 0.1, 2.9).unwrap())
    });
    let cal = cal.with_limits(lim);
    for (name, robot) in [("cad", cad), ("calibrated", cal)] {
        let text = redres::urdf::robot_to_urdf(&robot);
        let back = import_urdf(&text, None, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back.class, ChainClass::NearIdeal, "{name}");
        assert_eq!(back.tip_link, redres::urdf::TOOL_LINK);
        let d = chain_difference(robot.chain().unwrap(), back.robot.chain().unwrap());
        assert_eq!(back.robot.limits(), robot.limits(), "{name}");
        // Exported and imported once more: the same chain again.
        let again = redres::urdf::robot_to_urdf(&back.robot);
        let back2 = import_urdf(&again, None, None).unwrap();
        let d2 = chain_difference(back.robot.chain().unwrap(), back2.robot.chain().unwrap());
        // FK: ours against k reading the exported file.
        let theirs = k_urdf_fk(&text, &format!("export-{name}"));
        let mut g = rng(9);
        let mut pos = 0.0f64;
        for _ in 0..1000 {
            let q = random_q(&mut g);
            let jq = Joints::try_new(q).unwrap();
            pos = pos.max(robot.fk(&jq).tcp.position_error(&theirs(&q)));
            pos = pos.max(back.robot.fk(&jq).tcp.position_error(&robot.fk(&jq).tcp));
        }
        println!("{name}: chain import->export->import differs by {d:.2e} (again {d2:.2e}); FK vs k and re-import {pos:.2e} mm");
        assert!(d < 1e-12 && d2 < 1e-12, "{name}: {d:e} {d2:e}");
        assert!(pos < 1e-9, "{name}: {pos:e}");
    }
}

#[test]
fn robot_files_read_a_urdf_relative_to_themselves() {
    use redres::urdf_import::import_urdf;
    // Case 3 on a calibrated paper arm, given as a CAD-rounded URDF (6 decimals, odd link
    // frames) in a folder below the config; the config's [robot] names it.
    let (_, cal, _) = case3_calibrated(0.2, 0.001);
    let urdf = odd_urdf(cal.chain().unwrap(), 31, 6, 0.0, 0.0);
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("cell")).unwrap();
    std::fs::write(dir.path().join("cell/arm.urdf"), &urdf).unwrap();
    let case3 = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
    let text = std::fs::read_to_string(&case3).unwrap();
    let geometry = "geometry = [10.0, 20.0, 30.0, 20.0]   # d1, d2, d3, d4 in mm (the paper's)";
    assert!(text.contains(geometry));
    let text = text.replace(geometry, "urdf = \"cell/arm.urdf\"");
    let config = dir.path().join("case3_urdf.toml");
    std::fs::write(&config, &text).unwrap();
    let plan = redres::config::load(&config).unwrap();
    let imported = import_urdf(&urdf, None, None).unwrap().robot;
    assert_eq!(plan.robot, imported);
    assert!(plan.robot.is_calibrated());
    // A robot file naming the URDF loads the same robot, base and tip links given.
    let robot_file = dir.path().join("cell/robot.toml");
    std::fs::write(
        &robot_file,
        "[robot]\nurdf = \"arm.urdf\"\nbase_link = \"link0\"\ntip_link = \"tip\"\n",
    )
    .unwrap();
    assert_eq!(
        redres::config::load_robot_file(&robot_file).unwrap(),
        imported
    );
    // The plan is exact on the URDF itself, checked by the `k` crate's FK of the file.
    let out = redres::plan::run(&plan, &|| {}).unwrap();
    let theirs = k_urdf_fk(&urdf, "urdf-key");
    let mut worst = 0.0f64;
    for (s, want) in out.resolution.samples.iter().zip(&out.samples) {
        let t = theirs(&s.joints);
        worst = worst.max(t.position_error(&want.pose));
        worst = worst.max(t.rotation_error(&want.pose) * 1000.0);
    }
    println!("Case 3 planned on a URDF robot file: FK of the URDF (k) within {worst:.2e} mm");
    assert!(worst <= 1e-9, "{worst:e}");
}

#[test]
fn urdf_robot_files_report_errors_with_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let chain = issue_arm();
    std::fs::write(dir.path().join("ok.urdf"), odd_urdf(&chain, 3, 6, 0.0, 0.0)).unwrap();
    std::fs::write(
        dir.path().join("tilted.urdf"),
        odd_urdf(&chain, 3, 6, 0.12, 0.0),
    )
    .unwrap();
    let load = |body: &str| {
        let f = dir.path().join("robot.toml");
        std::fs::write(&f, body).unwrap();
        redres::config::load_robot_file(&f).unwrap_err().to_string()
    };
    let cases = [
        (
            "[robot]\n\nurdf = \"missing.urdf\"\n",
            vec!["robot.urdf", "line 3", "missing.urdf"],
        ),
        (
            "[robot]\nurdf = \"tilted.urdf\"\n",
            vec!["robot.urdf", "line 2", "tilted.urdf", "1.200e-1 rad", "from parallel, beyond the near-ideal bound (0.01 rad, 1 mm)"],
        ),
        (
            "[robot]\ngeometry = [100.0, 300.0, 250.0, 80.0]\nurdf = \"ok.urdf\"\n",
            vec!["robot.geometry", "line 2", "not allowed beside `urdf`"],
        ),
        (
            "[robot]\nbase_link = \"link0\"\n",
            vec!["robot.base_link", "line 2", "only with `urdf"],
        ),
        (
            "[robot]\nurdf = \"ok.urdf\"\ntip_link = \"nowhere\"\n",
            vec!["robot.urdf", "nowhere"],
        ),
        (
            "[robot]\nurdf = \"ok.urdf\"\n\n[robot.chain]\njoint1 = { xyz = [0, 0, 0], rpy = [0, 0, 0], axis = [0, 0, 1] }\n",
            vec!["robot.urdf", "beside [robot.chain]"],
        ),
    ];
    for (body, wants) in cases {
        let e = load(body);
        assert_eq!(e.lines().count(), 1, "{e}");
        for w in wants {
            assert!(e.contains(w), "{w:?} not in {e:?} (from {body:?})");
        }
    }
}

#[test]
fn rounded_urdfs_beyond_the_bound_are_refused_naming_the_pair_beyond_it() {
    // At 6 decimals the rounding alone breaks the ideal tolerances (axes 1-2 by ~1e-6
    // rad): the refusal must name the pair beyond the near-ideal bound, not the rounding.
    use redres::urdf_import::{import_urdf, UrdfImportError};
    let chain = issue_arm();
    let e = import_urdf(&odd_urdf(&chain, 3, 6, 0.12, 0.0), None, None).unwrap_err();
    println!("tilted 0.12 rad, 6 decimals: {e}");
    match &e {
        UrdfImportError::NotNearIdeal {
            first,
            second,
            angle,
            ..
        } => {
            assert!([(2, 3), (3, 4)].contains(&(*first, *second)), "{e}");
            assert!((angle - 0.12).abs() < 1e-4, "{e}");
        }
        other => panic!("not NotNearIdeal: {other}"),
    }
    let reach = 100.0 + 300.0 + 250.0 + 80.0;
    let e = import_urdf(&odd_urdf(&chain, 3, 6, 0.0, 0.1 * reach), None, None).unwrap_err();
    println!(
        "wrist axis 7 missing W by {:.0} mm, 6 decimals: {e}",
        0.1 * reach
    );
    assert!(e.to_string().contains("beyond the near-ideal bound"), "{e}");
    assert!(
        matches!(e, UrdfImportError::NotNearIdeal { second: 7, .. }),
        "{e}"
    );
}

// ---- Singular φ refined on the true chain (issue 21, "Singularities") ----

/// Random model joints of the nominal arm at singular condition `c`: 1 (θ6 = 0, θ3 = 0),
/// 2 (θ6 = 0: s5·s6 = 0, the self-motion meets condition 2) or 4 (θ3 = 0, θ4 = ±π/2: S, A,
/// E, W collinear).
fn singular_theta(g: &mut ChaCha8Rng, c: u8) -> [f64; 7] {
    let mut t = random_q(g);
    match c {
        1 => {
            t[5] = 0.0;
            t[2] = 0.0;
        }
        2 => t[5] = 0.0,
        _ => {
            t[2] = 0.0;
            t[3] = if g.gen_bool(0.5) { PI / 2.0 } else { -PI / 2.0 };
        }
    }
    t
}

/// The TCP pose of `robot`'s nominal arm at model joints `theta`.
fn nominal_pose(robot: &Robot, theta: [f64; 7]) -> Pose {
    let q = robot.to_user(&Joints::try_new(theta).unwrap());
    robot.nominal_fk(&q).tcp
}

fn sigma_on_chain(chain: &Chain, q: &[f64; 7]) -> f64 {
    redres::jacobian::sigma_min_of(&chain.jacobian_wrist(q))
}

#[test]
fn singular_refinement_on_ideal_chains_returns_the_nominal_phi() {
    let (mut checked, mut worst, mut worst_sigma) = (0usize, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    let mut shifts: [Vec<f64>; 3] = Default::default();
    for seed in 0..8u64 {
        let mut g = rng(7100 + seed);
        let robot = random_ideal(&mut g);
        assert!(!robot.is_calibrated());
        for c in [1u8, 2, 4] {
            for _ in 0..3 {
                let tcp = nominal_pose(&robot, singular_theta(&mut g, c));
                let Ok(set) = robot.singular_set(&tcp) else {
                    continue;
                };
                for b in Branch::ALL {
                    for (s, refined) in robot.refine_singular_set(&tcp, &set, b) {
                        if s.half_width > 0.0 {
                            continue;
                        }
                        match refined {
                            Ok(points) => {
                                // The deepest minimum found is the nominal singular point.
                                let Some(p) = points
                                    .iter()
                                    .min_by(|a, b| a.sigma_min.total_cmp(&b.sigma_min))
                                else {
                                    continue;
                                };
                                checked += 1;
                                let d = redres::wrap_to_pi(p.phi - s.phi).abs();
                                shifts[usize::from(c == 4) + usize::from(c >= 2)].push(d);
                                worst = worst.max(d);
                                worst_sigma = worst_sigma.max(p.sigma_min);
                            }
                            Err(e) => failures.push(format!(
                                "seed {seed}, condition {c}, φ₀ {:.6}, {b:?}: {e}",
                                s.phi
                            )),
                        }
                    }
                }
            }
        }
    }
    for (i, c) in [1, 2, 4].into_iter().enumerate() {
        let n = shifts[i].len();
        let (med, p90, max) = spread(&mut shifts[i]);
        println!(
            "ideal chains, condition {c}: {n} refined, |φ − φ₀| median {med:.2e}, 90 % {p90:.2e}, max {max:.2e} rad"
        );
    }
    println!(
        "ideal chains: {checked} refined singular φ, max |φ − φ₀| {worst:.2e} rad, max σ_min {worst_sigma:.2e}; {} failed",
        failures.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(checked >= 100, "{checked}");
    // Round-off decides the bounds: the pose from FK at θ6 = 0 (or |SW| = d2 + d3 − d4)
    // is singular only to ~1e-16, which separates the crossing by √1e-16 = 1e-8 (the
    // square-root law of docs/CONVENTIONS.md), and the closed form's double root of
    // condition 1 is itself only good to ~√1e-16 relative. At the refined point σ_min is
    // that small: the singular configuration to round-off.
    assert!(worst <= 1e-5, "{worst:e}");
    assert!(worst_sigma <= 1e-5, "{worst_sigma:e}");
}

/// Median, 90 % and max of `v`.
fn spread(v: &mut [f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    v.sort_by(f64::total_cmp);
    let at = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    (at(0.5), at(0.9), v[v.len() - 1])
}

#[test]
fn singular_refinement_on_calibrated_chains_finds_local_minima_of_sigma_min() {
    let arms = 20u64;
    for (mm, rad) in [(0.2, 0.001), (2.0, 0.01)] {
        let mut shifts: [Vec<f64>; 3] = Default::default();
        // Of those, the deep minima: σ_min ≤ 0.2 × σ_min at the ends of the walk.
        let mut deep: [Vec<f64>; 3] = Default::default();
        let mut ratios = Vec::new();
        let (mut refined, mut failed, mut no_start) = (0usize, Vec::new(), 0usize);
        for seed in 0..arms {
            let mut g = rng(7300 + seed);
            let ideal = random_ideal(&mut g);
            let c = random_corrections(&mut g, mm, rad);
            let cal = ideal.with_corrections(&c).unwrap();
            let chain = cal.chain().unwrap().clone();
            for (ci, cond) in [1u8, 2, 4].into_iter().enumerate() {
                for _ in 0..3 {
                    let tcp = nominal_pose(&cal, singular_theta(&mut g, cond));
                    let Ok(set) = cal.singular_set(&tcp) else {
                        continue;
                    };
                    for b in Branch::ALL {
                        for (s, r) in cal.refine_singular_set(&tcp, &set, b) {
                            let points = match r {
                                Ok(p) => p,
                                // No solution on the branch near φ₀ (a gap of the true
                                // chain): nothing there to exclude.
                                Err(redres::robot::RobotError::Chain(e))
                                    if !matches!(
                                        e,
                                        redres::chain::ChainError::NoSingularMinimum { .. }
                                    ) =>
                                {
                                    no_start += 1;
                                    continue;
                                }
                                Err(e) => {
                                    failed.push(format!(
                                        "seed {seed}, condition {cond}, φ₀ {:.6}, {b:?}: {e}",
                                        s.phi
                                    ));
                                    continue;
                                }
                            };
                            refined += 1;
                            let mut best = f64::INFINITY;
                            for p in &points {
                                // On the pose, and a local minimum along the self-motion.
                                let at = chain.fk(&p.joints);
                                assert!(
                                    at.position_error(&tcp) < 1e-9,
                                    "{}",
                                    at.position_error(&tcp)
                                );
                                assert!(at.rotation_error(&tcp) < 1e-9);
                                assert!(p.sigma_min <= p.start_sigma_min);
                                for h in [1e-4, 1e-3, -1e-4, -1e-3] {
                                    let q =
                                        redres::chain::self_motion_step(&chain, &tcp, &p.joints, h)
                                            .unwrap();
                                    let sq = sigma_on_chain(&chain, &q);
                                    assert!(
                                        sq > p.sigma_min,
                                        "seed {seed}, condition {cond}, {b:?}: σ_min {:.6e} at the refined point, {sq:.6e} at arc {h}",
                                        p.sigma_min
                                    );
                                }
                                let d = redres::wrap_to_pi(p.phi - s.phi).abs();
                                shifts[ci].push(d);
                                if p.sigma_min <= 0.2 * p.edge_sigma_min {
                                    deep[ci].push(d);
                                }
                                best = best.min(p.sigma_min);
                            }
                            // No larger than the chain's σ_min at the nominal φ₀ on the branch
                            // (the exact IK there by Newton from the nominal closed form).
                            let at_phi0 = cal
                                .ik_problem(&tcp)
                                .and_then(|p| Ok(p.solve(s.phi, b)?))
                                .ok()
                                .and_then(|seed| {
                                    let q0 = cal.to_user(&seed.joints).to_array();
                                    redres::chain::solve(&chain, &tcp, s.phi, &q0).ok()
                                })
                                .filter(|ex| {
                                    let q = Joints::try_new(ex.joints).unwrap();
                                    cal.chain_branch(&chain, &q).ok() == Some(b)
                                });
                            if let Some(ex) = at_phi0 {
                                let s0 = sigma_on_chain(&chain, &ex.joints);
                                assert!(
                                    best <= s0,
                                    "seed {seed}, condition {cond}, {b:?}: {best:e} > {s0:e}"
                                );
                                ratios.push(best / s0);
                            }
                        }
                    }
                }
            }
        }
        for (ci, cond) in [1u8, 2, 4].into_iter().enumerate() {
            let n = shifts[ci].len();
            let (med, p90, max) = spread(&mut shifts[ci]);
            let nd = deep[ci].len();
            let (dmed, dp90, dmax) = spread(&mut deep[ci]);
            println!(
                "{mm} mm / {rad} rad, condition {cond}: {n} refined singular φ, |φ − φ₀| median {med:.2e}, 90 % {p90:.2e}, max {max:.2e} rad; the {nd} deep ones: median {dmed:.2e}, 90 % {dp90:.2e}, max {dmax:.2e} rad"
            );
        }
        let (med, p90, max) = spread(&mut ratios);
        println!(
            "{mm} mm / {rad} rad: {refined} refined, {} with no bracketed minimum, {no_start} with no solution on the branch near φ₀; σ_min refined / at φ₀: median {med:.2e}, 90 % {p90:.2e}, max {max:.2e}",
            failed.len()
        );
        for f in failed.iter().take(10) {
            println!("  {f}");
        }
        assert!(refined >= 200, "{refined}");
        assert!(
            failed.len() * 20 <= refined,
            "{} failed of {refined}",
            failed.len()
        );
        // No start: Newton from the nominal closed form fails at every start near φ₀ on the
        // branch (mostly a gap of the true chain, where no candidate can be polished).
        assert!(
            no_start * 10 <= refined,
            "{no_start} without a start of {refined}"
        );
    }
}

#[test]
fn case3_on_a_calibrated_arm_keeps_the_margin_from_the_refined_singular_phi() {
    use redres::resolver;
    for (mm, rad) in [(0.2, 0.001), (2.0, 0.01)] {
        let (plan, cal, _) = case3_calibrated(mm, rad);
        let samples = plan.trajectory.sample(plan.samples).unwrap();
        let res = resolver::resolve(&cal, &samples, &plan.settings, &|| {}).unwrap();
        let nominal = resolver::resolve(&cal.nominal(), &samples, &plan.settings, &|| {}).unwrap();
        // The refinement runs in the preparation stage.
        let (tc, tn) = (res.timings, nominal.timings);
        println!(
            "Case 3, {mm} mm / {rad} rad: prepare {:.4} s (nominal robot {:.4} s), candidates {:.4} / {:.4}, DP {:.4} / {:.4}, SQP {:.4} / {:.4}, verify {:.4} / {:.4}",
            tc.prepare, tn.prepare, tc.candidates, tn.candidates, tc.global, tn.global, tc.qp, tn.qp, tc.verify, tn.verify
        );
        let chain = cal.chain().unwrap();
        let margin = plan.settings.singular_margin;
        let (mut with_set, mut refined, mut nearest) = (0usize, 0usize, f64::INFINITY);
        for (i, (s, want)) in res.samples.iter().zip(&samples).enumerate() {
            // Every sample exact on the true chain, and not singular there.
            let tcp = chain.fk(&s.joints);
            assert!(
                tcp.position_error(&want.pose) <= 1e-9 && tcp.rotation_error(&want.pose) <= 1e-9
            );
            assert!(s.sigma_min >= 1e-6, "sample {i}: σ_min {:e}", s.sigma_min);
            let set = cal.singular_set(&want.pose).unwrap();
            if set.for_branch(res.branch).next().is_none() {
                continue;
            }
            with_set += 1;
            for (_, r) in cal.refine_singular_set(&want.pose, &set, res.branch) {
                for p in r.unwrap_or_default() {
                    refined += 1;
                    let d = redres::wrap_to_pi(s.phi - p.phi).abs();
                    nearest = nearest.min(d);
                    assert!(
                        d >= margin * (1.0 - 1e-9),
                        "sample {i}: φ {:.6} is {d:.3e} rad from the refined singular φ {:.6}",
                        s.phi,
                        p.phi
                    );
                }
            }
        }
        println!(
            "Case 3, {mm} mm / {rad} rad: {with_set} samples with a predicted singular φ on the branch, {refined} refined φ, the path ≥ {nearest:.3} rad from them (margin {margin})"
        );
    }
}
