//! URDF `<collision>` import (issue 22): hand-written shapes on an exported arm's links
//! (every `<collision>` of the export removed first) give the link radii this file works
//! out by hand; the capsules hold the shapes at random joints (the shapes placed by the `k`
//! crate's FK of the URDF); skipped meshes and links without geometry are said; bad
//! shapes are errors naming the link; `import-urdf`'s TOML and `urdf = "…"` configs carry
//! the radii.

use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use redres::collision::{Link, Skeleton};
use redres::urdf_import::{import_urdf_in, import_urdf_toml_in, UrdfImportError};
use redres::{urdf, Arm, Geometry, Joints};
use std::path::{Path, PathBuf};

type V = Vector3<f64>;

/// A fresh directory for one test's files.
fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("redres-urdfcol-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The exported URDF of a 100/300/250/80 mm arm with every `<collision>` removed and
/// `extra` (link name, XML) added to those links.
fn urdf_with(extra: &[(&str, String)]) -> String {
    let arm = Arm::new(Geometry::new(100.0, 300.0, 250.0, 80.0).unwrap());
    let mut text = urdf::to_urdf(&arm);
    while let Some(a) = text.find("<collision>") {
        let b = text[a..].find("</collision>").unwrap() + a + "</collision>".len();
        text.replace_range(a..b, "");
    }
    // Each link's extras in their order, after the link's opening tag.
    let mut links: Vec<&str> = extra.iter().map(|(l, _)| *l).collect();
    links.dedup();
    for link in links {
        let xml: Vec<&str> = extra
            .iter()
            .filter(|(l, _)| *l == link)
            .map(|(_, x)| x.as_str())
            .collect();
        let open = format!("<link name=\"{link}\">");
        assert!(text.contains(&open), "{link}");
        text = text.replacen(&open, &format!("{open}\n{}", xml.join("\n")), 1);
    }
    text
}

fn collision(xyz: [f64; 3], rpy: [f64; 3], geometry: &str) -> String {
    format!(
        "<collision><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><geometry>{geometry}</geometry></collision>",
        xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
    )
}

/// An ASCII STL of one tetrahedron with these vertices (any unit).
fn tetra_stl(v: [[f64; 3]; 4]) -> String {
    let mut s = String::from("solid t\n");
    for f in [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]] {
        s += "facet normal 0 0 0\nouter loop\n";
        for i in f {
            s += &format!("vertex {} {} {}\n", v[i][0], v[i][1], v[i][2]);
        }
        s += "endloop\nendfacet\n";
    }
    s + "endsolid t\n"
}

const H: f64 = std::f64::consts::FRAC_PI_2;

/// The shapes of the main test (link frames are the exported D-H frames: link 2 at S with
/// S→A along x, link 3 at A with A→E along x, link 4 at E with E→W along −y, links 6, 7 at
/// W; the tool is identity, so W = TCP).
fn shapes() -> Vec<(&'static str, String)> {
    vec![
        // S-A: a capsule on the segment, 25 mm.
        (
            "link2",
            collision(
                [0.15, 0.0, 0.0],
                [0.0, H, 0.0],
                "<capsule radius=\"0.025\" length=\"0.3\"/>",
            ),
        ),
        // A-E: a cylinder on the segment, 30 mm.
        (
            "link3",
            collision(
                [0.125, 0.0, 0.0],
                [0.0, H, 0.0],
                "<cylinder radius=\"0.03\" length=\"0.25\"/>",
            ),
        ),
        // E-W: a 40 mm ball 10 mm off E along axis 4 (normal to E-W): 50 mm.
        (
            "link4",
            collision([0.0, 0.0, 0.01], [0.0; 3], "<sphere radius=\"0.04\"/>"),
        ),
        // E-W too: a .dae mesh (skipped) and a missing STL (skipped).
        (
            "link5",
            collision(
                [0.0; 3],
                [0.0; 3],
                "<mesh filename=\"package://arm/meshes/forearm.dae\"/>",
            ),
        ),
        (
            "link5",
            collision(
                [0.0; 3],
                [0.0; 3],
                "<mesh filename=\"meshes/missing.stl\"/>",
            ),
        ),
        // W-TCP: a box at W (half-diagonal √(10² + 20² + 30²) mm) and an STL mesh whose
        // farthest vertex from W is 0.05 m up (after its scale): 50 mm.
        (
            "link6",
            collision([0.0; 3], [0.0; 3], "<box size=\"0.02 0.04 0.06\"/>"),
        ),
        (
            "link7",
            collision(
                [0.0; 3],
                [0.0; 3],
                "<mesh filename=\"package://arm/meshes/flange.stl\" scale=\"2 1 1\"/>",
            ),
        ),
    ]
}

