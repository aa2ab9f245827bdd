//! Collision-aware plans (issue 22, phase 2): an obstacle placed where the obstacle-free
//! plan's elbow passes (from that plan's own output) is avoided; every sample of the
//! collision-aware plan keeps the minimum clearance by this file's own distance code
//! (`collision_geometry`, not parry); the same bytes at 1 and 2 threads; the errors that
//! name what blocks a plan; bad config input named by key and line.

use crate::collision_geometry::{point_seg, seg_seg};
use nalgebra::Vector3;
use redres::collision::{Link, Skeleton};
use redres::config::RawConfig;
use redres::resolver::ResolveError;
use redres::{plan, Error, Joints};
use std::path::Path;

type V = Vector3<f64>;

/// Case 3's path, short and on a coarse grid, plus `extra` TOML.
fn config(extra: &str) -> String {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap();
    let text = text
        .replace("samples = 1000 ", "samples = 121 ")
        .replace("count = 1440 ", "count = 360 ");
    assert!(text.contains("samples = 121") && text.contains("count = 360"));
    format!("{text}\n{extra}")
}

fn run(text: &str) -> Result<plan::PlanResult, Error> {
    let p = RawConfig::parse(text)?.validate()?;
    plan::run(&p, &|| {})
}

fn skeleton(q: &[f64; 7]) -> [V; 6] {
    let robot = redres::robot::Robot::paper();
    *Skeleton::of(&robot, &Joints::try_new(*q).unwrap())
        .unwrap()
        .points()
}

/// The test's own clearance (mm): every link capsule (radius `r`) against the sphere
/// (`c`, `rs`), and every pair of non-adjacent links against each other.
fn own_clearance(p: &[V; 6], r: f64, c: V, rs: f64) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..5 {
        d = d.min(point_seg(c, p[i], p[i + 1]) - r - rs);
        for j in i + 2..5 {
            d = d.min(seg_seg(p[i], p[i + 1], p[j], p[j + 1]) - 2.0 * r);
        }
    }
    d
}

fn sphere(c: V, r: f64) -> String {
    format!(
        "[[obstacles]]\nshape = \"sphere\"\ncenter = [{:?}, {:?}, {:?}]\nradius = {r:?}\n",
        c.x, c.y, c.z
    )
}

/// The min_clearance line (TOML text), in the `[constraints]` table Case 3 already has.
fn with_min(text: &str, min: impl std::fmt::Display) -> String {
    text.replace(
        "[constraints]\n",
        &format!("[constraints]\nmin_clearance = {min}\n"),
    )
}

#[test]
fn an_obstacle_on_the_free_plan_s_elbow_is_avoided_and_every_sample_keeps_the_clearance() {
    let free = run(&config("")).unwrap();
    assert!(free.resolution.clearance.is_none());
    // The elbow of the free plan at a third of the path.
    let i = 40;
    let e = skeleton(&free.resolution.samples[i].joints)[Link::AElbow.index() + 1];
    let (rs, min) = (3.0, 0.5);
    let free_clear: Vec<f64> = free
        .resolution
        .samples
        .iter()
        .map(|s| own_clearance(&skeleton(&s.joints), 2.0, e, rs))
        .collect();
    let worst_free = free_clear.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        worst_free < -4.0,
        "the free plan does not collide: {worst_free}"
    );

    let text = with_min(&config(&sphere(e, rs)), min);
    let aware = run(&text).unwrap();
    let res = &aware.resolution;
    let per = res.clearance.as_ref().unwrap();
    let mut worst = f64::INFINITY;
    for (k, s) in res.samples.iter().enumerate() {
        let own = own_clearance(&skeleton(&s.joints), 2.0, e, rs);
        assert!(own >= min - 1e-9, "sample {k}: own clearance {own} < {min}");
        assert!(
            (own - per[k].distance).abs() < 1e-6,
            "sample {k}: own {own}, reported {}",
            per[k].distance
        );
        worst = worst.min(own);
    }
    // It differs from the free plan where it must: around sample i.
    let dphi = (res.samples[i].phi - free.resolution.samples[i].phi).abs();
    assert!(dphi > 0.05, "φ at sample {i} moved only {dphi}");
    // Outputs: trajectory.csv's two columns and summary.json's clearance.
    let csv = plan::trajectory_csv(&aware);
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",ddq7,clearance,closest_pair"), "{header}");
    assert!(!plan::trajectory_csv(&free).contains("clearance"));
    let p = RawConfig::parse(&text).unwrap().validate().unwrap();
    let summary = plan::summary(&p, &aware);
    let c = &summary["clearance"];
    assert_eq!(c["min"].as_f64().unwrap(), worst);
    assert_eq!(c["min_clearance"].as_f64().unwrap(), min);
    assert!(c["pair"].as_str().is_some() && c["sample"].as_u64().is_some());
    let mean = |r: &redres::resolver::Resolution| r.verification.omega_mean;
    println!(
        "free plan: worst clearance {worst_free:.3} mm; aware: {worst:.3} mm at {}; mean ω {:.1} → {:.1} ({:.1} %)",
        c["pair"],
        mean(&free.resolution),
        mean(res),
        100.0 * mean(res) / mean(&free.resolution)
    );
}

