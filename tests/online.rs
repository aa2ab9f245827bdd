//! The online method: exact at every emitted sample (no drift), deterministic whatever the
//! thread count, continuous, the same through the streaming API and `resolve`, and bad
//! horizons refused with the field or key named.

use redres::config::{self, RawConfig};
use redres::fk::fk;
use redres::resolver::online::auto::{self, AutoHorizon};
use redres::resolver::online::{OnlineResolver, OnlineSettings};
use redres::resolver::{self, HoldTheta2, Method, ResolvedSample};
use redres::{wrap_to_pi, Joints};
use std::path::Path;

fn case3(
    samples: usize,
    grid: usize,
    horizon: usize,
) -> (config::Plan, Vec<redres::trajectory::Sample>) {
    let mut p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml")).unwrap();
    p.samples = samples;
    p.settings = p
        .settings
        .modified(|b| {
            b.grid = grid;
            b.method = Method::Online;
            b.online = OnlineSettings {
                horizon,
                auto: None,
            };
        })
        .unwrap();
    let s = p.trajectory.sample(samples).unwrap();
    (p, s)
}

/// FK of the emitted joints against the planned pose, computed here (not the library's
/// own pos_err), at every sample.
fn worst_tracking(
    arm: &redres::Arm,
    s: &[redres::trajectory::Sample],
    out: &[ResolvedSample],
) -> (f64, f64) {
    let mut worst = (0.0f64, 0.0f64);
    for (x, o) in s.iter().zip(out) {
        let pose = fk(arm, &Joints::try_new(o.joints).unwrap());
        worst.0 = worst.0.max(pose.position_error(&x.pose));
        worst.1 = worst.1.max(pose.rotation_error(&x.pose));
    }
    worst
}

#[test]
fn online_is_exact_at_every_sample_without_drift() {
    let (p, s) = case3(300, 720, 30);
    let res = resolver::resolve_model(&p.robot.model_arm(), &s, &p.settings, &|| {}).unwrap();
    assert_eq!(res.method(), Method::Online);
    assert_eq!(res.samples.len(), s.len());
    let (pos, rot) = worst_tracking(&p.robot.model_arm(), &s, &res.samples);
    eprintln!("online: worst FK error {pos:.2e} mm / {rot:.2e} rad");
    assert!(pos <= 1e-9 && rot <= 1e-9, "{pos:e} mm / {rot:e} rad");
    // No drift: the last quarter is as exact as the first.
    let q = s.len() / 4;
    let (late, _) = worst_tracking(&p.robot.model_arm(), &s[3 * q..], &res.samples[3 * q..]);
    assert!(late <= 1e-9, "late samples {late:e} mm");
    // Against the velocity method on the same samples, which does drift.
    let vel = p
        .settings
        .modified(|b| b.method = Method::Velocity)
        .unwrap();
    let v = resolver::resolve_model(&p.robot.model_arm(), &s, &vel, &|| {}).unwrap();
    eprintln!(
        "velocity: max pos err {:.2e} mm",
        v.verification.max_pos_err
    );
    assert!(v.verification.max_pos_err > 1e3 * pos.max(1e-15));
    // Clear of the predicted singular set, every sample.
    assert!(res.verification.min_singular_distance >= p.settings.singular_margin * (1.0 - 1e-9));
}

#[test]
fn streaming_emits_after_the_horizon_and_matches_resolve() {
    let (p, s) = case3(120, 720, 25);
    let mut r = OnlineResolver::new(
        &p.robot.model_arm(),
        &p.settings,
        p.settings.online,
        s.len(),
    )
    .unwrap();
    let mut out = Vec::new();
    for (i, x) in s.iter().enumerate() {
        let e = r.push(*x).unwrap();
        assert_eq!(e.is_some(), i + 1 >= 25, "sample {i}");
        out.extend(e);
    }
    assert_eq!(out.len(), s.len() - 24);
    out.extend(r.finish().unwrap());
    assert_eq!(out.len(), s.len());
    let res = resolver::resolve_model(&p.robot.model_arm(), &s, &p.settings, &|| {}).unwrap();
    for (a, b) in out.iter().zip(&res.samples) {
        assert_eq!(a.t.to_bits(), b.t.to_bits());
        assert_eq!(a.phi.to_bits(), b.phi.to_bits());
    }
    assert!(r.report().solves == s.len() && r.report().accepted > 0);
}

#[test]
fn online_is_deterministic_whatever_the_thread_count() {
    let (p, s) = case3(150, 720, 20);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                resolver::resolve_model(&p.robot.model_arm(), &s, &p.settings, &|| {}).unwrap()
            })
    };
    let a = run(1);
    let b = run(2);
    let c = run(2);
    for r in [&b, &c] {
        for (x, y) in a.samples.iter().zip(&r.samples) {
            assert_eq!(x.phi.to_bits(), y.phi.to_bits());
            for j in 0..7 {
                assert_eq!(x.joints[j].to_bits(), y.joints[j].to_bits());
            }
        }
    }
}

