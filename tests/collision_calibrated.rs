//! Collision-aware plans on a calibrated robot (issues 21 and 22): Case 4's obstacles
//! (configs/case4.toml) on Case 3's arm with a seeded `[robot.calibration]`. The plan is
//! exact on the true chain (the chain's own FK), and every sample keeps `min_clearance` by
//! this file's own distance code (`collision_geometry`, not parry) on link points this
//! file computes itself from the chain's axes: S the foot on axis 1 of the common
//! perpendicular of axes 1 and 2, A and E where axes 3 and 4 cross the plane through S
//! perpendicular to axis 2, W the foot on axis 7 of the common perpendicular of axes 6 and
//! 7, the TCP of the chain's FK, O the foot of the world origin on axis 1.

use crate::collision_geometry::own_clearance;
use nalgebra::Vector3;
use rand::Rng;
use redres::chain::Chain;
use redres::collision::{Link, Shape, Skeleton};
use redres::{config, plan, Joints};
use std::path::Path;

type V = Vector3<f64>;

/// The foot on line (p, u) of the common perpendicular with line (q, v).
fn foot(p: V, u: V, q: V, v: V) -> V {
    let w = p - q;
    let c = u.dot(&v);
    p + u * ((c * v.dot(&w) - u.dot(&w)) / (1.0 - c * c))
}

/// Where the line (o, a) crosses the plane through `s` with normal `n`.
fn cross_plane(o: V, a: V, s: V, n: V) -> V {
    o + a * ((s - o).dot(&n) / a.dot(&n))
}

/// The test's own skeleton O, S, A, E, W, TCP of the chain at the user's joints `q`.
fn own_points(chain: &Chain, q: &[f64; 7]) -> [V; 6] {
    let z = chain.frames(&[0.0; 7]);
    let s = foot(z.origins[0], z.axes[0], z.origins[1], z.axes[1]);
    let o = z.origins[0] + z.axes[0] * (-z.origins[0]).dot(&z.axes[0]);
    let f = chain.frames(q);
    let n = f.axes[1];
    let a = cross_plane(f.origins[2], f.axes[2], s, n);
    let e = cross_plane(f.origins[3], f.axes[3], s, n);
    let w = foot(f.origins[6], f.axes[6], f.origins[5], f.axes[5]);
    [o, s, a, e, w, *chain.fk(q).position()]
}

/// Case 4 on a shorter path and a coarser grid (the true chain's IK at every candidate
/// is the cost), with `calibration` TOML appended.
fn case4(calibration: &str) -> config::Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case4.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text
        .replace("samples = 1000 ", "samples = 250 ")
        .replace("count = 1440 ", "count = 720 ");
    assert!(text.contains("samples = 250") && text.contains("count = 720"));
    config::RawConfig::parse(&format!("{text}\n{calibration}"))
        .unwrap()
        .validate()
        .unwrap()
}

/// A `[robot.calibration]` table: each joint origin moved by up to `mm` and `rad` per
/// component (seeded).
fn calibration(seed: u64, mm: f64, rad: f64) -> String {
    let mut g = crate::util::rng(seed);
    let names = ["dx", "dy", "dz", "droll", "dpitch", "dyaw"];
    let mut t = String::from("[robot.calibration]\n");
    for j in 1..=7 {
        let items: Vec<String> = names
            .iter()
            .enumerate()
            .map(|(k, n)| {
                let b = if k < 3 { mm } else { rad };
                format!("{n} = {:?}", g.gen_range(-b..b))
            })
            .collect();
        t += &format!("joint{j} = {{ {} }}\n", items.join(", "));
    }
    t
}

