//! Trajectories: slerp and the SO(3) spline, dense paths from CSV, time laws, joint
//! derivatives and the ROS joint trajectory.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use redres::joint_trajectory::{joint_derivatives, Duration, JointTrajectory};
use redres::path_csv;
use redres::trajectory::{
    PathKind, Sample, TimedPose, Timing, Trajectory, TrajectoryError, Waypoint,
};
use redres::{wrap_to_pi, Pose};
use std::f64::consts::{PI, TAU};
use std::fmt::Write as _;

fn wp(t: f64, pose: [f64; 6]) -> Waypoint {
    Waypoint { t, pose }
}

/// Angular velocity (world frame) from central differences of R: [ω]× = Ṙ Rᵀ.
fn fd_omega(tr: &Trajectory, t: f64, h: f64) -> Vector3<f64> {
    let r = |t| *tr.evaluate(t).unwrap().pose.rotation();
    let d = (r(t + h) - r(t - h)) / (2.0 * h) * r(t).transpose();
    Vector3::new(d[(2, 1)], d[(0, 2)], d[(1, 0)])
}

fn omega(s: &Sample) -> Vector3<f64> {
    Vector3::from(s.angular_velocity)
}

/// Turned angle summed over successive samples (the length of the orientation path).
fn rotation_path_length(samples: &[Sample]) -> f64 {
    samples
        .windows(2)
        .map(|w| w[0].pose.rotation_error(&w[1].pose))
        .sum()
}

#[test]
fn linear_yaw_across_pi_turns_the_short_way_by_slerp() {
    let (a, b) = (
        [30.0, 10.0, 10.0, 0.0, 0.0, 3.0],
        [32.0, 10.0, 10.0, 0.0, 0.0, -3.0],
    );
    let short = TAU - 6.0;
    let tr = Trajectory::new(PathKind::Linear, &[wp(0.0, a), wp(10.0, b)]).unwrap();
    let s = tr.sample(201).unwrap();
    let total = s[0].pose.rotation_error(&s[200].pose);
    assert!((total - short).abs() < 1e-12, "{total}");
    assert_eq!(format!("{total:.3}"), "0.283");
    assert!((rotation_path_length(&s) - short).abs() < 1e-9);
    // Against an independent slerp: here a pure yaw 3 + u(2π − 6) about +z.
    let qa = UnitQuaternion::from_euler_angles(a[3], a[4], a[5]);
    let qb = UnitQuaternion::from_euler_angles(b[3], b[4], b[5]);
    let mut rel = qa.inverse() * qb;
    if rel.w < 0.0 {
        rel = UnitQuaternion::new_unchecked(-rel.into_inner());
    }
    for x in &s {
        let u = x.t / 10.0;
        let yaw = Rotation3::from_euler_angles(0.0, 0.0, 3.0 + u * short);
        let generic =
            (qa * UnitQuaternion::from_scaled_axis(rel.scaled_axis() * u)).to_rotation_matrix();
        assert!(
            (x.pose.rotation() - yaw.matrix()).norm() < 1e-9,
            "t = {}",
            x.t
        );
        assert!(
            (x.pose.rotation() - generic.matrix()).norm() < 1e-9,
            "t = {}",
            x.t
        );
        assert!((omega(x) - Vector3::new(0.0, 0.0, short / 10.0)).norm() < 1e-12);
        assert!((x.linear_velocity[0] - 0.2).abs() < 1e-12);
        // The RPY readout is unwrapped: continuous through ±π.
        assert!(
            (x.xyz_rpy[5] - (3.0 + u * short)).abs() < 1e-9,
            "{:?}",
            x.xyz_rpy
        );
    }
    // The per-number kind turns the long way: 6 rad.
    let rpy = Trajectory::new(PathKind::RpyLinear, &[wp(0.0, a), wp(10.0, b)]).unwrap();
    let long = rotation_path_length(&rpy.sample(201).unwrap());
    assert!((long - 6.0).abs() < 1e-9, "{long}");
}