#[test]
fn thin_links_round_a_thin_ball_on_a_coarse_grid_keep_the_clearance() {
    // 60 candidates (6° apart, the elbow moves ~1.5 mm from one to the next) and thin
    // links (0.1 mm) round a thin ball (0.1 mm) exactly where the free plan's elbow is, so
    // that the ball can fit between two admissible grid φ. Every sample keeps the minimum
    // by this test's own distances. (Measured: this case also holds with the SQP's
    // clearance rows and step check switched off — the plan keeps 0.47 mm or more — so
    // it does not isolate them; `resolver::checks` checks their linearisation.)
    let thin = |extra: &str| {
        config(extra)
            .replace("count = 360 ", "count = 60 ")
            .replace(
                "geometry = [10.0, 20.0, 30.0, 20.0]",
                "geometry = [10.0, 20.0, 30.0, 20.0]\nlink_radii = [0.1, 0.1, 0.1, 0.1, 0.1]",
            )
    };
    let free = run(&thin("")).unwrap();
    let (r, rs, min) = (0.1, 0.1, 0.05);
    for i in [20, 50, 80] {
        let e = skeleton(&free.resolution.samples[i].joints)[Link::ElbowWrist.index()];
        let worst_free = free
            .resolution
            .samples
            .iter()
            .map(|s| own_clearance(&skeleton(&s.joints), r, e, rs))
            .fold(f64::INFINITY, f64::min);
        assert!(worst_free < 0.0, "{worst_free}");
        let aware = run(&with_min(&thin(&sphere(e, rs)), min)).unwrap();
        let qp = aware.resolution.qp().unwrap();
        assert!(qp.accepted > 0, "the SQP made no step");
        let mut worst = f64::INFINITY;
        for (k, s) in aware.resolution.samples.iter().enumerate() {
            let own = own_clearance(&skeleton(&s.joints), r, e, rs);
            assert!(own >= min - 1e-9, "elbow at {i}, sample {k}: {own} < {min}");
            worst = worst.min(own);
        }
        println!("elbow at {i}: free {worst_free:.4}, aware {worst:.4} mm (min {min})");
    }
}

/// `trajectory.csv` and `summary.json` of the plan `p` run on `threads` threads.
fn outputs_at(p: &redres::config::Plan, threads: usize) -> (String, String) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            let r = plan::run(p, &|| {}).unwrap();
            let s = serde_json::to_string(&plan::summary(p, &r)).unwrap();
            (plan::trajectory_csv(&r), s)
        })
}

#[test]
fn a_collision_aware_plan_has_the_same_bytes_at_1_and_2_threads() {
    let free = run(&config("")).unwrap();
    let e = skeleton(&free.resolution.samples[60].joints)[Link::ElbowWrist.index()];
    let text = with_min(&config(&sphere(e, 2.5)), 1.0);
    let p = RawConfig::parse(&text).unwrap().validate().unwrap();
    let at = |threads: usize| outputs_at(&p, threads);
    let (one, two) = (at(1), at(2));
    assert!(one.0.contains("clearance"));
    assert!(one == two, "outputs differ between 1 and 2 threads");
}

fn resolve_error(text: &str) -> ResolveError {
    match run(text) {
        Err(Error::Resolve(e)) => *e,
        Err(e) => panic!("not a resolver error: {e}"),
        Ok(_) => panic!("planned"),
    }
}

#[test]
fn an_obstacle_on_the_tool_path_is_blocked_whatever_phi() {
    let free = run(&config("")).unwrap();
    let w = skeleton(&free.resolution.samples[30].joints)[Link::WristTcp.index()];
    let e = resolve_error(&config(&sphere(w, 1.0)));
    let ResolveError::PathBlocked { index, pair, .. } = e else {
        panic!("{e}")
    };
    assert!(index <= 30 && index > 0, "{index}");
    assert_eq!(pair.to_string(), "W-TCP/obstacle 0");
    assert!(e.to_string().contains("no phi moves it"), "{e}");
}