#[test]
fn case4_on_a_calibrated_arm_keeps_min_clearance_on_the_true_chain() {
    let ideal = plan::run(&case4(""), &|| {}).unwrap();
    for (seed, mm, rad) in [(2022, 0.2, 0.001), (7, 0.5, 0.003)] {
        let p = case4(&calibration(seed, mm, rad));
        assert!(p.robot.is_calibrated());
        let chain = p.robot.chain().unwrap().clone();
        let check = p.collision.clone().unwrap();
        let min = check.min_clearance();
        let scene = check.scene();
        assert_eq!(scene.self_pairs().len(), 6);
        let balls: Vec<(V, f64)> = scene
            .obstacles()
            .iter()
            .map(|o| match o.shape() {
                Shape::Sphere { center, radius } => (*center, *radius),
                other => panic!("case4's obstacles are balls, not {}", other.name()),
            })
            .collect();
        let radii = Link::ALL.map(|l| scene.radii().get(l));
        let out = match plan::run(&p, &|| {}) {
            Ok(o) => o,
            Err(e) => panic!("{mm} mm / {rad} rad: {e}"),
        };
        let res = &out.resolution;
        let reported = res.clearance.as_ref().unwrap();
        let (mut worst, mut pos, mut rot, mut pts) = (f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
        for (k, (s, want)) in res.samples.iter().zip(&out.samples).enumerate() {
            // Exact on the true chain, by the chain's FK.
            let tcp = chain.fk(&s.joints);
            pos = pos.max(tcp.position_error(&want.pose));
            rot = rot.max(tcp.rotation_error(&want.pose));
            // The library's skeleton is the true chain's, and the clearance holds by the
            // test's own points and distances.
            let own = own_points(&chain, &s.joints);
            let lib = Skeleton::of(&p.robot, &Joints::try_new(s.joints).unwrap()).unwrap();
            for (a, b) in own.iter().zip(lib.points()) {
                pts = pts.max((a - b).norm());
            }
            let d = own_clearance(&own, &radii, &balls);
            assert!(
                d >= min - 1e-9,
                "{mm} mm, sample {k}: own clearance {d} < {min}"
            );
            assert!(
                (d - reported[k].distance).abs() < 1e-6,
                "sample {k}: own {d}, reported {}",
                reported[k].distance
            );
            worst = worst.min(d);
        }
        assert!(
            pos <= 1e-9 && rot <= 1e-9,
            "{mm} mm: FK {pos:e} mm {rot:e} rad"
        );
        assert!(pts <= 1e-9, "{mm} mm: skeleton points differ by {pts:e} mm");
        let (wi, wc) = (
            ideal.resolution.verification.omega_mean,
            res.verification.omega_mean,
        );
        println!(
            "case4 calibrated {mm} mm / {rad} rad: worst own clearance {worst:.4} mm (min {min}), \
             FK on the chain {pos:.1e} mm {rot:.1e} rad, points {pts:.1e} mm; mean ω {wc:.2} vs the ideal arm's {wi:.2} ({:+.2} %)",
            (wc / wi - 1.0) * 100.0
        );
    }
}

/// A calibrated robot's skeleton at random joints is the test's own true-chain points, and
/// an ideal robot's (no chain) is the nominal model's.
#[test]
fn the_skeleton_of_a_calibrated_robot_is_the_true_chain_s() {
    let p = case4(&calibration(5, 0.5, 0.003));
    let chain = p.robot.chain().unwrap().clone();
    let mut g = crate::util::rng(9);
    let mut moved = 0.0f64;
    for _ in 0..200 {
        let q = crate::util::random_joints(&mut g);
        let own = own_points(&chain, &q.to_array());
        let lib = Skeleton::of(&p.robot, &q).unwrap();
        let nominal = Skeleton::of(&p.robot.nominal(), &q).unwrap();
        for (k, (a, b)) in own.iter().zip(lib.points()).enumerate() {
            assert!((a - b).norm() <= 1e-9, "point {k}: {a} vs {b}");
            moved = moved.max((b - nominal.points()[k]).norm());
        }
    }
    // The calibration moves the points off the nominal arm's (so the check above is not
    // the nominal skeleton by accident).
    assert!(moved > 0.05, "{moved}");
    println!("true-chain skeleton vs the nominal arm's at the same joints: up to {moved:.3} mm");
}
