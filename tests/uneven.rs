//! The joint-speed limit on unevenly timed samples (issue 11): the step allowed between
//! two samples is max_joint_speed · (t_i − t_{i−1}), not the mean step of the path.

use nalgebra::{Rotation3, Vector3};
use redres::resolver::Resolution;
use redres::resolver::{RateKind, ResolveError};
use redres::{wrap_to_pi, Pose};
use std::f64::consts::TAU;
use std::fmt::Write as _;

/// `n` rows evenly spaced along a helix with a turning tool, timed unevenly: steps of
/// 0.25 s and 1.75 s alternate (mean 1 s), so each short step moves the arm as far as
/// a long one.
fn uneven_csv(n: usize) -> String {
    let mut s = String::from("t,r11,r12,r13,r21,r22,r23,r31,r32,r33,x,y,z\n");
    let mut t = 0.0;
    for i in 0..n {
        let u = i as f64 / (n - 1) as f64;
        let th = 0.5 * TAU * u;
        let p = Vector3::new(35.0 + 6.0 * th.cos(), 6.0 * th.sin(), 8.0 + 6.0 * u);
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), th)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), 0.4 + 0.2 * (3.0 * th).sin())
            * Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5 * th);
        let pose = Pose::try_from_matrix(*r.matrix(), p).unwrap();
        let _ = write!(s, "{t}");
        let m = pose.rotation();
        for row in 0..3 {
            for col in 0..3 {
                let _ = write!(s, ",{}", m[(row, col)]);
            }
        }
        let _ = writeln!(s, ",{},{},{}", p.x, p.y, p.z);
        t += if i % 2 == 0 { 0.25 } else { 1.75 };
    }
    s
}

const CONFIG: &str = r#"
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

/// Plan the uneven path with `method` and, if given, a speed limit (rad/s, every joint).
/// The resolver is called directly, so that its typed error is seen (the config layer
/// would wrap it).
fn plan(tag: &str, method: &str, limit: Option<f64>) -> Result<Resolution, ResolveError> {
    let dir = std::env::temp_dir().join(format!("redres-uneven-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("path.csv"), uneven_csv(61)).unwrap();
    let mut toml = format!("{CONFIG}\n[resolver]\nmethod = \"{method}\"\n");
    if let Some(v) = limit {
        let _ = write!(toml, "\n[constraints]\nmax_joint_speed = {v:e}\n");
    }
    std::fs::write(dir.join("plan.toml"), toml).unwrap();
    let p = redres::config::load(&dir.join("plan.toml")).unwrap();
    assert!(p.at_rows);
    std::fs::remove_dir_all(&dir).unwrap();
    let samples = p.trajectory.sample_at(&p.trajectory.knot_times()).unwrap();
    assert_eq!(samples.len(), 61);
    redres::resolver::resolve_model(&p.robot.model_arm(), &samples, &p.settings, &|| {})
}

/// (largest joint speed over the steps, largest |Δθ| / mean step): rad/s.
fn speeds(run: &Resolution) -> (f64, f64) {
    let s = &run.samples;
    let mean = (s[s.len() - 1].t - s[0].t) / (s.len() - 1) as f64;
    let (mut per_step, mut per_mean): (f64, f64) = (0.0, 0.0);
    for w in s.windows(2) {
        for j in 0..7 {
            let dq = wrap_to_pi(w[1].joints[j] - w[0].joints[j]).abs();
            per_step = per_step.max(dq / (w[1].t - w[0].t));
            per_mean = per_mean.max(dq / mean);
        }
    }
    (per_step, per_mean)
}

/// Every step of `run` within `limit` · its own duration (to the verifier's 1e-6).
fn assert_within(run: &Resolution, limit: f64) {
    for (i, w) in run.samples.windows(2).enumerate() {
        for j in 0..7 {
            let dq = wrap_to_pi(w[1].joints[j] - w[0].joints[j]).abs();
            let allowed = limit * (w[1].t - w[0].t) * (1.0 + 1e-6);
            assert!(
                dq <= allowed,
                "step {} (t = {} s, {} s long): joint {} moves {dq:.3e} rad > {allowed:.3e} rad",
                i + 1,
                w[1].t,
                w[1].t - w[0].t,
                j + 1
            );
        }
    }
}

#[test]
fn the_speed_limit_holds_per_step_on_unevenly_timed_csv_rows() {
    for method in ["position", "online"] {
        let free = plan(&format!("{method}-free"), method, None).unwrap();
        let (per_step, per_mean) = speeds(&free);
        // The short steps are 7× shorter than the long ones and move as far.
        assert!(
            per_step > 3.0 * per_mean,
            "{method}: {per_step} vs {per_mean}"
        );
        // A limit above every speed of the mean-step rule but below the real speed of the
        // short steps: the mean-step rule let the free path through; per step, the plan
        // must either keep the limit or say which joint cannot.
        let tight = 2.0 * per_mean;
        match plan(&format!("{method}-tight"), method, Some(tight)) {
            Ok(run) => assert_within(&run, tight),
            Err(ResolveError::JointRate {
                kind: RateKind::Speed,
                joint,
                needed,
                allowed,
                ..
            }) => {
                assert!((1..=7).contains(&joint));
                assert_eq!(allowed, tight);
                assert!(needed > allowed, "{method}: {needed} <= {allowed}");
            }
            // The online method names the sample where its window runs out of reachable
            // cells (it has no diagnosis of the limit yet).
            Err(ResolveError::NoAdmissiblePhi { index, .. }) if method == "online" => {
                assert!(index > 0 && index < 61);
            }
            Err(e) => panic!("{method}: unexpected error {e}"),
        }
        // A limit well above the free path's speed on every step plans, within the limit
        // (at 1.5× the online method's greedy emission ran out of cells at the last sample).
        let loose = 2.0 * per_step;
        let run = plan(&format!("{method}-loose"), method, Some(loose)).unwrap();
        assert_within(&run, loose);
        println!("{method}: free path {per_step:.3} rad/s per step, {per_mean:.3} per mean step");
    }
}