#[test]
fn slerp_matches_a_generic_slerp_between_arbitrary_rotations() {
    let (a, b) = (
        [30.0, 10.0, 10.0, 0.7, -0.4, 2.5],
        [31.0, 12.0, 9.0, -2.0, 0.9, -1.9],
    );
    let tr = Trajectory::new(PathKind::Linear, &[wp(1.0, a), wp(4.0, b)]).unwrap();
    let qa = UnitQuaternion::from_euler_angles(a[3], a[4], a[5]);
    let qb = UnitQuaternion::from_euler_angles(b[3], b[4], b[5]);
    let mut rel = qa.inverse() * qb;
    if rel.w < 0.0 {
        rel = UnitQuaternion::new_unchecked(-rel.into_inner());
    }
    for i in 0..=50 {
        let t = 1.0 + 3.0 * i as f64 / 50.0;
        let x = tr.evaluate(t).unwrap();
        let u = (t - 1.0) / 3.0;
        let want =
            (qa * UnitQuaternion::from_scaled_axis(rel.scaled_axis() * u)).to_rotation_matrix();
        assert!((x.pose.rotation() - want.matrix()).norm() < 1e-9, "t = {t}");
        if i > 0 && i < 50 {
            assert!((omega(&x) - fd_omega(&tr, t, 1e-6)).norm() < 1e-8);
        }
    }
}

#[test]
fn a_half_turn_between_successive_poses_is_refused_naming_them() {
    let a = [30.0, 10.0, 10.0, 0.0, 0.0, 0.0];
    let b = [31.0, 10.0, 10.0, 0.0, 0.0, PI];
    for kind in [PathKind::Linear, PathKind::CubicSpline] {
        let e = Trajectory::new(kind, &[wp(0.0, a), wp(1.0, a), wp(2.0, b)]).unwrap_err();
        let msg = e.to_string();
        assert!(
            matches!(e, TrajectoryError::Waypoint { index: 2, .. }) && msg.contains("half turn"),
            "{msg}"
        );
    }
    // The per-number kinds have no such ambiguity.
    assert!(Trajectory::new(PathKind::RpyLinear, &[wp(0.0, a), wp(2.0, b)]).is_ok());
    // Just short of the half turn is a well-defined shortest rotation.
    let c = [31.0, 10.0, 10.0, 0.0, 0.0, PI - 1e-4];
    let tr = Trajectory::new(PathKind::Linear, &[wp(0.0, a), wp(2.0, c)]).unwrap();
    assert!(tr.evaluate(1.0).unwrap().angular_velocity[2] > 0.0);
}

/// Waypoints with large rotations at uneven times (Case 3's poses and one more).
fn spline_waypoints() -> Vec<Waypoint> {
    vec![
        wp(0.0, [30.0, 20.0, 10.0, 0.0, 0.6, 0.4]),
        wp(
            20.0,
            [
                30.0,
                10.0,
                10.0,
                2.2840123686637015,
                0.7157731625672088,
                -0.7327124691701608,
            ],
        ),
        wp(45.0, [30.0, 0.0, 10.0, 0.2, 0.3, 0.5]),
        wp(70.0, [30.0, 10.0, 10.0, 0.6, 0.4, 1.2]),
        wp(100.0, [28.0, 15.0, 12.0, -2.9, -0.2, 3.0]),
    ]
}

#[test]
fn cubic_spline_orientation_passes_every_waypoint_and_is_c2() {
    let w = spline_waypoints();
    let tr = Trajectory::new(PathKind::CubicSpline, &w).unwrap();
    for k in &w {
        let s = tr.evaluate(k.t).unwrap();
        let want = Pose::from_xyz_rpy(k.pose).unwrap();
        assert!(s.pose.rotation_error(&want) < 1e-12, "t = {}", k.t);
        assert!(s.pose.position_error(&want) < 1e-12, "t = {}", k.t);
    }
    // The analytic ω is the derivative of R.
    for i in 1..100 {
        let t = i as f64 + 0.37;
        let s = tr.evaluate(t).unwrap();
        assert!(
            (omega(&s) - fd_omega(&tr, t, 1e-5)).norm() < 1e-8,
            "t = {t}"
        );
    }
    // ω and α = ω̇ continuous across the interior waypoints: one-sided differences on each
    // side agree to O(ε); the jump test can fail, as `linear` shows below.
    let eps = 1e-5;
    let w_at = |tr: &Trajectory, t: f64| omega(&tr.evaluate(t).unwrap());
    let mut largest_alpha: f64 = 0.0;
    for k in &w[1..w.len() - 1] {
        let (l1, l2) = (w_at(&tr, k.t - eps), w_at(&tr, k.t - 2.0 * eps));
        let (r1, r2) = (w_at(&tr, k.t + eps), w_at(&tr, k.t + 2.0 * eps));
        assert!((l1 - r1).norm() < 1e-6, "ω jumps at t = {}", k.t);
        let (al, ar) = ((l1 - l2) / eps, (r2 - r1) / eps);
        largest_alpha = largest_alpha.max(al.norm());
        assert!(
            (al - ar).norm() < 1e-6,
            "α jumps at t = {}: {al:?} vs {ar:?}",
            k.t
        );
    }
    assert!(
        largest_alpha > 1e-3,
        "a trivial path would pass: {largest_alpha}"
    );
    // Natural start: s̈ = 0 and s = 0 there, so α = 0 (at the end s̈ = 0 but s ≠ 0: α is
    // the exponential map's term R₀·J̇_l(s)·ṡ, quadratic in ṡ, not 0).
    let t0 = tr.time_span().0;
    let a0 = ((w_at(&tr, t0 + 2.0 * eps) - w_at(&tr, t0 + eps)) / eps).norm();
    assert!(a0 < 1e-5 * largest_alpha, "{a0:.3e}");
    // The same check sees the kink of the piecewise slerp.
    let lin = Trajectory::new(PathKind::Linear, &w).unwrap();
    let k = w[2].t;
    assert!((w_at(&lin, k - eps) - w_at(&lin, k + eps)).norm() > 1e-2);
}

