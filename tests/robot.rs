//! The robot model above the arm: defaults exact, IK∘FK over random robots, recover,
//! Jacobian at the TCP, 2π-representatives and continuous paths.

use crate::util::rng;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use redres::config::RobotSpec;
use redres::robot::{Limits, Robot, RobotError};
use redres::{fk, ik, jacobian, Branch, Geometry, JointLimit, Joints, Pose, Sign};
use std::f64::consts::PI;

fn random_pose(g: &mut ChaCha8Rng, reach: f64) -> Pose {
    Pose::from_xyz_rpy([
        g.gen_range(-reach..reach),
        g.gen_range(-reach..reach),
        g.gen_range(-reach..reach),
        g.gen_range(-PI..PI),
        g.gen_range(-PI / 2.0..PI / 2.0),
        g.gen_range(-PI..PI),
    ])
    .unwrap()
}

/// A random robot: geometry in [1, 100] mm, base within 500 mm, tool within 50 mm, any
/// orientations, offsets in (−π, π], random directions.
pub fn random_robot(g: &mut ChaCha8Rng) -> Robot {
    let d: [f64; 4] = std::array::from_fn(|_| g.gen_range(1.0..100.0));
    let offsets: [f64; 7] = std::array::from_fn(|_| g.gen_range(-PI..PI));
    let dirs: [Sign; 7] = std::array::from_fn(|_| {
        if g.gen_bool(0.5) {
            Sign::Pos
        } else {
            Sign::Neg
        }
    });
    Robot::new(Geometry::new(d[0], d[1], d[2], d[3]).unwrap())
        .with_base(random_pose(g, 500.0))
        .with_tool(random_pose(g, 50.0))
        .with_joint_offsets(offsets)
        .unwrap()
        .with_joint_directions(dirs)
}

fn random_user_joints(g: &mut ChaCha8Rng, span: f64) -> Joints {
    Joints::try_new(std::array::from_fn(|_| g.gen_range(-span..span))).unwrap()
}

#[test]
fn defaults_reproduce_the_arm_bit_for_bit() {
    let robot = Robot::paper();
    let arm = redres::Arm::paper();
    let mut g = rng(100);
    for _ in 0..2000 {
        let q = random_user_joints(&mut g, PI);
        let f = robot.fk(&q);
        assert_eq!(f.tcp, fk::fk(&arm, &q));
        assert_eq!(f.wrist, f.tcp);
        assert_eq!(robot.jacobian_tcp(&q), jacobian::jacobian(&arm, &q));
        assert_eq!(robot.dexterity(&q), jacobian::dexterity(&arm, &q));
        let Ok(r) = ik::recover(&arm, &q) else {
            continue;
        };
        let rr = robot.recover(&q).unwrap();
        assert_eq!((rr.tcp, rr.phi, rr.branch), (r.pose, r.phi, r.branch));
        let ours = robot.ik_all(&rr.tcp, rr.phi, None).unwrap();
        let theirs = ik::solve_all(&arm, &r.pose, r.phi).unwrap();
        for (a, b) in ours.iter().zip(theirs.iter()) {
            assert_eq!(a.joints, b.joints);
            assert_eq!(a.wrist_aligned, b.wrist_aligned);
            assert!(a.within_limits());
        }
    }
}

#[test]
fn ik_of_fk_over_random_robots_all_branches_10k() {
    // The same margins as the arm's recover test, on the model's angles: |sin θ6| ≥ 0.05,
    // |cos θ4| ≥ 0.05, W at least 1 mm from the joint-1 axis.
    let mut g = rng(101);
    let (mut worst_p, mut worst_r, mut worst_q) = (0.0f64, 0.0f64, 0.0f64);
    let mut n = 0;
    while n < 10_000 {
        let robot = random_robot(&mut g);
        let q = random_user_joints(&mut g, 2.0 * PI);
        let th = robot.to_model(&q);
        let w = *fk::fk(robot.arm(), &th).position();
        if th.as_vector()[5].sin().abs() < 0.05
            || th.as_vector()[3].cos().abs() < 0.05
            || w.x.hypot(w.y) < 1.0
        {
            continue;
        }
        n += 1;
        let tcp = robot.fk(&q).tcp;
        let r = robot.recover(&q).unwrap();
        assert!(r.tcp.position_error(&tcp) <= 1e-9 && r.tcp.rotation_error(&tcp) <= 1e-9);
        for (b, sol) in Branch::ALL
            .iter()
            .zip(robot.ik_all(&tcp, r.phi, None).unwrap())
        {
            let back = robot.fk(&sol.joints).tcp;
            worst_p = worst_p.max(back.position_error(&tcp));
            worst_r = worst_r.max(back.rotation_error(&tcp));
            if *b == r.branch {
                worst_q = worst_q.max(sol.joints.max_angle_diff(&q));
            }
        }
        let one = robot.ik(&tcp, r.phi, r.branch, Some(&q)).unwrap();
        // Seeded with q itself, the representatives are q's own angles.
        let exact = (0..7)
            .map(|j| (one.joints.as_vector()[j] - q.as_vector()[j]).abs())
            .fold(0.0, f64::max);
        worst_q = worst_q.max(exact);
    }
    println!(
        "robot IK∘FK over 10⁴ random robots × 8 branches: worst {worst_p:e} mm, {worst_r:e} rad; recover → IK joints {worst_q:e} rad"
    );
    assert!(worst_p <= 1e-9, "{worst_p:e} mm");
    assert!(worst_r <= 1e-9, "{worst_r:e} rad");
    assert!(worst_q <= 1e-9, "{worst_q:e} rad");
}