#[test]
fn a_start_in_collision_and_a_sample_with_no_free_phi_name_the_pair() {
    // Fat S-A and E-W links collide at every φ: their distance is at most |A−E| = 30 mm
    // (d3), less than the 32 mm of their radii.
    let fat = config("").replace(
        "geometry = [10.0, 20.0, 30.0, 20.0]",
        "geometry = [10.0, 20.0, 30.0, 20.0]\nlink_radii = [0.1, 16.0, 0.1, 16.0, 0.1]",
    );
    let e = resolve_error(&with_min(&fat, 0.0));
    let ResolveError::StartInCollision {
        pair, clearance, ..
    } = e
    else {
        panic!("{e}")
    };
    assert!(clearance < 0.0);
    assert_eq!(pair.to_string(), "S-A/E-W", "{e}");
    // A fat forearm E-W (it holds W, which no φ moves) against the base column O-S: at
    // the samples where W is within 33 mm of the column, every φ collides; Case 3 starts
    // 36 mm from it (W at (30, 20, 10)) and comes to 30 mm (W at (30, 0, 10)).
    let fat = config("[collision]\nignore_pairs = [[\"S-A\", \"E-W\"]]\n").replace(
        "geometry = [10.0, 20.0, 30.0, 20.0]",
        "geometry = [10.0, 20.0, 30.0, 20.0]\nlink_radii = [0.1, 0.1, 0.1, 32.9, 0.1]",
    );
    let e = resolve_error(&with_min(&fat, 0.0));
    let ResolveError::NoCollisionFreePhi {
        index,
        pair,
        clearance,
        ..
    } = e
    else {
        panic!("{e}")
    };
    assert_eq!(pair.to_string(), "O-S/E-W", "{e}");
    assert!(clearance < 0.0);
    // By the test's own distance: the first sample whose W is within 33 mm of O-S.
    let free = run(&config("")).unwrap();
    let first = free
        .resolution
        .samples
        .iter()
        .position(|s| {
            let p = skeleton(&s.joints);
            point_seg(p[4], p[0], p[1]) < 33.0
        })
        .unwrap();
    assert!(
        index > 0 && index <= first,
        "blocked at {index}, W within 33 mm from {first}"
    );
}

fn config_error(extra: &str) -> String {
    let e = match run(&config(extra)) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted: {extra}"),
    };
    assert_eq!(e.lines().count(), 1, "{e}");
    e
}