#[test]
fn cubic_spline_with_two_waypoints_is_the_slerp() {
    let w = spline_waypoints();
    let two = [w[0], wp(10.0, w[2].pose)];
    let spline = Trajectory::new(PathKind::CubicSpline, &two).unwrap();
    let lin = Trajectory::new(PathKind::Linear, &two).unwrap();
    for i in 0..=20 {
        let t = i as f64 * 0.5;
        let (a, b) = (spline.evaluate(t).unwrap(), lin.evaluate(t).unwrap());
        assert!(a.pose.rotation_error(&b.pose) < 1e-12);
        assert!((omega(&a) - omega(&b)).norm() < 1e-12);
    }
}

#[test]
fn rpy_kinds_keep_the_per_number_interpolation_and_its_velocity() {
    let w = spline_waypoints();
    let tr = Trajectory::new(PathKind::RpyCubicSpline, &w).unwrap();
    for k in &w {
        let s = tr.evaluate(k.t).unwrap();
        assert_eq!(s.xyz_rpy, k.pose, "knot values are exact");
    }
    for i in 1..50 {
        let t = i as f64 * 2.0 + 0.1;
        let s = tr.evaluate(t).unwrap();
        assert_eq!(s.pose, Pose::from_xyz_rpy(s.xyz_rpy).unwrap());
        assert!(
            (omega(&s) - fd_omega(&tr, t, 1e-5)).norm() < 1e-8,
            "t = {t}"
        );
    }
}

#[test]
fn every_kind_and_timing_has_velocities_that_are_the_derivatives_of_its_poses() {
    let w = spline_waypoints();
    for kind in [
        PathKind::Linear,
        PathKind::CubicSpline,
        PathKind::RpyLinear,
        PathKind::RpyCubicSpline,
    ] {
        for timing in [Timing::AsGiven, Timing::RestToRest] {
            let tr = Trajectory::new(kind, &w).unwrap().with_timing(timing);
            let h = 1e-5;
            for i in 1..40 {
                let t = i as f64 * 2.5 + 0.3;
                let s = tr.evaluate(t).unwrap();
                let p = |t| *tr.evaluate(t).unwrap().pose.position();
                let v = (p(t + h) - p(t - h)) / (2.0 * h);
                assert!(
                    (v - Vector3::from(s.linear_velocity)).norm() < 1e-6,
                    "{kind:?} {timing:?} t = {t}"
                );
                assert!(
                    (omega(&s) - fd_omega(&tr, t, h)).norm() < 1e-7,
                    "{kind:?} {timing:?} t = {t}"
                );
            }
            let s = tr.sample(101).unwrap();
            if timing == Timing::RestToRest {
                for x in [&s[0], &s[100]] {
                    assert_eq!(x.linear_velocity.map(f64::abs), [0.0; 3]);
                    assert_eq!(x.angular_velocity.map(f64::abs), [0.0; 3]);
                }
            }
            // Same path under both timings: the end poses agree exactly.
            let first = Trajectory::new(kind, &w).unwrap().sample(101).unwrap();
            assert_eq!(first[100].pose, s[100].pose);
            assert_eq!(first[0].pose, s[0].pose);
        }
    }
}

#[test]
fn evaluate_refuses_times_outside_the_span() {
    let tr = Trajectory::new(PathKind::CubicSpline, &spline_waypoints()).unwrap();
    for t in [-1e-9, 100.0 + 1e-9, f64::NAN] {
        let e = tr.evaluate(t).unwrap_err().to_string();
        assert!(e.contains("outside the trajectory's span [0, 100]"), "{e}");
    }
}