/// The rotation vector of R (axis·angle), for small angles.
fn log_small(r: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
}

#[test]
fn jacobian_at_the_tcp_matches_central_differences_and_keeps_omega() {
    let mut g = rng(102);
    for _ in 0..200 {
        let robot = random_robot(&mut g);
        let q = random_user_joints(&mut g, PI);
        let j = robot.jacobian_tcp(&q);
        let jw = robot.jacobian_wrist(&q);
        let h = 1e-6;
        let mut worst = 0.0f64;
        for c in 0..7 {
            let mut a = q.to_array();
            let mut b = q.to_array();
            a[c] += h;
            b[c] -= h;
            for (jac, pick) in [(&j, 0usize), (&jw, 1)] {
                let fa = robot.fk(&Joints::try_new(a).unwrap());
                let fb = robot.fk(&Joints::try_new(b).unwrap());
                let (pa, pb) = if pick == 0 {
                    (fa.tcp, fb.tcp)
                } else {
                    (fa.wrist, fb.wrist)
                };
                let v = (pa.position() - pb.position()) / (2.0 * h);
                let w = log_small(&(pa.rotation() * pb.rotation().transpose())) / (2.0 * h);
                for k in 0..3 {
                    worst = worst.max((jac[(k, c)] - w[k]).abs());
                    worst = worst.max((jac[(3 + k, c)] - v[k]).abs() / (1.0 + v.norm()));
                }
            }
        }
        assert!(worst < 1e-6, "FD error {worst:e}");
        let (wt, ww) = (
            jacobian::manipulability_of(&j),
            jacobian::manipulability_of(&jw),
        );
        let d = robot.dexterity(&q).manipulability;
        assert!((wt - ww).abs() <= 1e-9 * ww.max(1.0), "{wt} vs {ww}");
        assert!((ww - d).abs() <= 1e-9 * d.max(1.0), "{ww} vs {d}");
    }
}

/// Brute force over k ∈ [−6, 6]: the in-limit representative nearest the seed.
fn brute(q: f64, seed: f64, l: Option<JointLimit>) -> Option<f64> {
    (-6..=6)
        .map(|k| q + 2.0 * PI * f64::from(k))
        .filter(|v| l.is_none_or(|l| *v >= l.min() && *v <= l.max()))
        .min_by(|a, b| (a - seed).abs().total_cmp(&(b - seed).abs()))
}

#[test]
fn representative_is_the_nearest_within_limits_by_brute_force() {
    let mut g = rng(103);
    let mut none = 0;
    for _ in 0..20_000 {
        let q = g.gen_range(-PI..PI);
        let seed = g.gen_range(-7.0..7.0);
        let lo = g.gen_range(-8.0..4.0);
        let hi = lo + g.gen_range(0.0..9.0);
        let l = JointLimit::new_any(1, lo, hi).unwrap();
        for lim in [None, Some(l)] {
            let got = redres::joints::representative_near(q, seed, lim);
            let want = brute(q, seed, lim);
            match (got, want) {
                (Some(a), Some(b)) => assert!(
                    (a - b).abs() < 1e-12 || ((a - seed).abs() - (b - seed).abs()).abs() < 1e-12,
                    "q {q} seed {seed} [{lo}, {hi}]: {a} vs {b}"
                ),
                (None, None) => none += 1,
                other => panic!("q {q} seed {seed} [{lo}, {hi}]: {other:?}"),
            }
        }
    }
    assert!(
        none > 100,
        "the no-representative case was exercised {none} times"
    );
}

