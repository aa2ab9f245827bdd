//! Moving obstacles (issue 22: obstacles "can optionally move rigidly with time"),
//! `configs/case5.toml`: Case 3's path with a ball that moves across the obstacle-free
//! plan's elbow path. By this file's own distance code (`collision_geometry`, not parry)
//! and its own placement of the ball at each sample's time (c(t) = c₀ + v·(t − t₀), read
//! from the config's TOML by this file):
//! - the obstacle-free plan runs into the moving ball;
//! - the collision-aware plan keeps `min_clearance` at every sample against the ball where
//!   it is at that sample's time, and reports that clearance;
//! - the plan made with the ball held still where it starts differs, and runs into the
//!   moving ball (a plan that ignored the motion would be unsafe);
//! - the same motion given as a pose per waypoint (`poses`, interpolated as the path is)
//!   is placed as the velocity places it;
//! - bad motion input is named by its key and line.

use crate::collision_geometry::own_clearance;
use nalgebra::Vector3;
use redres::collision::{Link, Skeleton};
use redres::config::RawConfig;
use redres::{config, plan, Error, Joints};
use std::path::Path;

type V = Vector3<f64>;

fn case5_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case5.toml"))
        .unwrap()
}

fn run(text: &str) -> Result<plan::PlanResult, Error> {
    let p = RawConfig::parse(text)?.validate()?;
    plan::run(&p, &|| {})
}

/// The largest φ difference between two plans of the same path, sample by sample, rad.
fn largest_phi_difference(a: &plan::PlanResult, b: &plan::PlanResult) -> f64 {
    a.resolution
        .samples
        .iter()
        .zip(&b.resolution.samples)
        .map(|(a, b)| redres::wrap_to_pi(a.phi - b.phi).abs())
        .fold(0.0, f64::max)
}

/// A ball of the config, read by this test: its centre as given, radius and velocity
/// (mm/s, zero when it has none).
struct Ball {
    center: V,
    radius: f64,
    velocity: V,
}

fn balls_of(text: &str) -> Vec<Ball> {
    let t: toml::Table = toml::from_str(text).unwrap();
    let v3 = |v: &toml::Value| {
        let a: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).unwrap())
            .collect();
        V::new(a[0], a[1], a[2])
    };
    t["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            assert_eq!(o["shape"].as_str(), Some("sphere"));
            Ball {
                center: v3(&o["center"]),
                radius: o["radius"].as_float().unwrap(),
                velocity: o.get("velocity").map_or(V::zeros(), v3),
            }
        })
        .collect()
}

/// The balls where they are at time `t` (s), the path starting at `t0`.
fn placed(balls: &[Ball], t: f64, t0: f64) -> Vec<(V, f64)> {
    balls
        .iter()
        .map(|b| (b.center + b.velocity * (t - t0), b.radius))
        .collect()
}

/// The test's own least clearance of every sample of a run against the balls at the
/// sample's time.
fn own_per_sample(run: &plan::PlanResult, balls: &[Ball]) -> Vec<f64> {
    let robot = redres::robot::Robot::paper();
    let radii = Link::ALL.map(|l| redres::collision::LinkRadii::DEFAULT.get(l));
    let t0 = run.resolution.samples[0].t;
    run.resolution
        .samples
        .iter()
        .map(|s| {
            let sk = Skeleton::of(&robot, &Joints::try_new(s.joints).unwrap()).unwrap();
            own_clearance(sk.points(), &radii, &placed(balls, s.t, t0))
        })
        .collect()
}

/// The config without its obstacles' motion (each ball held where it is given).
fn held_still(text: &str) -> String {
    let out: Vec<&str> = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("velocity"))
        .collect();
    out.join("\n")
}

