//! Case 4 (issue 22, `configs/case4.toml`): Case 3's path with two balls where the
//! obstacle-free plan's elbow and forearm pass. By this file's own distance code
//! (`collision_geometry`, not parry): the obstacle-free plan of the same path runs into
//! them (negative clearance), the collision-aware plan keeps `min_clearance` at every
//! sample, and its mean ω is at least 95 % of the obstacle-free plan's (issue 22's target).

use crate::collision_geometry::own_clearance;
use nalgebra::Vector3;
use redres::collision::{Link, Shape, Skeleton};
use redres::{config, plan, Joints};
use std::path::Path;

type V = Vector3<f64>;

#[test]
fn the_free_plan_collides_and_the_collision_aware_plan_keeps_min_clearance_at_95_percent_omega() {
    let p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case4.toml")).unwrap();
    let check = p.collision.clone().expect("case4 has a collision check");
    let min = check.min_clearance();
    assert!(min > 0.0);
    let scene = check.scene();
    assert!(
        scene.self_pairs().len() == 6,
        "the test's own distances check all 6 non-adjacent pairs"
    );
    let balls: Vec<(V, f64)> = scene
        .obstacles()
        .iter()
        .map(|o| match o.shape() {
            Shape::Sphere { center, radius } => (*center, *radius),
            other => panic!("case4's obstacles are balls, not {}", other.name()),
        })
        .collect();
    assert_eq!(balls.len(), 2);
    let radii = Link::ALL.map(|l| scene.radii().get(l));
    let own = |q: &[f64; 7]| {
        let sk = Skeleton::of(&p.robot, &Joints::try_new(*q).unwrap()).unwrap();
        own_clearance(sk.points(), &radii, &balls)
    };

    let aware = plan::run(&p, &|| {}).unwrap();
    let free_plan = config::Plan {
        collision: None,
        ..p.clone()
    };
    let free = plan::run(&free_plan, &|| {}).unwrap();
    assert!(free.resolution.clearance.is_none());

    // The obstacle-free plan runs into both balls.
    let free_clear: Vec<f64> = free
        .resolution
        .samples
        .iter()
        .map(|s| own(&s.joints))
        .collect();
    let worst_free = free_clear.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        worst_free < 0.0,
        "the free plan does not collide: {worst_free}"
    );
    for (k, &(c, rs)) in balls.iter().enumerate() {
        let worst = free
            .resolution
            .samples
            .iter()
            .map(|s| {
                own_clearance(
                    Skeleton::of(&p.robot, &Joints::try_new(s.joints).unwrap())
                        .unwrap()
                        .points(),
                    &radii,
                    &[(c, rs)],
                )
            })
            .fold(f64::INFINITY, f64::min);
        assert!(worst < 0.0, "the free plan misses ball {k}: {worst}");
    }

    // The collision-aware plan keeps min_clearance at every sample, tracks the path exactly
    // and reports the clearance this test measures.
    let res = &aware.resolution;
    let per = res.clearance.as_ref().unwrap();
    assert_eq!(per.len(), res.samples.len());
    let mut worst = f64::INFINITY;
    for (k, s) in res.samples.iter().enumerate() {
        let d = own(&s.joints);
        assert!(d >= min - 1e-9, "sample {k}: own clearance {d} < {min}");
        assert!(
            (d - per[k].distance).abs() < 1e-6,
            "sample {k}: own {d}, reported {}",
            per[k].distance
        );
        worst = worst.min(d);
    }
    let v = &res.verification;
    assert!(v.max_pos_err < 1e-6 && v.max_rot_err < 1e-6, "{v:?}");

    let (mf, ma) = (free.resolution.verification.omega_mean, v.omega_mean);
    let ratio = ma / mf;
    println!(
        "case4: free plan worst clearance {worst_free:.3} mm ({} of {} samples < 0); aware worst {worst:.3} mm (min {min}); mean ω {mf:.1} → {ma:.1} mm³, ratio {ratio:.4}",
        free_clear.iter().filter(|&&d| d < 0.0).count(),
        free_clear.len()
    );
    assert!(ratio >= 0.95, "mean ω ratio {ratio} < 0.95");
}

/// Case 4's SQP ends by its model's stationarity (two rejected steps in a row whose QP
/// predicted no decrease above the cost tolerance), not by rejecting steps until the trust
/// region collapses: before that rule it took 14 iterations (3 accepted, then 11 rejected
/// at the same iterate), with the same path.
#[test]
fn case4_s_sqp_stops_when_its_model_is_stationary() {
    use redres::resolver::qp::{StopReason, STATIONARY_REJECTIONS};
    let p =
        config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case4.toml")).unwrap();
    let run = plan::run(&p, &|| {}).unwrap();
    let qp = run.resolution.qp().unwrap();
    assert_eq!(qp.stop, StopReason::ModelStationary, "{qp:?}");
    assert!(qp.converged());
    // The last STATIONARY_REJECTIONS iterations were the rejected ones.
    assert!(
        qp.iterations >= qp.accepted + STATIONARY_REJECTIONS,
        "{qp:?}"
    );
    assert!(qp.iterations <= 8, "{} iterations", qp.iterations);
    assert!(qp.fin.total < qp.initial.total);
}