#[test]
fn bad_collision_input_names_the_key_and_line() {
    let line_of = |text: &str, needle: &str| {
        1 + text
            .lines()
            .position(|l| l.contains(needle))
            .expect("needle")
    };
    let cases: [(&str, &str, &str); 8] = [
        (
            "[[obstacles]]\nshape = \"sphere\"\ncenter = [1, 2, 3]\nradius = -1.0\n",
            "obstacles[0].radius",
            "radius = -1.0",
        ),
        (
            "[[obstacles]]\nshape = \"sphere\"\ncenter = [1, 2, 3]\nradius = nan\n",
            "obstacles[0].radius",
            "radius = nan",
        ),
        (
            "[[obstacles]]\nshape = \"half_space\"\npoint = [0, 0, -30]\nnormal = [0, 0, 0]\n",
            "obstacles[0].normal",
            "normal = [0, 0, 0]",
        ),
        (
            "[[obstacles]]\nshape = \"box\"\ncenter = [0, 0, 0]\nhalf_extents = [1, -2, 1]\n",
            "obstacles[0].half_extents[1]",
            "half_extents = [1, -2, 1]",
        ),
        (
            "[[obstacles]]\nshape = \"sphere\"\ncenter = [0, 0, 90]\nradius = 1\n[[obstacles]]\nshape = \"torus\"\n",
            "obstacles[1].shape",
            "\"torus\"",
        ),
        (
            "[[obstacles]]\nshape = \"sphere\"\ncenter = [0, 0, 90]\nradius = 1\nnormal = [0, 0, 1]\n",
            "obstacles[0].normal",
            "normal = [0, 0, 1]",
        ),
        (
            "[collision]\nignore_pairs = [[\"S-A\", \"A-E\"]]\n[[obstacles]]\nshape = \"sphere\"\ncenter = [0, 0, 90]\nradius = 1\n",
            "collision.ignore_pairs[0]",
            "ignore_pairs",
        ),
        (
            "[[obstacles]]\nshape = \"capsule\"\na = [0, 0, 90]\nb = [0, 0]\nradius = 1\n",
            "obstacles[0].b",
            "b = [0, 0]",
        ),
    ];
    for (extra, key, needle) in cases {
        let e = config_error(extra);
        let line = line_of(&config(extra), needle);
        assert!(e.contains(&format!("line {line}")), "{key}: {e}");
        assert!(e.contains(key), "{key}: {e}");
    }
    let bad_radii = config("").replace(
        "geometry = [10.0, 20.0, 30.0, 20.0]",
        "geometry = [10.0, 20.0, 30.0, 20.0]\nlink_radii = [2, 2, -0.5, 2, 2]",
    );
    let text = with_min(&bad_radii, 1.0);
    let e = run(&text).err().unwrap().to_string();
    let line = line_of(&text, "link_radii");
    assert!(
        e.contains("robot.link_radii[2]") && e.contains(&format!("line {line}")),
        "{e}"
    );
    let e = run(&with_min(&config(""), "nan"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("constraints.min_clearance"), "{e}");
}

/// `[weights] clearance = w` and `[constraints] clearance_band = band` (TOML text), in
/// the tables Case 3 already has.
fn with_soft(text: &str, band: f64, w: f64) -> String {
    text.replace(
        "[constraints]\n",
        &format!("[constraints]\nclearance_band = {band:?}\n"),
    )
    .replace("[weights]\n", &format!("[weights]\nclearance = {w:?}\n"))
}

#[test]
fn the_soft_clearance_cost_raises_the_least_clearance_with_its_weight() {
    let free = run(&config("")).unwrap();
    let e = skeleton(&free.resolution.samples[40].joints)[Link::AElbow.index() + 1];
    let (rs, min, band) = (3.0, 0.5, 20.0);
    let base = with_min(&config(&sphere(e, rs)), min);
    let mut last: Option<(f64, f64)> = None;
    let mut omega0 = f64::NAN;
    for w in [0.0, 0.3, 3.0] {
        let text = with_soft(&base, band, w);
        let r = run(&text).unwrap();
        let res = &r.resolution;
        // The least clearance by this file's own distance code.
        let worst = res
            .samples
            .iter()
            .map(|s| own_clearance(&skeleton(&s.joints), 2.0, e, rs))
            .fold(f64::INFINITY, f64::min);
        let mean = res.verification.omega_mean;
        if w == 0.0 {
            omega0 = mean;
            // Off is the plan without the keys, to the byte.
            let plain = run(&base).unwrap();
            assert!(plan::trajectory_csv(&plain) == plan::trajectory_csv(&r));
        }
        println!(
            "clearance weight {w}: least clearance {worst:.3} mm, mean ω {mean:.2} ({:.1} % of w = 0)",
            100.0 * mean / omega0
        );
        assert!(worst >= min - 1e-9);
        if let Some((prev_worst, prev_mean)) = last {
            assert!(worst > prev_worst + 0.5, "w {w}: {prev_worst} → {worst}");
            assert!(mean < prev_mean, "w {w}: mean ω {prev_mean} → {mean}");
            assert!(mean > 0.65 * omega0, "w {w}: mean ω {mean} of {omega0}");
        }
        last = Some((worst, mean));
    }
}

#[test]
fn bad_soft_clearance_input_names_the_key_and_line() {
    let ball = sphere(V::new(0.0, 0.0, 90.0), 1.0);
    let cases: [(String, &str, &str); 5] = [
        (
            with_soft(&config(&ball), 10.0, -1.0),
            "weights.clearance",
            "clearance = -1.0",
        ),
        (
            with_soft(&config(&ball), -2.0, 1.0),
            "constraints.clearance_band",
            "clearance_band = -2.0",
        ),
        (
            with_soft(&config(&ball), f64::NAN, 1.0),
            "constraints.clearance_band",
            "clearance_band = NaN",
        ),
        (
            with_soft(&config(""), 10.0, 1.0),
            "constraints.clearance_band",
            "clearance_band = 10.0",
        ),
        (
            with_min(&with_soft(&config(&ball), 1.0, 1.0), 2.0),
            "constraints.clearance_band",
            "clearance_band = 1.0",
        ),
    ];
    for (text, key, needle) in cases {
        let text = text.replace("NaN", "nan");
        let needle = needle.replace("NaN", "nan");
        let e = match run(&text) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted: {key}"),
        };
        assert_eq!(e.lines().count(), 1, "{e}");
        let line = 1 + text.lines().position(|l| l.contains(&needle)).unwrap();
        assert!(
            e.contains(key) && e.contains(&format!("line {line}")),
            "{key}: {e}"
        );
    }
}

#[test]
fn a_plan_with_the_soft_clearance_cost_has_the_same_bytes_at_1_and_2_threads() {
    let free = run(&config("")).unwrap();
    let e = skeleton(&free.resolution.samples[40].joints)[Link::AElbow.index() + 1];
    let text = with_soft(&with_min(&config(&sphere(e, 3.0)), 0.5), 20.0, 0.3);
    let p = RawConfig::parse(&text).unwrap().validate().unwrap();
    let at = |threads: usize| outputs_at(&p, threads);
    assert!(at(1) == at(2), "outputs differ between 1 and 2 threads");
}
