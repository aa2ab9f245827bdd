//! The collision geometry (issue 22, phase 1) against this file's own distance code
//! (segment–segment, point–segment, point–box, point–cylinder, half-space), not parry's:
//! random robots (base and tool frames), random configurations, random link radii and
//! random obstacles; a configuration known to collide; the typed errors.

use nalgebra::{Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use redres::collision::{
    Clearance, CollisionError, Link, LinkRadii, Obstacle, Pair, Scene, Shape, Skeleton,
};
use redres::robot::Robot;
use redres::{Geometry, Joints, Pose};
use std::f64::consts::PI;

#[path = "collision_geometry.rs"]
mod collision_geometry;
use collision_geometry::{point_seg, seg_seg};

type V = Vector3<f64>;

// ---------------------------------------------------------------- the test's own geometry

/// Signed distance from p to a box (centre, half extents, rotation).
fn point_box(p: V, c: V, h: V, r: &Rotation3<f64>) -> f64 {
    let l = r.inverse() * (p - c);
    let q = l.abs() - h;
    let outside = q.map(|v| v.max(0.0)).norm();
    outside + q.max().min(0.0)
}

/// Signed distance from p to a solid cylinder a–b of radius rad.
fn point_cylinder(p: V, a: V, b: V, rad: f64) -> f64 {
    let axis = b - a;
    let len = axis.norm();
    let u = axis / len;
    let t = (p - a).dot(&u);
    let radial = ((p - a) - u * t).norm() - rad;
    let axial = (t - len / 2.0).abs() - len / 2.0;
    let (x, y) = (radial.max(0.0), axial.max(0.0));
    (x * x + y * y).sqrt() + radial.max(axial).min(0.0)
}

/// Lower and upper bounds of the signed distance between a capsule (segment a–b, radius r)
/// and a shape given by its signed point distance `sd` (1-Lipschitz): the least of `sd`
/// over n + 1 points of the segment, less r, is an upper bound; that less half the spacing
/// a lower bound (exact for a positive distance only: inside, `sd` is still 1-Lipschitz).
fn sampled(a: V, b: V, r: f64, n: usize, sd: impl Fn(V) -> f64) -> (f64, f64) {
    let m = (0..=n)
        .map(|i| sd(a + (b - a) * (i as f64 / n as f64)))
        .fold(f64::INFINITY, f64::min);
    let h = (b - a).norm() / n as f64;
    (m - r - h / 2.0, m - r)
}

// ---------------------------------------------------------------- random set-up

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn random_q(g: &mut ChaCha8Rng) -> Joints {
    Joints::try_new(std::array::from_fn(|_| g.gen_range(-PI..PI))).unwrap()
}

fn point(g: &mut ChaCha8Rng, r: f64) -> V {
    V::new(g.gen_range(-r..r), g.gen_range(-r..r), g.gen_range(-r..r))
}

/// The paper arm, or a random one, with a random base (within 50 mm) and tool (within
/// 15 mm, sometimes none: a zero-length W–TCP link).
fn random_robot(g: &mut ChaCha8Rng) -> Robot {
    let mut robot = if g.gen_bool(0.5) {
        Robot::paper()
    } else {
        let d: [f64; 4] = std::array::from_fn(|_| g.gen_range(5.0..40.0));
        Robot::new(Geometry::new(d[0], d[1], d[2], d[3]).unwrap())
    };
    let pose = |g: &mut ChaCha8Rng, r: f64| {
        let p = point(g, r);
        Pose::from_xyz_rpy([
            p.x,
            p.y,
            p.z,
            g.gen_range(-PI..PI),
            g.gen_range(-1.5..1.5),
            g.gen_range(-PI..PI),
        ])
        .unwrap()
    };
    robot = robot.with_base(pose(g, 50.0));
    if g.gen_bool(0.7) {
        robot = robot.with_tool(pose(g, 15.0));
    }
    robot
}

fn random_radii(g: &mut ChaCha8Rng) -> LinkRadii {
    LinkRadii::try_new(std::array::from_fn(|_| g.gen_range(0.0..4.0))).unwrap()
}

fn segments(s: &Skeleton) -> [(V, V); 5] {
    Link::ALL.map(|l| s.segment(l))
}

/// The witness points lie on the two surfaces and are |distance| apart.
fn check_witness(c: &Clearance, link_seg: (V, V), r: f64, other: impl Fn(V) -> f64) {
    let [w1, w2] = c.witness;
    assert!(
        ((w1 - w2).norm() - c.distance.abs()).abs() < 1e-7,
        "{c:?}: witness distance {}",
        (w1 - w2).norm()
    );
    assert!(
        (point_seg(w1, link_seg.0, link_seg.1) - r).abs() < 1e-7,
        "{c:?}"
    );
    assert!(other(w2).abs() < 1e-7, "{c:?}: {}", other(w2));
}

// ---------------------------------------------------------------- the tests

#[test]
fn own_segment_distance_agrees_with_dense_sampling() {
    // The reference itself: its distance is at most, and within the spacing of, the
    // least distance over a dense grid of point pairs.
    let mut g = rng(1);
    for _ in 0..200 {
        let (p1, q1, p2, q2) = (
            point(&mut g, 50.0),
            point(&mut g, 50.0),
            point(&mut g, 50.0),
            point(&mut g, 50.0),
        );
        let exact = seg_seg(p1, q1, p2, q2);
        let n = 300;
        let mut m = f64::INFINITY;
        for i in 0..=n {
            let x = p1 + (q1 - p1) * (i as f64 / n as f64);
            m = m.min(point_seg(x, p2, q2));
        }
        let h = (q1 - p1).norm() / n as f64;
        assert!(exact <= m + 1e-12 && exact >= m - h, "{exact} vs {m}");
    }
}

#[test]
fn skeleton_is_placed_by_the_base_and_tool_frames() {
    let mut g = rng(2);
    for _ in 0..200 {
        let robot = random_robot(&mut g);
        let q = random_q(&mut g);
        let s = Skeleton::of(&robot, &q).unwrap();
        let fk = robot.fk(&q);
        let p = s.points();
        let d1 = robot.arm().geometry().d1();
        let base = robot.base();
        let shoulder = base.rotation() * V::new(0.0, 0.0, d1) + base.position();
        assert!((p[0] - base.position()).norm() < 1e-12);
        assert!((p[1] - shoulder).norm() < 1e-9);
        assert!((p[4] - fk.wrist.position()).norm() < 1e-9);
        assert!((p[5] - fk.tcp.position()).norm() < 1e-9);
        // The tool link's length is the tool frame's offset.
        assert!(((p[5] - p[4]).norm() - robot.tool().position().norm()).abs() < 1e-9);
    }
}

#[test]
fn capsule_capsule_clearance_matches_own_segment_distances() {
    let mut g = rng(3);
    let mut hits = [0usize; 3]; // obstacle pairs, self pairs, overlaps seen
    for _ in 0..400 {
        let robot = random_robot(&mut g);
        let q = random_q(&mut g);
        let radii = random_radii(&mut g);
        let caps: Vec<(V, V, f64)> = (0..g.gen_range(1..6))
            .map(|_| {
                let a = point(&mut g, 70.0);
                (a, a + point(&mut g, 30.0), g.gen_range(0.0..8.0))
            })
            .collect();
        let obstacles = caps
            .iter()
            .map(|&(a, b, radius)| Obstacle::new(Shape::Capsule { a, b, radius }).unwrap())
            .collect();
        let ignore: Vec<(Link, Link)> = if g.gen_bool(0.3) {
            vec![(Link::ElbowWrist, Link::ShoulderA)]
        } else {
            vec![]
        };
        let scene = Scene::new(radii, obstacles).ignoring(&ignore).unwrap();
        let s = Skeleton::of(&robot, &q).unwrap();
        let segs = segments(&s);
        // Own brute force over every pair, in the scene's pair order.
        let mut own: Vec<(f64, Pair)> = Vec::new();
        for link in Link::ALL {
            let (a, b) = segs[link.index()];
            for (k, &(ca, cb, cr)) in caps.iter().enumerate() {
                own.push((
                    seg_seg(a, b, ca, cb) - radii.get(link) - cr,
                    Pair::Obstacle { link, obstacle: k },
                ));
            }
        }
        for i in 0..5 {
            for j in i + 2..5 {
                let (la, lb) = (Link::ALL[i], Link::ALL[j]);
                if ignore.contains(&(lb, la)) || ignore.contains(&(la, lb)) {
                    continue;
                }
                let (a, b) = segs[i];
                let (c, d) = segs[j];
                own.push((
                    seg_seg(a, b, c, d) - radii.get(la) - radii.get(lb),
                    Pair::SelfCollision { a: la, b: lb },
                ));
            }
        }
        assert_eq!(own.iter().map(|o| o.1).collect::<Vec<_>>(), scene.pairs());
        // Each pair on its own; where the cores overlap (own core distance 0) the signed
        // distance is at most minus the sum of the radii.
        for &(d, pair) in &own {
            let c = scene.distance(&s, pair).unwrap();
            let r_sum = match pair {
                Pair::Obstacle { link, obstacle } => radii.get(link) + caps[obstacle].2,
                Pair::SelfCollision { a, b } => radii.get(a) + radii.get(b),
            };
            if d + r_sum > 1e-9 {
                assert!(
                    (c.distance - d).abs() < 1e-9,
                    "{pair}: {} vs own {d}",
                    c.distance
                );
            } else {
                hits[2] += 1;
                assert!(c.distance <= -r_sum + 1e-9, "{pair}: {}", c.distance);
            }
        }
        // The culled query gives the least over all pairs.
        let best = own.iter().map(|o| o.0).fold(f64::INFINITY, f64::min);
        let c = scene.clearance(&s).unwrap().unwrap();
        let own_at = own.iter().find(|o| o.1 == c.pair).unwrap().0;
        assert!(
            (c.distance - best).abs() < 1e-9,
            "{} vs own {best}",
            c.distance
        );
        assert!(
            (own_at - best).abs() < 1e-9,
            "pair {} is not the closest",
            c.pair
        );
        // The grid's question, at thresholds around the least distance: a pair below the
        // threshold (by the own distance too) exactly when the least one is below it.
        for t in [best - 1.0, best - 1e-6, best + 1e-6, best + 0.5, best + 5.0] {
            match scene.first_below(&s, t).unwrap() {
                None => assert!(best >= t - 1e-9, "none below {t}, own least {best}"),
                Some(f) => {
                    assert!(f.distance < t && best < t + 1e-9, "{} at {t}", f.distance);
                    let d = scene.distance(&s, f.pair).unwrap().distance;
                    assert!(
                        (d - f.distance).abs() < 1e-9,
                        "{}: {d} vs {}",
                        f.pair,
                        f.distance
                    );
                }
            }
        }
        match c.pair {
            Pair::Obstacle { link, obstacle } => {
                hits[0] += 1;
                let (ca, cb, cr) = caps[obstacle];
                if c.distance > -1e-9 {
                    check_witness(&c, segs[link.index()], radii.get(link), |p| {
                        point_seg(p, ca, cb) - cr
                    });
                }
            }
            Pair::SelfCollision { a, b } => {
                hits[1] += 1;
                let (sa, sb) = segs[b.index()];
                if c.distance > -1e-9 {
                    check_witness(&c, segs[a.index()], radii.get(a), |p| {
                        point_seg(p, sa, sb) - radii.get(b)
                    });
                }
            }
        }
    }
    // Both kinds of pair were the closest some of the time, and some cores overlapped.
    assert!(hits.iter().all(|&h| h > 10), "{hits:?}");
}

#[test]
fn capsule_sphere_clearance_matches_own_point_distances() {
    let mut g = rng(4);
    let mut negative = 0;
    for _ in 0..400 {
        let robot = random_robot(&mut g);
        let q = random_q(&mut g);
        let radii = random_radii(&mut g);
        let s = Skeleton::of(&robot, &q).unwrap();
        // Half anywhere, half near a point of the arm (so that some collide).
        let balls: Vec<(V, f64)> = (0..5)
            .map(|k| {
                let c = if k % 2 == 0 {
                    point(&mut g, 70.0)
                } else {
                    let (a, b) = s.segment(Link::ALL[g.gen_range(0..5)]);
                    a + (b - a) * g.gen_range(0.0..1.0) + point(&mut g, 12.0)
                };
                (c, g.gen_range(0.0..10.0))
            })
            .collect();
        let obstacles = balls
            .iter()
            .map(|&(center, radius)| Obstacle::new(Shape::Sphere { center, radius }).unwrap())
            .collect();
        let scene = Scene::new(radii, obstacles).without_self_collision();
        let segs = segments(&s);
        let mut best = (f64::INFINITY, None);
        for link in Link::ALL {
            let (a, b) = segs[link.index()];
            for (k, &(c, r)) in balls.iter().enumerate() {
                let d = point_seg(c, a, b) - radii.get(link) - r;
                let pair = Pair::Obstacle { link, obstacle: k };
                // Exact also inside (the core is a point): minus the penetration depth.
                let got = scene.distance(&s, pair).unwrap().distance;
                assert!((got - d).abs() < 1e-9, "{pair}: {got} vs own {d}");
                if d < best.0 {
                    best = (d, Some(pair));
                }
            }
        }
        let c = scene.clearance(&s).unwrap().unwrap();
        assert!((c.distance - best.0).abs() < 1e-9);
        assert_eq!(Some(c.pair), best.1);
        if c.distance < 0.0 {
            negative += 1;
        }
        if let Pair::Obstacle { link, obstacle } = c.pair {
            let (center, r) = balls[obstacle];
            if (point_seg(center, segs[link.index()].0, segs[link.index()].1)) > 1e-9 {
                check_witness(&c, segs[link.index()], radii.get(link), |p| {
                    (p - center).norm() - r
                });
            }
        }
    }
    assert!(negative > 10 && negative < 390, "{negative} of 400 collide");
}

#[test]
fn box_cylinder_and_half_space_lie_within_sampled_bounds() {
    let mut g = rng(5);
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..300 {
        let robot = random_robot(&mut g);
        let q = random_q(&mut g);
        let radii = random_radii(&mut g);
        let s = Skeleton::of(&robot, &q).unwrap();
        let (center, half) = (point(&mut g, 60.0), point(&mut g, 15.0).abs());
        let rpy = [
            g.gen_range(-PI..PI),
            g.gen_range(-1.5..1.5),
            g.gen_range(-PI..PI),
        ];
        let rot = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        let (ca, cb, cr) = (
            point(&mut g, 60.0),
            point(&mut g, 60.0),
            g.gen_range(1.0..10.0),
        );
        let (hp, hn) = (point(&mut g, 40.0), point(&mut g, 1.0));
        let shapes = [
            Shape::Box {
                center,
                half_extents: half,
                rpy,
            },
            Shape::Cylinder {
                a: ca,
                b: cb,
                radius: cr,
            },
            Shape::HalfSpace {
                point: hp,
                normal: hn,
            },
        ];
        let scene = Scene::new(
            radii,
            shapes.iter().map(|s| Obstacle::new(*s).unwrap()).collect(),
        );
        let sd: [Box<dyn Fn(V) -> f64>; 3] = [
            Box::new(|p| point_box(p, center, half, &rot)),
            Box::new(|p| point_cylinder(p, ca, cb, cr)),
            Box::new(|p| (p - hp).dot(&hn.normalize())),
        ];
        for link in Link::ALL {
            let (a, b) = s.segment(link);
            let r = radii.get(link);
            for (k, f) in sd.iter().enumerate() {
                let got = scene
                    .distance(&s, Pair::Obstacle { link, obstacle: k })
                    .unwrap()
                    .distance;
                let (lo, hi) = sampled(a, b, r, 2000, f);
                if k == 2 {
                    // A half-space's signed distance is linear along the segment: exact at
                    // an end, also inside.
                    let exact = f(a).min(f(b)) - r;
                    assert!((got - exact).abs() < 1e-9, "half-space {got} vs {exact}");
                } else if hi > 1e-6 {
                    // Boxes and cylinders go through parry's GJK, whose stopping tolerance
                    // leaves ~1e-6 mm at 50 mm: allow 1e-5 mm above the sampled bound.
                    worst = worst.max(got - hi);
                    assert!(
                        got <= hi + 1e-5 && got >= lo - 1e-9,
                        "{k}: {got} not in [{lo}, {hi}]"
                    );
                } else {
                    // Overlapping: negative, and no deeper than the deepest core point.
                    assert!(got <= 1e-6, "{k}: {got} but a sampled point is inside");
                }
            }
        }
    }
    println!("box/cylinder: largest excess over the sampled upper bound {worst:.3e} mm");
}

#[test]
fn a_known_collision_gives_negative_clearance() {
    let robot = Robot::paper();
    let q = Joints::try_new([0.3, -0.4, 0.9, 0.2, -0.5, 0.7, 0.1]).unwrap();
    let s = Skeleton::of(&robot, &q).unwrap();
    let e = s.points()[3];
    // A ball of 3 mm around the elbow E: the links A–E and E–W both reach into it.
    let ball = Obstacle::new(Shape::Sphere {
        center: e,
        radius: 3.0,
    })
    .unwrap();
    let scene = Scene::new(LinkRadii::DEFAULT, vec![ball]).without_self_collision();
    let c = scene.clearance(&s).unwrap().unwrap();
    assert!((c.distance - (-5.0)).abs() < 1e-9, "{c:?}");
    assert_eq!(
        c.pair,
        Pair::Obstacle {
            link: Link::AElbow,
            obstacle: 0
        }
    );
    // Touching: a ball whose surface is the capsule's gives zero.
    let w = s.points()[4];
    let (a, b) = s.segment(Link::ElbowWrist);
    let out = (w - a).cross(&V::new(0.3, 0.1, 1.0)).normalize();
    let mid = (a + b) / 2.0 + out * 7.0;
    let touch = Obstacle::new(Shape::Sphere {
        center: mid,
        radius: 5.0,
    })
    .unwrap();
    let scene = Scene::new(LinkRadii::DEFAULT, vec![touch]).without_self_collision();
    let d = scene
        .distance(
            &s,
            Pair::Obstacle {
                link: Link::ElbowWrist,
                obstacle: 0,
            },
        )
        .unwrap();
    assert!(d.distance.abs() < 1e-9, "{d:?}");
    // Self-collision: random configurations whose non-adjacent links overlap by the
    // test's own segment distances (radii 2 + 2 mm) by more than 0.5 mm.
    let mut g = rng(6);
    let scene = Scene::new(LinkRadii::DEFAULT, vec![]);
    let mut found = 0;
    for _ in 0..20000 {
        let q = random_q(&mut g);
        let s = Skeleton::of(&robot, &q).unwrap();
        let segs = segments(&s);
        let own = (0..5)
            .flat_map(|i| (i + 2..5).map(move |j| (i, j)))
            .map(|(i, j)| seg_seg(segs[i].0, segs[i].1, segs[j].0, segs[j].1) - 4.0)
            .fold(f64::INFINITY, f64::min);
        if own < -0.5 {
            found += 1;
            let c = scene.clearance(&s).unwrap().unwrap();
            assert!(c.distance <= 0.0, "own {own}, got {c:?}");
            assert!(matches!(c.pair, Pair::SelfCollision { .. }));
        }
    }
    assert!(found > 50, "{found} self-colliding configurations found");
}

#[test]
fn bad_shapes_and_radii_are_typed_errors() {
    let z = V::zeros();
    assert!(matches!(
        LinkRadii::try_new([1.0, 1.0, f64::NAN, 1.0, 1.0]),
        Err(CollisionError::LinkRadius {
            link: Link::AElbow,
            ..
        })
    ));
    assert!(matches!(
        LinkRadii::try_new([1.0, 1.0, 1.0, 1.0, -0.1]),
        Err(CollisionError::LinkRadius {
            link: Link::WristTcp,
            ..
        })
    ));
    let err = |s| Obstacle::new(s).unwrap_err();
    assert!(matches!(
        err(Shape::Sphere {
            center: z,
            radius: -1.0
        }),
        CollisionError::Radius {
            shape: "sphere",
            ..
        }
    ));
    assert!(matches!(
        err(Shape::Sphere {
            center: V::new(0.0, f64::INFINITY, 0.0),
            radius: 1.0
        }),
        CollisionError::NotFinite {
            field: "center",
            index: 1,
            ..
        }
    ));
    assert!(matches!(
        err(Shape::Box {
            center: z,
            half_extents: V::new(1.0, 1.0, -2.0),
            rpy: [0.0; 3]
        }),
        CollisionError::HalfExtent { axis: 2, .. }
    ));
    assert!(matches!(
        err(Shape::HalfSpace {
            point: z,
            normal: z
        }),
        CollisionError::ZeroNormal
    ));
    assert!(matches!(
        err(Shape::Cylinder {
            a: z,
            b: z,
            radius: 1.0
        }),
        CollisionError::ZeroAxis
    ));
    assert!(matches!(
        err(Shape::Cylinder {
            a: z,
            b: V::x(),
            radius: 0.0
        }),
        CollisionError::Radius {
            shape: "cylinder",
            ..
        }
    ));
    let scene = Scene::new(LinkRadii::DEFAULT, vec![]);
    assert_eq!(scene.self_pairs().len(), 6);
    assert!(matches!(
        scene.clone().ignoring(&[(Link::AElbow, Link::ElbowWrist)]),
        Err(CollisionError::NotChecked { .. })
    ));
    let fewer = scene.ignoring(&[(Link::WristTcp, Link::AElbow)]).unwrap();
    assert_eq!(fewer.self_pairs().len(), 5);
    assert!(!fewer.self_pairs().contains(&(Link::AElbow, Link::WristTcp)));
    // Nothing to check: no clearance.
    let s = Skeleton::of(&Robot::paper(), &Joints::try_new([0.0; 7]).unwrap()).unwrap();
    let empty = Scene::new(LinkRadii::DEFAULT, vec![]).without_self_collision();
    assert_eq!(empty.clearance(&s).unwrap(), None);
    assert!(matches!(
        empty.distance(
            &s,
            Pair::Obstacle {
                link: Link::AElbow,
                obstacle: 0
            }
        ),
        Err(CollisionError::NoSuchObstacle { index: 0, count: 0 })
    ));
    // The message names the link.
    let e = LinkRadii::try_new([1.0, -2.0, 1.0, 1.0, 1.0]).unwrap_err();
    assert!(e.to_string().contains("S-A"), "{e}");
}