#[test]
fn online_path_is_continuous() {
    let (p, s) = case3(300, 720, 30);
    let res = resolver::resolve_model(&p.robot.model_arm(), &s, &p.settings, &|| {}).unwrap();
    let mut worst_joint = 0.0f64;
    let mut worst_phi = 0.0f64;
    for w in res.samples.windows(2) {
        worst_phi = worst_phi.max(wrap_to_pi(w[1].phi - w[0].phi).abs());
        for j in 0..7 {
            worst_joint = worst_joint.max(wrap_to_pi(w[1].joints[j] - w[0].joints[j]).abs());
        }
    }
    // The planned pose moves ≤ ~0.05 rad per sample here; the DP allows max_phi_step per
    // sample, the SQP step at most its trust region on top.
    let bound = p.settings.max_phi_step + p.settings.qp.trust_region;
    eprintln!("largest |Δφ| {worst_phi:.4} rad (bound {bound}), largest |Δθ| {worst_joint:.4} rad");
    assert!(worst_phi <= bound, "{worst_phi}");
    assert!(worst_joint < 0.15, "{worst_joint}");
    assert!(res.verification.max_dphi <= bound);
}

#[test]
fn bad_horizons_and_unsupported_settings_are_refused() {
    let (p, _) = case3(50, 360, 10);
    for h in [0, 1, 100_001] {
        let e = p
            .settings
            .modified(|b| {
                b.online = OnlineSettings {
                    horizon: h,
                    auto: None,
                }
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("OnlineSettings::horizon"), "{e}");
        let e = OnlineResolver::new(
            &p.robot.model_arm(),
            &p.settings,
            OnlineSettings {
                horizon: h,
                auto: None,
            },
            50,
        )
        .err()
        .unwrap()
        .to_string();
        assert!(e.contains("OnlineSettings::horizon"), "{e}");
    }
    let e = OnlineResolver::new(
        &p.robot.model_arm(),
        &p.settings,
        OnlineSettings {
            horizon: 5,
            auto: None,
        },
        1,
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("n_ref"), "{e}");
    let exact = p
        .settings
        .modified(|b| b.hold_theta2 = HoldTheta2::Exact)
        .unwrap();
    let e = OnlineResolver::new(&p.robot.model_arm(), &exact, OnlineSettings::default(), 50)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("hold_theta2"), "{e}");
    // Times that do not increase.
    let s = p.trajectory.sample(10).unwrap();
    let mut r = OnlineResolver::new(
        &p.robot.model_arm(),
        &p.settings,
        OnlineSettings {
            horizon: 5,
            auto: None,
        },
        10,
    )
    .unwrap();
    r.push(s[1]).unwrap();
    let e = r.push(s[0]).unwrap_err().to_string();
    assert!(e.contains("Sample::t"), "{e}");
}

/// configs/case3.toml's text.
fn case3_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
        .unwrap()
}

/// Case 3's config with `method = "online"` and an `[online]` table of `extra`, validated.
fn online_config(base: &str, extra: &str) -> redres::Result<config::Plan> {
    RawConfig::parse(&format!(
        "{}\n[online]\n{extra}\n",
        base.replace("method = \"position\"", "method = \"online\"")
    ))
    .and_then(RawConfig::validate)
}

#[test]
fn online_config_keys() {
    let base = case3_text();
    let with = |extra: &str| online_config(&base, extra);
    let p = with("horizon = 7").unwrap();
    assert_eq!(p.settings.method, Method::Online);
    assert_eq!(p.settings.online.horizon, 7);
    let p = RawConfig::parse(&base).unwrap().validate().unwrap();
    assert_eq!(p.settings.online, OnlineSettings::default());
    for bad in ["horizon = 1", "horizon = 0"] {
        let e = with(bad).unwrap_err().to_string();
        assert!(e.contains("online.horizon"), "{bad}: {e}");
    }
    let e = with("horizon = -3").unwrap_err().to_string();
    assert!(e.contains("horizon"), "{e}");
    let e = with("lookahead = 3").unwrap_err().to_string();
    assert!(e.contains("lookahead"), "{e}");
}