fn write_files(d: &Path) -> PathBuf {
    std::fs::create_dir_all(d.join("arm/meshes")).unwrap();
    std::fs::create_dir_all(d.join("arm/urdf")).unwrap();
    std::fs::write(
        d.join("arm/meshes/flange.stl"),
        tetra_stl([
            [0.0, 0.0, 0.0],
            [0.01, 0.0, 0.0],
            [0.0, 0.02, 0.0],
            [0.0, 0.0, 0.05],
        ]),
    )
    .unwrap();
    let file = d.join("arm/urdf/arm.urdf");
    std::fs::write(&file, urdf_with(&shapes())).unwrap();
    file
}

#[test]
fn collision_shapes_give_the_radii_worked_out_by_hand() {
    let d = dir("radii");
    let file = write_files(&d);
    let text = std::fs::read_to_string(&file).unwrap();
    let imp = import_urdf_in(&text, None, None, file.parent()).unwrap();
    let c = &imp.collision;
    let box_r = (100.0f64 + 400.0 + 900.0).sqrt();
    let want = [
        (Link::BaseShoulder, None),
        (Link::ShoulderA, Some(25.0)),
        (Link::AElbow, Some(30.0)),
        (Link::ElbowWrist, Some(50.0)),
        (Link::WristTcp, Some(50.0)),
    ];
    for (l, r) in want {
        match (c.radius(l), r) {
            // W-TCP's comes from the STL mesh: f32 vertices (0.05 m is 0.0500000007).
            (Some(got), Some(r)) => assert!((got - r).abs() < 1e-6 * r, "{l}: {got} vs {r}"),
            (got, r) => assert_eq!(got, r, "{l}"),
        }
    }
    let boxed = c.shapes.iter().find(|s| s.kind == "box").unwrap();
    assert_eq!(
        (boxed.urdf_link.as_str(), boxed.link),
        ("link6", Link::WristTcp)
    );
    assert!((boxed.radius - box_r).abs() < 1e-9, "{}", boxed.radius);
    let radii = c.link_radii().unwrap().to_array();
    assert_eq!(radii[0], 2.0, "O-S keeps the default");
    // The two link5 meshes are skipped, each with its reason.
    assert_eq!(c.skipped.len(), 2, "{:?}", c.skipped);
    assert!(
        c.skipped[0].reason.contains("only STL"),
        "{:?}",
        c.skipped[0]
    );
    assert!(
        c.skipped[1].reason.contains("not found"),
        "{:?}",
        c.skipped[1]
    );
    let said = c.describe();
    for s in [
        "O-S: no <collision> geometry, the default 2 mm",
        "S-A: 25.000 mm (link2 capsule #0",
        "W-TCP: 50.000 mm (link6 box #0: 37.417 mm; link7 mesh #0: 50.000 mm)",
        "skipped: link5 mesh #0: 'package://arm/meshes/forearm.dae': only STL meshes are read",
        "skipped: link5 mesh #1: 'meshes/missing.stl': file not found",
    ] {
        assert!(said.contains(s), "{s}\nnot in\n{said}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The capsules hold the shapes at random joints: points of each shape, placed by the `k`
/// crate's FK of the URDF (the child link frame of each joint), lie within the radius of
/// their link's segment (the robot's skeleton).
#[test]
fn the_capsules_hold_the_shapes_at_every_configuration() {
    let d = dir("hold");
    let file = write_files(&d);
    let text = std::fs::read_to_string(&file).unwrap();
    let imp = import_urdf_in(&text, None, None, file.parent()).unwrap();
    let radii = imp.collision.link_radii().unwrap();
    let chain = k::Chain::<f64>::from_urdf_file(&file).unwrap();
    let to_mm = |t: &Isometry3<f64>, p: [f64; 3]| {
        let w = t * nalgebra_k(p);
        V::new(w[0], w[1], w[2]) * 1000.0
    };
    // Points of each shape in its link frame (m): the surfaces' extreme points.
    let ball: Vec<[f64; 3]> = (0..200)
        .map(|k| {
            let (a, b) = (k as f64 * 0.7, k as f64 * 1.3);
            [
                0.04 * a.cos() * b.sin(),
                0.04 * a.sin() * b.sin(),
                0.01 + 0.04 * b.cos(),
            ]
        })
        .collect();
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            let s = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
            [0.01 * s(0), 0.02 * s(1), 0.03 * s(2)]
        })
        .collect();
    let rim: Vec<[f64; 3]> = (0..128)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 64.0;
            let x = if k < 64 { 0.0 } else { 0.25 };
            // The A-E cylinder's rims in link 3's frame (its axis along x).
            [x, 0.03 * a.cos(), 0.03 * a.sin()]
        })
        .collect();
    let mut g = crate::util::rng(22);
    let mut worst = f64::NEG_INFINITY;
    for _ in 0..100 {
        let q: [f64; 7] = std::array::from_fn(|_| g.gen_range(-3.0..3.0));
        chain.set_joint_positions_unchecked(&q);
        chain.update_transforms();
        let sk = Skeleton::of(&imp.robot, &Joints::try_new(q).unwrap()).unwrap();
        let frame = |j: &str| chain.find(j).unwrap().world_transform().unwrap();
        for (joint, link, pts) in [
            ("joint4", Link::ElbowWrist, &ball),
            ("joint6", Link::WristTcp, &corners),
            ("joint3", Link::AElbow, &rim),
        ] {
            let t = k_iso(&frame(joint));
            let (a, b) = sk.segment(link);
            for p in pts.iter() {
                let x = to_mm(&t, *p);
                let excess = point_seg(x, a, b) - radii.get(link);
                worst = worst.max(excess);
                assert!(excess <= 1e-9, "{link} at {q:?}: {excess}");
            }
        }
    }
    println!("shapes inside their capsules at 100 random q: largest excess {worst:.3e} mm");
    let _ = std::fs::remove_dir_all(&d);
}