#[test]
fn ik_names_the_joint_without_a_representative_within_limits() {
    let robot = Robot::paper();
    let q = Joints::try_new([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1]).unwrap();
    let r = robot.recover(&q).unwrap();
    let mut lim = [None; 7];
    lim[4] = Some(JointLimit::new_any(5, 0.0, 0.5).unwrap()); // θ5 = −1.0 has none
    lim[2] = Some(JointLimit::new_any(3, 4.0, 8.0).unwrap()); // 0.9 + 2π = 7.18 fits
    let limited = robot.clone().with_limits(lim);
    let sol = limited.ik(&r.tcp, r.phi, r.branch, None).unwrap();
    assert_eq!(sol.limits, Limits::Outside { joint: 5 });
    assert!((sol.joints.as_vector()[2] - (0.9 + 2.0 * PI)).abs() < 1e-9);
    let e = limited
        .representative_within_limits(&sol.joints, None)
        .unwrap_err();
    assert!(
        matches!(e, RobotError::OutsideLimits { joint: 5, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("joint 5"), "{e}");
}

#[test]
fn continuous_path_unwraps_and_checks_limits_on_the_reached_angle() {
    // A smooth path winding joint 1 twice around and joint 5 through ±π, wrapped.
    let n = 2001;
    let truth: Vec<Joints> = (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            Joints::try_new([
                4.0 * PI * t,
                0.3,
                -0.2,
                0.1,
                PI - 0.5 + t,
                0.4 * (6.0 * t).sin(),
                -3.0 * PI * t,
            ])
            .unwrap()
        })
        .collect();
    let wrapped: Vec<Joints> = truth.iter().map(Joints::wrapped).collect();
    let robot = Robot::paper();
    let path = robot.continuous_path(&wrapped, None).unwrap();
    let mut worst = 0.0f64;
    for (a, b) in path.iter().zip(&truth) {
        for j in 0..7 {
            worst = worst.max((a.as_vector()[j] - b.as_vector()[j]).abs());
        }
    }
    assert!(worst < 1e-12, "unwrapped path off by {worst:e}");
    // Limits ±2π on joint 1: the path reaches 4π, refused at the first sample beyond 2π.
    let mut lim = [None; 7];
    lim[0] = Some(JointLimit::new_any(1, -2.0 * PI, 2.0 * PI).unwrap());
    let e = robot
        .clone()
        .with_limits(lim)
        .continuous_path(&wrapped, None)
        .unwrap_err();
    let first_out = truth
        .iter()
        .position(|q| q.as_vector()[0] > 2.0 * PI)
        .unwrap();
    assert!(
        matches!(e, RobotError::PathOutsideLimits { sample, joint: 1, .. } if sample == first_out),
        "{e}"
    );
}

#[test]
fn spec_errors_name_the_field_and_index() {
    let cases: Vec<(RobotSpec, &str)> = vec![
        (
            RobotSpec {
                base: Some(vec![0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]),
                ..Default::default()
            },
            "robot.base[2]",
        ),
        (
            RobotSpec {
                tool: Some(vec![0.0; 7]),
                ..Default::default()
            },
            "robot.tool: expected 6",
        ),
        (
            RobotSpec {
                joint_offsets: Some(vec![0.0, 0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0]),
                ..Default::default()
            },
            "robot.joint_offsets[3]",
        ),
        (
            RobotSpec {
                joint_directions: Some(vec![1, 1, 2, 1, 1, 1, 1]),
                ..Default::default()
            },
            "robot.joint_directions[2]: 2 is not a direction (1 or -1)",
        ),
        (
            RobotSpec {
                geometry: Some(vec![1.0, -2.0, 3.0, 4.0]),
                ..Default::default()
            },
            "d2",
        ),
        (
            RobotSpec {
                limits: Some(vec![redres::config::LimitSpec::Range([1.0, -1.0]); 7]),
                ..Default::default()
            },
            "joint 1",
        ),
    ];
    for (spec, want) in cases {
        let e = spec.to_robot().unwrap_err().to_string();
        assert!(e.contains(want), "{e:?} lacks {want:?}");
    }
}

#[test]
fn spec_round_trip_and_wide_limits_on_the_model_arm() {
    let mut g = rng(104);
    for _ in 0..200 {
        let robot = random_robot(&mut g);
        let back = RobotSpec::of(&robot).to_robot().unwrap();
        assert_eq!(back.joint_maps(), robot.joint_maps());
        assert!(back.base().position_error(robot.base()) < 1e-12);
        assert!(back.base().rotation_error(robot.base()) < 1e-12);
        assert!(back.tool().rotation_error(robot.tool()) < 1e-12);
    }
    // Model-space limits admit a wrapped model angle iff the user's angle has a
    // representative within the user's limits.
    let lim = JointLimit::new_any(2, -1.0, 5.0).unwrap();
    let robot = Robot::paper()
        .with_joint_offsets([0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap()
        .with_joint_directions([
            Sign::Pos,
            Sign::Neg,
            Sign::Pos,
            Sign::Pos,
            Sign::Pos,
            Sign::Pos,
            Sign::Pos,
        ])
        .with_limits([None, Some(lim), None, None, None, None, None]);
    let arm = robot.model_arm();
    for i in 0..1000 {
        let user = -PI + 2.0 * PI * f64::from(i) / 1000.0;
        let model = redres::wrap_to_pi(robot.joint_maps()[1].to_model(user));
        let mut q = [0.0; 7];
        q[1] = model;
        let admitted = arm.within_limits(&Joints::try_new(q).unwrap());
        assert_eq!(admitted, lim.admits(user), "user {user}");
    }
}