#[test]
fn a_moving_ball_is_avoided_where_it_is_at_each_sample_and_a_still_ball_s_plan_would_hit_it() {
    let text = case5_text();
    let balls = balls_of(&text);
    assert!(!balls.is_empty() && balls.iter().any(|b| b.velocity != V::zeros()));
    let p = RawConfig::parse(&text).unwrap().validate().unwrap();
    let check = p.collision.clone().expect("case5 has a collision check");
    let min = check.min_clearance();
    assert!(min > 0.0);
    assert_eq!(
        check.scene().radii(),
        &redres::collision::LinkRadii::DEFAULT
    );
    assert_eq!(check.scene().self_pairs().len(), 6, "own code checks all 6");

    // The collision-aware plan: every sample keeps min_clearance against the ball where
    // it is at that sample's time, and reports the clearance this test measures.
    let aware = plan::run(&p, &|| {}).unwrap();
    let own = own_per_sample(&aware, &balls);
    let per = aware.resolution.clearance.as_ref().unwrap();
    assert_eq!(per.len(), own.len());
    for (k, (&d, c)) in own.iter().zip(per).enumerate() {
        assert!(d >= min - 1e-9, "sample {k}: own clearance {d} < {min}");
        assert!(
            (d - c.distance).abs() < 1e-6,
            "sample {k}: own {d}, reported {}",
            c.distance
        );
    }
    let v = &aware.resolution.verification;
    assert!(v.max_pos_err < 1e-6 && v.max_rot_err < 1e-6, "{v:?}");

    // The obstacle-free plan runs into the moving ball.
    let free = plan::run(
        &config::Plan {
            collision: None,
            ..p.clone()
        },
        &|| {},
    )
    .unwrap();
    let free_own = own_per_sample(&free, &balls);
    let worst_free = free_own.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        worst_free < 0.0,
        "the free plan misses the ball: {worst_free}"
    );

    // The plan for the ball held still where it starts: a different φ(t), which runs into
    // the moving ball.
    let still_text = held_still(&text);
    assert!(balls_of(&still_text)
        .iter()
        .all(|b| b.velocity == V::zeros()));
    let still = run(&still_text).unwrap();
    let still_own = own_per_sample(&still, &balls);
    let worst_still = still_own.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        worst_still < min,
        "the still ball's plan keeps the moving ball's clearance: {worst_still}"
    );
    let dphi = largest_phi_difference(&aware, &still);
    assert!(dphi > 0.05, "the two plans agree to {dphi} rad");
    let still_vs_free = largest_phi_difference(&free, &still);
    let worst = own.iter().copied().fold(f64::INFINITY, f64::min);
    let (mf, ma) = (free.resolution.verification.omega_mean, v.omega_mean);
    println!(
        "case5: moving ball: free plan worst {worst_free:.3} mm ({} samples < 0), still-ball plan worst {worst_still:.3} mm against the moving ball, aware worst {worst:.3} mm (min {min}); φ differs from the still-ball plan's by up to {dphi:.3} rad (still-ball vs free: {still_vs_free:.2e} rad); mean ω {mf:.1} → {ma:.1} mm³ ({:.4})",
        free_own.iter().filter(|&&d| d < 0.0).count(),
        ma / mf
    );
}