fn nalgebra_k(p: [f64; 3]) -> nalgebra::Point3<f64> {
    nalgebra::Point3::new(p[0], p[1], p[2])
}

/// k's isometry (its own nalgebra) as ours, by components.
fn k_iso<T: KIso>(t: &T) -> Isometry3<f64> {
    t.to_ours()
}

trait KIso {
    fn to_ours(&self) -> Isometry3<f64>;
}

impl KIso for k::Isometry3<f64> {
    fn to_ours(&self) -> Isometry3<f64> {
        let r = self.rotation.to_rotation_matrix();
        let m = nalgebra::Matrix3::from_fn(|i, j| r[(i, j)]);
        let p = self.translation.vector;
        Isometry3::from_parts(
            nalgebra::Translation3::new(p[0], p[1], p[2]),
            nalgebra::UnitQuaternion::from_matrix(&m),
        )
    }
}

fn point_seg(x: V, a: V, b: V) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((x - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (x - (a + ab * t)).norm()
}

#[test]
fn bad_collision_shapes_are_errors_naming_the_link() {
    let d = dir("bad");
    std::fs::write(d.join("broken.stl"), "solid x\nfacet nonsense\n").unwrap();
    for (link, geometry, what) in [
        ("link2", "<sphere radius=\"-0.01\"/>", "radius"),
        ("link3", "<box size=\"0.01 -0.02 0.03\"/>", "size[1]"),
        (
            "link4",
            "<cylinder radius=\"0.01\" length=\"-1\"/>",
            "length",
        ),
        ("link6", "<mesh filename=\"broken.stl\"/>", "broken.stl"),
    ] {
        let text = urdf_with(&[(link, collision([0.0; 3], [0.0; 3], geometry))]);
        let e = import_urdf_in(&text, None, None, Some(&d)).unwrap_err();
        assert!(matches!(e, UrdfImportError::Collision { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("link '{link}'"))
                && msg.contains("<collision> 0")
                && msg.contains(what),
            "{msg}"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn import_urdf_writes_link_radii_and_urdf_configs_use_them() {
    #[derive(serde::Deserialize)]
    struct File {
        robot: redres::config::RobotSpec,
    }
    let d = dir("toml");
    let file = write_files(&d);
    let text = std::fs::read_to_string(&file).unwrap();
    let toml_text = import_urdf_toml_in(&text, None, None, file.parent()).unwrap();
    let back: File = toml::from_str(&toml_text).unwrap();
    let radii = back.robot.link_radii.clone().unwrap();
    let imp = import_urdf_in(&text, None, None, file.parent()).unwrap();
    // Written to 1e-6 mm where that moves a radius by at most 1e-9 mm (round-off).
    let exact = imp.collision.link_radii().unwrap().to_array();
    for (a, b) in radii.iter().zip(exact) {
        assert!((a - b).abs() <= 1e-9, "{a} vs {b}");
    }
    assert!(
        toml_text.contains("#   O-S: no <collision> geometry"),
        "{toml_text}"
    );
    // A URDF without any <collision>: no link_radii, and the output says so.
    let plain = urdf_with(&[]);
    let t = import_urdf_toml_in(&plain, None, None, None).unwrap();
    assert!(
        !t.contains("link_radii =") && t.contains("link_radii not written"),
        "{t}"
    );
    // A plan config with `urdf = "…"` and an obstacle checks the URDF's radii.
    let cfg =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml"))
            .unwrap();
    let cfg = cfg.replace(
        "geometry = [10.0, 20.0, 30.0, 20.0]",
        &format!("urdf = {:?}", file.display().to_string()),
    );
    assert!(cfg.contains("urdf = "));
    let cfg = format!(
        "{cfg}\n[[obstacles]]\nshape = \"sphere\"\ncenter = [0.0, 0.0, -900.0]\nradius = 1.0\n"
    );
    let plan = redres::config::RawConfig::parse(&cfg)
        .unwrap()
        .validate()
        .unwrap();
    let got = plan.collision.unwrap().scene().radii().to_array();
    assert_eq!(got, exact);
    // link_radii given beside `urdf` wins.
    let cfg2 = cfg.replace("[robot]\n", "[robot]\nlink_radii = [1, 1, 1, 1, 1]\n");
    let plan = redres::config::RawConfig::parse(&cfg2)
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(plan.collision.unwrap().scene().radii().to_array(), [1.0; 5]);
    let _ = std::fs::remove_dir_all(&d);
}

/// A near-ideal (calibrated) URDF: the radii go into `[robot]` before `[robot.chain]`.
#[test]
fn a_near_ideal_urdf_gets_link_radii_beside_its_chain() {
    let c: [[f64; 6]; 7] = std::array::from_fn(|i| {
        let f = i as f64 + 1.0;
        [0.1 * f.sin(), 0.05 * f.cos(), 0.0, 1e-4 * f.sin(), 0.0, 0.0]
    });
    let robot = redres::robot::Robot::paper().with_corrections(&c).unwrap();
    assert!(robot.is_calibrated());
    // The true chain's export has bare links: a ball on link 3 (A-E).
    let text = urdf::robot_to_urdf(&robot).replacen(
        "<link name=\"link3\"/>",
        &format!(
            "<link name=\"link3\">{}</link>",
            collision([0.0; 3], [0.0; 3], "<sphere radius=\"0.005\"/>")
        ),
        1,
    );
    assert!(text.contains("<collision>"));
    let t = import_urdf_toml_in(&text, None, None, None).unwrap();
    let (robot_part, chain_part) = t.split_once("[robot.chain]").unwrap();
    assert!(robot_part.contains("\nlink_radii = ["), "{t}");
    assert!(!chain_part.contains("link_radii"));
    #[derive(serde::Deserialize)]
    struct File {
        robot: redres::config::RobotSpec,
    }
    let back: File = toml::from_str(&t).unwrap();
    assert_eq!(back.robot.link_radii.as_ref().unwrap().len(), 5);
    assert!(back.robot.to_robot().unwrap().is_calibrated());
}