/// Helix with a turning tool: the i-th of n rows (t not uniform).
fn helix_pose(i: usize, n: usize) -> (f64, Pose) {
    let u = i as f64 / (n - 1) as f64;
    let t = 20.0 * u + 0.5 * (PI * u).sin();
    let th = 4.0 * TAU * u;
    let p = Vector3::new(35.0 + 6.0 * th.cos(), 6.0 * th.sin(), 8.0 + 6.0 * u);
    // The tool turns about its approach while the approach precesses.
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), th)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.4 + 0.2 * (3.0 * th).sin())
        * Rotation3::from_axis_angle(&Vector3::z_axis(), 2.0 * th);
    (t, Pose::try_from_matrix(*r.matrix(), p).unwrap())
}

fn helix_csv(n: usize, matrix: bool) -> String {
    let mut s = String::from(if matrix {
        "t,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z\n"
    } else {
        "t,x,y,z,roll,pitch,yaw\n"
    });
    for i in 0..n {
        let (t, pose) = helix_pose(i, n);
        let _ = write!(s, "{t}");
        if matrix {
            let r = pose.rotation();
            for row in 0..3 {
                for col in 0..3 {
                    let _ = write!(s, ",{}", r[(row, col)]);
                }
            }
            let p = pose.position();
            let _ = writeln!(s, ",{},{},{}", p.x, p.y, p.z);
        } else {
            let v = pose.to_xyz_rpy();
            let _ = writeln!(s, ",{},{},{},{},{},{}", v[0], v[1], v[2], v[3], v[4], v[5]);
        }
    }
    s
}

#[test]
fn a_2000_row_helix_csv_parses_and_the_path_reproduces_every_row() {
    let n = 2000;
    for matrix in [true, false] {
        let rows = path_csv::parse(&helix_csv(n, matrix)).unwrap();
        assert_eq!(rows.rows.len(), n);
        assert_eq!(rows.lines[n - 1], n as u64 + 1);
        let tr = Trajectory::from_poses(&rows.rows).unwrap();
        let mut worst: (f64, f64) = (0.0, 0.0);
        for i in 0..n {
            let (t, want) = helix_pose(i, n);
            assert_eq!(rows.rows[i].t, t);
            let s = tr.evaluate(t).unwrap();
            worst.0 = worst.0.max(s.pose.position_error(&want));
            worst.1 = worst.1.max(s.pose.rotation_error(&want));
        }
        assert!(
            worst.0 < 1e-9 && worst.1 < 1e-9,
            "{worst:?} (matrix = {matrix})"
        );
        // Sampled at its rows, the path is the rows.
        let at_rows = tr.sample_at(&tr.knot_times()).unwrap();
        assert_eq!(at_rows.len(), n);
        for (s, r) in at_rows.iter().zip(&rows.rows) {
            assert_eq!(s.t, r.t);
            assert!(s.pose.position_error(&r.pose) < 1e-9 && s.pose.rotation_error(&r.pose) < 1e-9);
        }
        // Between rows: straight line + slerp of the two rows.
        let (a, b) = (rows.rows[700], rows.rows[701]);
        let m = tr.evaluate(0.5 * (a.t + b.t)).unwrap();
        let want = a.pose.position().lerp(b.pose.position(), 0.5);
        assert!((m.pose.position() - want).norm() < 1e-9);
        let qa = UnitQuaternion::from_rotation_matrix(a.pose.rotation3());
        let qb = UnitQuaternion::from_rotation_matrix(b.pose.rotation3());
        let mid = qa.try_slerp(&qb, 0.5, 0.0).unwrap().to_rotation_matrix();
        assert!((m.pose.rotation() - mid.matrix()).norm() < 1e-9);
    }
}

#[test]
fn a_csv_with_a_decreasing_time_or_a_bad_matrix_is_refused_naming_the_row() {
    let good = helix_csv(50, true);
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    // Row 18 (line 19) goes back in time.
    let mut f: Vec<String> = lines[18].split(',').map(str::to_string).collect();
    f[0] = "0.1".into();
    let mut back = lines.clone();
    back[18] = f.join(",");
    let e = path_csv::parse(&back.join("\n")).unwrap_err().to_string();
    assert!(
        e.starts_with("line 19 (row 18): time 0.1 s is not after"),
        "{e}"
    );
    // Row 30: a column scaled (not orthonormal), then a reflection (det < 0).
    let mut f: Vec<String> = lines[30].split(',').map(str::to_string).collect();
    let r11: f64 = f[1].parse().unwrap();
    f[1] = format!("{}", r11 * 1.01);
    lines[30] = f.join(",");
    let e = path_csv::parse(&lines.join("\n")).unwrap_err().to_string();
    assert!(
        e.starts_with("line 31 (row 30): r11..r33 is not a proper rotation"),
        "{e}"
    );
    let mut f: Vec<String> = good
        .lines()
        .nth(30)
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    for c in [1, 4, 7] {
        let v: f64 = f[c].parse().unwrap();
        f[c] = format!("{}", -v);
    }
    let mut refl: Vec<String> = good.lines().map(str::to_string).collect();
    refl[30] = f.join(",");
    let e = path_csv::parse(&refl.join("\n")).unwrap_err().to_string();
    assert!(
        e.starts_with("line 31 (row 30): r11..r33 is not a proper rotation")
            && e.contains("det = -1"),
        "{e}"
    );
}