/// Case 5 short (121 samples, 360 candidates), its ball's velocity given instead as a
/// displacement per waypoint: v·(t_k − t₀) at waypoint k. A natural cubic spline
/// (`rpy_cubic_spline`, the path's kind) through values linear in t is that line, so the
/// poses place the ball as the velocity does, to round-off.
#[test]
fn poses_per_waypoint_place_the_ball_as_the_path_is_interpolated() {
    let text = case5_text()
        .replace("samples = 1000 ", "samples = 121 ")
        .replace("count = 1440 ", "count = 360 ");
    assert!(text.contains("samples = 121") && text.contains("count = 360"));
    let balls = balls_of(&text);
    let p = RawConfig::parse(&text).unwrap().validate().unwrap();
    let knots = p.trajectory.knot_times();
    let t0 = knots[0];
    // The k-th `velocity` line is the k-th moving ball's.
    let mut moving = balls.iter().filter(|b| b.velocity != V::zeros());
    let mut as_poses = String::new();
    for l in text.lines() {
        if l.trim_start().starts_with("velocity") {
            let v = moving.next().unwrap().velocity;
            let poses: Vec<String> = knots
                .iter()
                .map(|&t| {
                    let d = v * (t - t0);
                    format!("[{:?}, {:?}, {:?}, 0, 0, 0]", d.x, d.y, d.z)
                })
                .collect();
            as_poses.push_str(&format!("poses = [{}]\n", poses.join(", ")));
        } else {
            as_poses.push_str(l);
            as_poses.push('\n');
        }
    }
    assert!(as_poses.contains("poses = "));
    let by_velocity = run(&text).unwrap();
    let by_poses = run(&as_poses).unwrap();
    for r in [&by_velocity, &by_poses] {
        let own = own_per_sample(r, &balls);
        let per = r.resolution.clearance.as_ref().unwrap();
        let min = p.collision.as_ref().unwrap().min_clearance();
        for (k, (&d, c)) in own.iter().zip(per).enumerate() {
            assert!(d >= min - 1e-9, "sample {k}: own clearance {d} < {min}");
            assert!(
                (d - c.distance).abs() < 1e-6,
                "sample {k}: own {d}, reported {}",
                c.distance
            );
        }
    }
}

#[test]
fn bad_motion_input_names_the_key_and_line() {
    let base = case5_text()
        .replace("samples = 1000 ", "samples = 21 ")
        .replace("count = 1440 ", "count = 90 ");
    let line_of = |text: &str, needle: &str| {
        1 + text
            .lines()
            .position(|l| l.contains(needle))
            .expect("needle")
    };
    let ball = |extra: &str| {
        format!(
            "{base}\n[[obstacles]]\nshape = \"sphere\"\ncenter = [0, 0, 90]\nradius = 1\n{extra}\n"
        )
    };
    let n = balls_of(&base).len();
    let cases: Vec<(String, String, &str)> = vec![
        (ball("velocity = [1, nan, 0]"), format!("obstacles[{n}].velocity[1]"), "velocity = [1, nan, 0]"),
        (ball("velocity = [1, 0]"), format!("obstacles[{n}].velocity"), "velocity = [1, 0]"),
        (
            ball("angular_velocity = [0, 0, inf]"),
            format!("obstacles[{n}].angular_velocity[2]"),
            "angular_velocity = [0, 0, inf]",
        ),
        (
            ball("poses = [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]]"),
            format!("obstacles[{n}].poses"),
            "poses =",
        ),
        (
            ball("poses = [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]]"),
            format!("obstacles[{n}].poses[1]"),
            "poses =",
        ),
        (
            ball("poses = [[0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [0, 0, nan, 0, 0, 0], [0, 0, 0, 0, 0, 0]]"),
            format!("obstacles[{n}].poses[2][2]"),
            "poses =",
        ),
        (
            ball("velocity = [1, 0, 0]\nposes = [[0, 0, 0, 0, 0, 0]]"),
            format!("obstacles[{n}].poses"),
            "poses =",
        ),
        (
            ball("velocty = [1, 0, 0]"),
            "velocty".to_string(),
            "velocty",
        ),
        (
            // Case 5's own ball (obstacles[0]) under a time law that retimes the samples.
            base.replace("[trajectory]\n", "[trajectory]\ntiming = \"time_optimal\"\n")
                .replace(
                    "[constraints]\n",
                    "[constraints]\nmax_joint_speed = 1.0\nmax_joint_acceleration = 1.0\n",
                ),
            "obstacles[0].velocity".to_string(),
            "velocity = [0.0, 0.0, -1.0]",
        ),
    ];
    for (text, key, needle) in cases {
        let e = match RawConfig::parse(&text).and_then(|r| r.validate()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {key}"),
        };
        let line = line_of(&text, needle);
        assert!(e.contains(&format!("line {line}")), "{key}: {e}");
        assert!(e.contains(&key), "{key}: {e}");
    }
}