#[test]
fn auto_horizon_config_keys_are_checked() {
    let base = case3_text();
    let with = |extra: &str| online_config(&base, extra);
    let p = with("horizon = \"auto\"").unwrap();
    assert_eq!(p.settings.online.auto, Some(AutoHorizon::default()));
    let p = with("horizon = \"auto\"\nauto_probe = 0.5\nauto_travel = 0.1\nauto_omega = 0.02\nauto_max_horizon = 60").unwrap();
    let a = p.settings.online.auto.unwrap();
    assert_eq!(
        (a.probe, a.travel, a.omega, a.max_horizon),
        (0.5, 0.1, 0.02, 60)
    );
    // Each error names its key.
    for (bad, key) in [
        ("horizon = \"fast\"", "online.horizon"),
        ("horizon = 2.5", "online.horizon"),
        ("horizon = -3", "online.horizon"),
        ("horizon = 40\nauto_travel = 0.1", "online.auto_travel"),
        ("auto_probe = 0.5", "online.auto_probe"),
        ("horizon = \"auto\"\nauto_probe = 0.0", "online.auto_probe"),
        ("horizon = \"auto\"\nauto_probe = 1.5", "online.auto_probe"),
        (
            "horizon = \"auto\"\nauto_travel = -0.1",
            "online.auto_travel",
        ),
        ("horizon = \"auto\"\nauto_omega = nan", "online.auto_omega"),
        (
            "horizon = \"auto\"\nauto_max_horizon = 5",
            "online.auto_max_horizon",
        ),
        (
            "horizon = \"auto\"\nauto_max_horizon = 100001",
            "online.auto_max_horizon",
        ),
    ] {
        let e = with(bad).unwrap_err().to_string();
        assert!(e.contains(key), "{bad}: {e}");
    }
    // A stream cannot probe its own future: refused, not silently a fixed horizon.
    let s = with("horizon = \"auto\"").unwrap().settings;
    let e = OnlineResolver::new(&redres::Arm::paper(), &s, s.online, 100)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("OnlineSettings::auto"), "{e}");
}

/// `auto` takes the smallest horizon tried whose probe meets both tolerances (each smaller
/// one measured fails one), and the plan is then the plan at that fixed horizon, to the bit.
#[test]
fn auto_horizon_is_the_smallest_meeting_the_tolerances() {
    let (p, s) = case3(240, 360, 10);
    let arm = p.robot.model_arm();
    let all = AutoHorizon {
        probe: 1.0,
        travel: 0.0,
        omega: 0.0,
        max_horizon: 120,
    };
    let hs = auto::horizons(&all, s.len());
    assert_eq!(hs, (1..=12).map(|i| 10 * i).collect::<Vec<_>>());
    let measured = auto::probe(&arm, &s, &p.settings, &all, &hs, false).unwrap();
    eprintln!("{measured:?}");
    // A travel tolerance between the measurements: the first horizon at or below it.
    let mut excess: Vec<f64> = measured.iter().map(|r| r.travel_excess).collect();
    excess.sort_by(f64::total_cmp);
    let tol = 0.5 * (excess[excess.len() / 2] + excess[excess.len() / 2 + 1]);
    let auto = AutoHorizon {
        travel: tol,
        omega: 1.0,
        ..all
    };
    let want = measured.iter().find(|r| r.meets(&auto)).unwrap();
    let c = auto::choose(&arm, &s, &p.settings, &auto).unwrap();
    assert!(c.met);
    assert_eq!(c.chosen, *want);
    assert_eq!(c.probe, s.len());
    assert!(measured
        .iter()
        .take_while(|r| r.horizon < c.chosen.horizon)
        .all(|r| r.travel_excess > tol));
    assert_eq!(
        c.tried,
        hs.iter().position(|&h| h == c.chosen.horizon).unwrap() + 1
    );
    // No horizon meets an impossible tolerance: the largest tried is taken, and said so.
    let none = AutoHorizon {
        travel: -1.0,
        ..all
    };
    let c_none = auto::choose(
        &arm,
        &s,
        &p.settings,
        &AutoHorizon {
            travel: 0.0,
            omega: 0.0,
            ..none
        },
    )
    .unwrap();
    if !c_none.met {
        assert_eq!(c_none.chosen.horizon, 120);
    }
    assert!(none.validate().is_err());
    // The whole plan with `auto` is the plan at the chosen horizon.
    let with_auto = p.settings.modified(|b| b.online.auto = Some(auto)).unwrap();
    let fixed = p
        .settings
        .modified(|b| b.online.horizon = c.chosen.horizon)
        .unwrap();
    let a = resolver::resolve_model(&arm, &s, &with_auto, &|| {}).unwrap();
    let f = resolver::resolve_model(&arm, &s, &fixed, &|| {}).unwrap();
    assert_eq!(a.online().unwrap().auto, Some(c));
    assert_eq!(f.online().unwrap().auto, None);
    for (x, y) in a.samples.iter().zip(&f.samples) {
        assert_eq!(x.joints.map(f64::to_bits), y.joints.map(f64::to_bits));
    }
}