#[test]
fn dense_rows_with_a_repeated_time_or_a_half_turn_are_refused_naming_the_row() {
    let row = |t, yaw| TimedPose {
        t,
        pose: Pose::from_xyz_rpy([30.0, 10.0, 10.0, 0.0, 0.0, yaw]).unwrap(),
    };
    let e = Trajectory::from_poses(&[row(0.0, 0.0), row(1.0, 0.1), row(1.0, 0.2)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("pose row 2: time 1 s is not after 1 s"), "{e}");
    let e = Trajectory::from_poses(&[row(0.0, 0.0), row(1.0, 0.1), row(2.0, 0.1 + PI)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("poses 1 and 2 (t = 2 s) are a half turn"), "{e}");
    let e = Trajectory::from_poses(&[row(0.0, 0.0)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2 poses, got 1"), "{e}");
}

/// A smooth synthetic joint path Q(τ) over τ ∈ [0, 10], with joint 7 crossing +π, and its
/// first two τ-derivatives.
fn synthetic_q(tau: f64) -> ([f64; 7], [f64; 7], [f64; 7]) {
    let mut q = [0.0; 7];
    let mut d = [0.0; 7];
    let mut dd = [0.0; 7];
    for j in 0..7 {
        let (a, w, c) = (0.5 + 0.1 * j as f64, 0.3 + 0.05 * j as f64, j as f64);
        q[j] = a * (w * tau + c).sin() + 0.02 * tau;
        d[j] = a * w * (w * tau + c).cos() + 0.02;
        dd[j] = -a * w * w * (w * tau + c).sin();
    }
    q[6] = 3.0 + 0.05 * tau;
    d[6] = 0.05;
    dd[6] = 0.0;
    (q, d, dd)
}

/// Max errors of (q̇, q̈) against the exact ones, and of q̇ against central differences of q
/// in t, for `n` samples under `timing`.
fn derivative_errors(n: usize, timing: Timing) -> (f64, f64, f64, Vec<[f64; 7]>, Vec<[f64; 7]>) {
    let (t0, t1) = (0.0, 10.0);
    let t: Vec<f64> = (0..n).map(|i| t1 * i as f64 / (n - 1) as f64).collect();
    let scales: Vec<_> = t.iter().map(|&t| timing.scale(t0, t1, t)).collect();
    // q as the resolver writes it: wrapped to (−π, π].
    let q: Vec<[f64; 7]> = scales
        .iter()
        .map(|s| synthetic_q(s.tau).0.map(wrap_to_pi))
        .collect();
    let d = joint_derivatives(&scales, &q).unwrap();
    let (mut e1, mut e2, mut ec) = (0.0f64, 0.0f64, 0.0f64);
    let h = t[1] - t[0];
    for i in 0..n {
        let s = scales[i];
        let (_, dq, ddq) = synthetic_q(s.tau);
        for j in 0..7 {
            let v = dq[j] * s.rate;
            let a = ddq[j] * s.rate * s.rate + dq[j] * s.acceleration;
            e1 = e1.max((d.velocities[i][j] - v).abs());
            e2 = e2.max((d.accelerations[i][j] - a).abs());
            if i > 0 && i + 1 < n {
                let c = wrap_to_pi(q[i + 1][j] - q[i - 1][j]) / (2.0 * h);
                ec = ec.max((d.velocities[i][j] - c).abs());
            }
        }
    }
    (e1, e2, ec, d.velocities, d.accelerations)
}

#[test]
fn rest_to_rest_joint_rates_vanish_at_the_ends_and_are_second_order() {
    let (e1, e2, ec, dq, ddq) = derivative_errors(501, Timing::RestToRest);
    for i in [0, 500] {
        for j in 0..7 {
            assert!(
                dq[i][j].abs() <= 1e-9 && ddq[i][j].abs() <= 1e-9,
                "sample {i}: {:?} {:?}",
                dq[i],
                ddq[i]
            );
        }
    }
    // Second order: doubling the samples divides every error by ≈ 4.
    let (f1, f2, fc, _, _) = derivative_errors(1001, Timing::RestToRest);
    for (name, coarse, fine) in [("dq", e1, f1), ("ddq", e2, f2), ("dq vs central", ec, fc)] {
        let ratio = coarse / fine;
        assert!(
            ratio > 3.5,
            "{name}: {coarse:.3e} → {fine:.3e} (ratio {ratio:.2})"
        );
        assert!(coarse < 1e-3, "{name}: {coarse:.3e}");
    }
    // As given on a uniform grid the interior q̇ is the central difference itself.
    let (g1, g2, gc, dq, _) = derivative_errors(501, Timing::AsGiven);
    assert!(gc < 1e-12, "{gc:.3e}");
    assert!(g1 < 1e-4 && g2 < 1e-4, "{g1:.3e} {g2:.3e}");
    assert!(dq[0][0].abs() > 0.1, "as given, the ends move");
    // Differencing in t directly is the as-given case.
    let t: Vec<f64> = (0..501).map(|i| 10.0 * i as f64 / 500.0).collect();
    let q: Vec<[f64; 7]> = t
        .iter()
        .map(|&t| synthetic_q(t).0.map(wrap_to_pi))
        .collect();
    let in_t = redres::joint_trajectory::joint_derivatives_in_time(&t, &q).unwrap();
    assert_eq!(in_t.velocities, dq);
}

#[test]
fn the_ros_joint_trajectory_has_one_point_per_sample_with_the_csv_positions() {
    let n = 257;
    let (t0, t1) = (0.0, 12.345);
    let t: Vec<f64> = (0..n).map(|i| t1 * i as f64 / (n - 1) as f64).collect();
    let scales: Vec<_> = t
        .iter()
        .map(|&t| Timing::RestToRest.scale(t0, t1, t))
        .collect();
    let q: Vec<[f64; 7]> = scales
        .iter()
        .map(|s| synthetic_q(s.tau).0.map(wrap_to_pi))
        .collect();
    let d = joint_derivatives(&scales, &q).unwrap();
    let jt = JointTrajectory::new(&t, &q, &d).unwrap();
    let text = serde_json::to_string_pretty(&jt).unwrap();
    let back: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        back["joint_names"],
        serde_json::json!(redres::urdf::JOINT_NAMES)
    );
    let points = back["points"].as_array().unwrap();
    assert_eq!(points.len(), n);
    for (i, p) in points.iter().enumerate() {
        for j in 0..7 {
            assert_eq!(p["positions"][j].as_f64().unwrap(), q[i][j]);
            assert_eq!(p["velocities"][j].as_f64().unwrap(), d.velocities[i][j]);
            assert_eq!(
                p["accelerations"][j].as_f64().unwrap(),
                d.accelerations[i][j]
            );
        }
        let ts = &p["time_from_start"];
        let secs = ts["sec"].as_f64().unwrap() + ts["nanosec"].as_f64().unwrap() * 1e-9;
        assert!((secs - t[i]).abs() <= 5.000001e-10, "{secs} vs {}", t[i]);
    }
    assert_eq!(
        points[n - 1]["time_from_start"],
        serde_json::json!({"sec": 12, "nanosec": 345_000_000})
    );
    let typed: JointTrajectory = serde_json::from_str(&text).unwrap();
    assert_eq!(typed, jt);
    assert_eq!(Duration::from_seconds(-1e-3), None);
    assert_eq!(Duration::from_seconds(3e9), None);
    // Bad input names the sample.
    let mut bad = q.clone();
    bad[9][4] = f64::NAN;
    let e = joint_derivatives(&scales, &bad).unwrap_err().to_string();
    assert!(e.contains("sample 9: q5 is not finite"), "{e}");
    let e = JointTrajectory::new(&t[..10], &q, &d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("positions: 257 entries for 10 samples"), "{e}");
}

#[test]
fn rotation_matrices_from_the_path_are_orthonormal() {
    let tr = Trajectory::new(PathKind::CubicSpline, &spline_waypoints()).unwrap();
    for s in tr.sample(301).unwrap() {
        let r = s.pose.rotation();
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-13);
        assert!((r.determinant() - 1.0).abs() < 1e-13);
    }
}

/// A scratch directory for a config and its CSV path.
fn scratch(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("redres-traj-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CSV_CONFIG: &str = r#"
[trajectory]
kind = "csv"
file = "path.csv"

[candidates]
count = 360
singular_margin = 0.05
min_manipulability = 1.0
branch = [1, 1, 1]

[weights]
manipulability = 1.0
travel = 0.01
joint_weights = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
theta2_hold = 0.0
smoothness = 0.0

[dp]
max_phi_step = 0.1
"#;

#[test]
fn a_2000_row_csv_config_plans_and_fk_of_every_sample_is_its_row() {
    let n = 2000;
    let dir = scratch("csv2000");
    std::fs::write(dir.join("path.csv"), helix_csv(n, true)).unwrap();
    std::fs::write(dir.join("plan.toml"), CSV_CONFIG).unwrap();
    let plan = redres::config::load(&dir.join("plan.toml")).unwrap();
    assert!(plan.at_rows);
    assert_eq!(plan.samples, n);
    let run = redres::plan::run(&plan, &|| {}).unwrap();
    assert_eq!(run.resolution.samples.len(), n);
    let (mut pe, mut re): (f64, f64) = (0.0, 0.0);
    for (i, r) in run.resolution.samples.iter().enumerate() {
        let (t, want) = helix_pose(i, n);
        assert_eq!(r.t, t);
        let q = redres::Joints::try_new(r.joints).unwrap();
        let got = redres::fk::fk(&plan.robot.model_arm(), &q);
        pe = pe.max(got.position_error(&want));
        re = re.max(got.rotation_error(&want));
    }
    println!("2000-row CSV plan: FK vs rows max {pe:.2e} mm, {re:.2e} rad");
    assert!(pe < 1e-9 && re < 1e-9, "{pe:e} mm, {re:e} rad");
    // summary.json says where the path came from, not 2000 "waypoints".
    let tr = &redres::plan::summary_json(&plan, &run.resolution)["trajectory"];
    assert_eq!(tr["kind"], "csv", "{tr}");
    assert_eq!(tr["file"], dir.join("path.csv").display().to_string());
    assert_eq!(tr["rows"], n);
    assert_eq!(tr["between_rows"], "linear");
    assert!(tr.get("waypoints").is_none(), "{tr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_csv_config_with_a_bad_row_names_the_file_and_line() {
    let dir = scratch("csvbad");
    let good = helix_csv(50, true);
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    let mut f: Vec<String> = lines[18].split(',').map(str::to_string).collect();
    f[0] = "0.1".into();
    lines[18] = f.join(",");
    std::fs::write(dir.join("path.csv"), lines.join("\n")).unwrap();
    std::fs::write(dir.join("plan.toml"), CSV_CONFIG).unwrap();
    let e = redres::config::load(&dir.join("plan.toml"))
        .unwrap_err()
        .to_string();
    let csv = dir.join("path.csv");
    assert!(
        e.contains(&format!("{}", csv.display()))
            && e.contains("line 19 (row 18)")
            && e.contains("trajectory.file"),
        "{e}"
    );
    // A half turn between rows (found by the path, not the parser): its line is named.
    let mut s = String::from("t,x,y,z,roll,pitch,yaw\n");
    for (i, yaw) in [0.0, 0.1, 0.1 + PI].iter().enumerate() {
        let _ = writeln!(s, "{i},30,10,10,0,0,{yaw}");
    }
    std::fs::write(dir.join("path.csv"), s).unwrap();
    let e = redres::config::load(&dir.join("plan.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 4: trajectory.file: (row 2)"), "{e}");
    // A missing file names its path (relative to the config's folder).
    std::fs::remove_file(&csv).unwrap();
    let e = redres::config::load(&dir.join("plan.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(&format!("{}", csv.display())), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn csv_table(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn a_rest_to_rest_plan_writes_zero_rates_at_the_ends_and_a_ros_trajectory_equal_to_the_csv() {
    let dir = scratch("rest");
    let cfg = dir.join("c.toml");
    let text = crate::resolver::GOOD_CONFIG
        .replace("samples = 21", "samples = 201\ntiming = \"rest_to_rest\"");
    std::fs::write(&cfg, text).unwrap();
    let out_dir = dir.join("out");
    let out = crate::cli::redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--no-figures",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) =
        csv_table(&std::fs::read_to_string(out_dir.join("trajectory.csv")).unwrap());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(header.len(), 27);
    let n = rows.len();
    assert_eq!(n, 201);
    for i in [0, n - 1] {
        for j in 1..=7 {
            let (dq, ddq) = (
                rows[i][col(&format!("dq{j}"))],
                rows[i][col(&format!("ddq{j}"))],
            );
            assert!(
                dq.abs() <= 1e-9 && ddq.abs() <= 1e-9,
                "sample {i} joint {j}: {dq:e} {ddq:e}"
            );
        }
    }
    // Inside, dq against central differences of q in t (second order where φ is smooth in τ).
    let mut worst: f64 = 0.0;
    let mut worst_mid: f64 = 0.0;
    for i in 1..n - 1 {
        for j in 1..=7 {
            let c = col(&format!("q{j}"));
            let dt = rows[i + 1][0] - rows[i - 1][0];
            let fd = wrap_to_pi(rows[i + 1][c] - rows[i - 1][c]) / dt;
            let e = (rows[i][col(&format!("dq{j}"))] - fd).abs();
            worst = worst.max(e);
            if (n / 10..n - n / 10).contains(&i) {
                worst_mid = worst_mid.max(e);
            }
        }
    }
    println!("rest_to_rest 201 samples: |dq − central difference| max {worst:.3e} rad/s, middle 80 % {worst_mid:.3e}");
    assert!(worst_mid < 1e-3, "{worst_mid:e}");
    // joint_trajectory.json: N points, positions = the CSV's q, rates = its dq, ddq.
    let jt: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("joint_trajectory.json")).unwrap())
            .unwrap();
    let names: Vec<&str> = jt["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(names, redres::urdf::JOINT_NAMES);
    let points = jt["points"].as_array().unwrap();
    assert_eq!(points.len(), n);
    for (p, r) in points.iter().zip(&rows) {
        for j in 0..7 {
            assert_eq!(
                p["positions"][j].as_f64().unwrap(),
                r[col(&format!("q{}", j + 1))]
            );
            assert_eq!(
                p["velocities"][j].as_f64().unwrap(),
                r[col(&format!("dq{}", j + 1))]
            );
            assert_eq!(
                p["accelerations"][j].as_f64().unwrap(),
                r[col(&format!("ddq{}", j + 1))]
            );
        }
        let tfs = &p["time_from_start"];
        let secs = tfs["sec"].as_f64().unwrap() + 1e-9 * tfs["nanosec"].as_f64().unwrap();
        assert!((secs - (r[0] - rows[0][0])).abs() < 1e-9);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plan_text_says_when_the_sqp_stopped_at_its_cap_and_shows_weighted_costs() {
    let dir = scratch("cap");
    let cfg = dir.join("c.toml");
    let text = format!(
        "{}\n[qp]\nmax_iterations = 1\n",
        crate::resolver::GOOD_CONFIG
    );
    std::fs::write(&cfg, text).unwrap();
    let out_dir = dir.join("out");
    let out = crate::cli::redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--no-figures",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("QP: stopped at the iteration cap (1), not converged"),
        "{stdout}"
    );
    assert!(stdout.contains("travel 1 x "), "{stdout}");
    assert!(stdout.contains("wall time (s): sampling "), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "max_iterations");
    assert_eq!(summary["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(
        summary["trajectory"]["waypoints"].as_array().unwrap().len(),
        2
    );
    assert_eq!(summary["joint_limits"].as_array().unwrap().len(), 7);
    assert_eq!(summary["settings"]["qp"]["max_iterations"], 1);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_writes_one_row_per_value_the_velocity_reference_and_the_figure() {
    let dir = scratch("sweep");
    let cfg = dir.join("c.toml");
    std::fs::write(&cfg, crate::resolver::GOOD_CONFIG).unwrap();
    let out_dir = dir.join("out");
    let out = crate::cli::redres(&[
        "sweep",
        cfg.to_str().unwrap(),
        "--weight",
        "travel=0,0.5,2",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (header, rows) = {
        let text = std::fs::read_to_string(out_dir.join("sweep.csv")).unwrap();
        let mut l = text.lines();
        let h: Vec<String> = l.next().unwrap().split(',').map(str::to_string).collect();
        let r: Vec<Vec<String>> = l
            .map(|x| x.split(',').map(str::to_string).collect())
            .collect();
        (h, r)
    };
    assert_eq!(header[1], "travel");
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[3][0], "velocity");
    let travel: Vec<f64> = rows[..3].iter().map(|r| r[4].parse().unwrap()).collect();
    // More weight on travel never gives more travel.
    assert!(
        travel[0] >= travel[1] - 1e-9 && travel[1] >= travel[2] - 1e-9,
        "{travel:?}"
    );
    let png = std::fs::read(out_dir.join("travel_sweep.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // Deterministic: a second run gives the same table.
    let again = crate::cli::redres(&[
        "sweep",
        cfg.to_str().unwrap(),
        "--weight",
        "travel=0,0.5,2",
        "--out",
        dir.join("out2").to_str().unwrap(),
    ]);
    assert!(again.status.success());
    assert_eq!(
        std::fs::read(out_dir.join("sweep.csv")).unwrap(),
        std::fs::read(dir.join("out2").join("sweep.csv")).unwrap()
    );
    let bad = crate::cli::redres(&[
        "sweep",
        cfg.to_str().unwrap(),
        "--weight",
        "speed=1",
        "--out",
        "x",
    ]);
    crate::cli::assert_one_line_error(&bad, "weights.speed");
    std::fs::remove_dir_all(&dir).unwrap();
}
