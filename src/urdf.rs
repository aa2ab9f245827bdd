//! URDF export: the arm as a ROS robot description whose joint angles mean exactly
//! redres's θ1..θ7.
//!
//! # From modified D-H to URDF
//!
//! A URDF joint places its child link at `Trans(xyz) · RotRPY(rpy) · Rot(axis, q)` in the
//! parent link's frame, with `RotRPY(r, p, y) = Rz(y)·Ry(p)·Rx(r)` (the same convention as
//! redres's pose vector). A modified (Craig) D-H row is
//!
//! `T_{i-1,i} = RotX(α_{i-1}) · TransX(a_{i-1}) · RotZ(θ_i) · TransZ(d_i)`.
//!
//! `TransZ(d_i)` is a translation along the very axis `RotZ(θ_i)` turns about, so the two
//! commute: `RotZ(θ)·TransZ(d) = TransZ(d)·RotZ(θ)`. Hence
//!
//! `T_{i-1,i} = RotX(α)·Trans(a, 0, d) · RotZ(θ) = Trans(RotX(α)·(a, 0, d)) · RotX(α) · RotZ(θ)`,
//!
//! which is one URDF joint with `xyz = (a_{i-1}, −sin α_{i-1}·d_i, cos α_{i-1}·d_i)`,
//! `rpy = (α_{i-1}, 0, 0)` and `axis = (0, 0, 1)`: no extra fixed offset is needed, and the
//! URDF link `link{i}` *is* D-H frame {i}. With α ∈ {0, π/2} (docs/CONVENTIONS.md, "D-H table"):
//!
//! | joint | xyz (m) | rpy |
//! |---|---|---|
//! | joint1 | (0, 0, d1) | (0, 0, 0) |
//! | joint2 | (0, 0, 0) | (π/2, 0, 0) |
//! | joint3 | (d2, 0, 0) | (0, 0, 0) |
//! | joint4 | (d3, 0, 0) | (0, 0, 0) |
//! | joint5 | (0, −d4, 0) | (π/2, 0, 0) |
//! | joint6 | (0, 0, 0) | (π/2, 0, 0) |
//! | joint7 | (0, 0, 0) | (π/2, 0, 0) |
//!
//! A fixed joint `tip_joint` (identity origin) adds the link `tip`, which coincides with
//! frame {7} at the wrist centre W: the pose [`crate::fk::fk`] returns, in metres.
//!
//! # Units and the rest of the description
//!
//! Lengths are in metres (redres's millimetres / 1000), angles in radians. Every joint is
//! `revolute` with the arm's joint limits (the whole circle [−π, π] when a joint is free);
//! `effort` and `velocity` are required by the format but redres knows no dynamics: they are
//! placeholders (1 N·m, π rad/s), stated in the file. Links get simple solid geometry —
//! a cylinder along each segment O→S, S→A, A→E, E→W and a short cylinder along each wrist
//! axis — with the inertial of a solid aluminium cylinder (ρ = 2700 kg/m³) of that shape, so
//! that tools which require inertials (Gazebo, MoveIt's setup assistant) accept the file.
//! The root link `base_link` has visual and collision geometry but no inertial (KDL warns
//! about an inertial on the root link). The link radius is max(d1..d4)/15.

use crate::arm::Arm;
use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;

/// Names of the seven revolute joints in the exported URDF, θ1..θ7 in order.
pub use crate::joints::JOINT_NAMES;

/// Name of the fixed joint from `link7` to the tip frame.
pub const TIP_JOINT: &str = "tip_joint";

/// Name of the link that coincides with frame {7} at W.
pub const TIP_LINK: &str = "tip";

/// Density of the links' solid cylinders, kg/m³ (aluminium).
const DENSITY: f64 = 2700.0;

/// A solid cylinder in a link's frame: centre, orientation (rpy) and size, metres.
struct Cylinder {
    xyz: [f64; 3],
    rpy: [f64; 3],
    radius: f64,
    length: f64,
}

impl Cylinder {
    /// Mass and the principal moments (about the cylinder's own axes; z along its length).
    fn inertia(&self) -> (f64, [f64; 3]) {
        let (r, l) = (self.radius, self.length);
        let m = DENSITY * std::f64::consts::PI * r * r * l;
        let ixx = m * (3.0 * r * r + l * l) / 12.0;
        (m, [ixx, ixx, 0.5 * m * r * r])
    }
}

fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> String {
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2]
    )
}

fn write_link(s: &mut String, name: &str, shape: &Cylinder, inertial: bool, colour: &str) {
    let o = origin(shape.xyz, shape.rpy);
    let geom = format!(
        "<geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>",
        shape.radius, shape.length
    );
    let _ = writeln!(s, "  <link name=\"{name}\">");
    let _ = writeln!(
        s,
        "    <visual>\n      {o}\n      {geom}\n      <material name=\"{colour}\"/>\n    </visual>"
    );
    let _ = writeln!(
        s,
        "    <collision>\n      {o}\n      {geom}\n    </collision>"
    );
    if inertial {
        // The principal axes of the cylinder are those of its own frame (the visual origin).
        let (m, [ixx, iyy, izz]) = shape.inertia();
        let _ = writeln!(
            s,
            "    <inertial>\n      {o}\n      <mass value=\"{m}\"/>\n      <inertia ixx=\"{ixx}\" ixy=\"0\" ixz=\"0\" iyy=\"{iyy}\" iyz=\"0\" izz=\"{izz}\"/>\n    </inertial>"
        );
    }
    let _ = writeln!(s, "  </link>");
}

/// The arm as a URDF document (a complete XML file, UTF-8).
///
/// Joint `joint{i}`'s angle is redres's θi; link `tip` is frame {7} at W; lengths in
/// metres. See the module documentation for the D-H → URDF mapping.
///
/// ```
/// use redres::{urdf, Arm};
/// let text = urdf::to_urdf(&Arm::paper());
/// assert!(text.contains("<joint name=\"joint5\" type=\"revolute\">"));
/// assert!(text.contains("xyz=\"0 -0.02 0\"")); // joint5: (0, −d4, 0) with d4 = 20 mm
/// ```
#[must_use]
pub fn to_urdf(arm: &Arm) -> String {
    let g = arm.geometry();
    let [d1, d2, d3, d4] = g.as_array().map(|d| d / 1000.0);
    let radius = d1.max(d2).max(d3).max(d4) / 15.0;
    let half = FRAC_PI_2;
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- 7-DOF arm of Shi et al. (Sensors 2021), exported by redres {}.\n     Geometry d1..d4 = {}, {}, {}, {} mm (written in metres). joint1..joint7 are\n     redres's theta1..theta7 (modified D-H, the table of redres::fk::dh_table); link \"tip\" is frame 7 at\n     the wrist centre W. Joint effort and velocity limits are placeholders (redres has no\n     dynamics); link inertials are solid aluminium cylinders of the drawn shape. -->",
        env!("CARGO_PKG_VERSION"),
        g.d1(),
        g.d2(),
        g.d3(),
        g.d4()
    );
    let _ = writeln!(s, "<robot name=\"redres_arm\">");
    let _ = writeln!(
        s,
        "  <material name=\"grey\"><color rgba=\"0.6 0.6 0.6 1\"/></material>"
    );
    let _ = writeln!(
        s,
        "  <material name=\"blue\"><color rgba=\"0 0.45 0.7 1\"/></material>"
    );
    let _ = writeln!(
        s,
        "  <material name=\"orange\"><color rgba=\"0.9 0.62 0 1\"/></material>"
    );

    // Links: each draws the segment from its own origin to the next joint's origin.
    let along_z = |len: f64, centre: [f64; 3]| Cylinder {
        xyz: centre,
        rpy: [0.0, 0.0, 0.0],
        radius,
        length: len,
    };
    write_link(
        &mut s,
        "base_link",
        &along_z(d1, [0.0, 0.0, 0.5 * d1]),
        false,
        "grey",
    );
    let links = dh_link_shapes(d2, d3, d4, radius);
    for (i, (shape, colour)) in links.iter().enumerate() {
        write_link(&mut s, &format!("link{}", i + 1), shape, true, colour);
    }
    let _ = writeln!(
        s,
        "  <link name=\"{TIP_LINK}\"/>\n  <!-- joint origins: xyz = RotX(alpha_(i-1))·(a_(i-1), 0, d_i), rpy = (alpha_(i-1), 0, 0) -->"
    );

    // Joints: the D-H table (α_{i-1} = π/2?, a_{i-1}, d_i), in metres.
    let rows = crate::fk::dh_table(g).map(|r| (r.alpha_half_pi, r.a / 1000.0, r.d / 1000.0));
    for (i, &(half_pi, a, d)) in rows.iter().enumerate() {
        let parent = if i == 0 {
            "base_link".to_string()
        } else {
            format!("link{i}")
        };
        // RotX(α)·(a, 0, d) = (a, −sα·d, cα·d); α ∈ {0, π/2} written exactly.
        let (xyz, rpy) = if half_pi {
            ([a, if d == 0.0 { 0.0 } else { -d }, 0.0], [half, 0.0, 0.0])
        } else {
            ([a, 0.0, d], [0.0, 0.0, 0.0])
        };
        let lim = arm.limits()[i];
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link{}\"/>\n    {}\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"1\" velocity=\"{}\"/>\n  </joint>",
            JOINT_NAMES[i],
            i + 1,
            origin(xyz, rpy),
            lim.min(),
            lim.max(),
            std::f64::consts::PI
        );
    }
    let _ = writeln!(
        s,
        "  <joint name=\"{TIP_JOINT}\" type=\"fixed\">\n    <parent link=\"link7\"/>\n    <child link=\"{TIP_LINK}\"/>\n    {}\n  </joint>",
        origin([0.0; 3], [0.0; 3])
    );
    let _ = writeln!(s, "</robot>");
    s
}

/// Name of the fixed joint from the world link `base_link` to frame 0 in
/// [`robot_to_urdf`].
pub const BASE_JOINT: &str = "base_joint";

/// Name of the fixed joint from `tip` (frame 7 at W) to the TCP link in [`robot_to_urdf`].
pub const TOOL_JOINT: &str = "tool_joint";

/// Name of the TCP link (the chain's single leaf) in [`robot_to_urdf`].
pub const TOOL_LINK: &str = "tool";

/// Link shapes of `link1`..`link7`, in D-H frame coordinates (the same as [`to_urdf`]'s).
fn dh_link_shapes(d2: f64, d3: f64, d4: f64, radius: f64) -> [(Cylinder, &'static str); 7] {
    let half = FRAC_PI_2;
    let wrist = || Cylinder {
        xyz: [0.0; 3],
        rpy: [0.0; 3],
        radius,
        length: 2.0 * radius,
    };
    let along_x = |len: f64| Cylinder {
        xyz: [0.5 * len, 0.0, 0.0],
        rpy: [0.0, half, 0.0],
        radius,
        length: len,
    };
    [
        (wrist(), "orange"),
        (along_x(d2), "blue"),
        (along_x(d3), "blue"),
        (
            Cylinder {
                xyz: [0.0, -0.5 * d4, 0.0],
                rpy: [half, 0.0, 0.0],
                radius,
                length: d4,
            },
            "blue",
        ),
        (wrist(), "orange"),
        (wrist(), "orange"),
        (wrist(), "orange"),
    ]
}

/// A robot (base, tool, joint conventions, limits) as a URDF document whose joint angles
/// are the user's.
///
/// The chain is `base_link` (the world) —`base_joint` (fixed, the base pose)→ `link0`
/// (frame 0) —`joint1`…`joint7`→ `link1`…`link7` —`tip_joint` (fixed, identity)→ `tip`
/// (frame 7 at W) —`tool_joint` (fixed, the tool pose)→ `tool` (the TCP). Joint i has the
/// origin of D-H row i followed by RotZ(offset_i) — `xyz = RotX(α_{i-1})·(a_{i-1}, 0, d_i)`,
/// `rpy` of RotX(α_{i-1})·RotZ(offset_i) — and the axis `0 0 direction_i`, so link i is
/// D-H frame i at θ_model = direction·q + offset. Limited joints are `revolute` with the
/// user's limits (any finite range), the others `continuous`. Lengths in metres.
/// [`crate::urdf_import::import_urdf`] reads this back as the same robot.
///
/// A robot with a true chain ([`crate::robot::Robot::chain`]) is written as that chain
/// (see [`chain_to_urdf`]).
///
/// ```
/// use redres::{robot::Robot, urdf};
/// let text = urdf::robot_to_urdf(&Robot::paper());
/// assert!(text.contains("<joint name=\"joint3\" type=\"continuous\">"));
/// ```
#[must_use]
pub fn robot_to_urdf(robot: &crate::robot::Robot) -> String {
    if let Some(chain) = robot.chain() {
        return chain_to_urdf(robot, chain);
    }
    use crate::robot::rpy_of;
    use nalgebra::{Matrix3, Rotation3, Vector3};
    let g = robot.arm().geometry();
    let [d1, d2, d3, d4] = g.as_array().map(|d| d / 1000.0);
    let radius = d1.max(d2).max(d3).max(d4) / 15.0;
    let xyz_m = |p: &Vector3<f64>| [p.x / 1000.0, p.y / 1000.0, p.z / 1000.0];
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- 7-DOF arm of Shi et al. (Sensors 2021) with base, tool and joint conventions,\n     exported by redres {}. Geometry d1..d4 = {}, {}, {}, {} mm (written in metres).\n     joint1..joint7 are the user's joints: model angle = direction * q + offset, each\n     joint's origin carrying the D-H row and RotZ(offset), its axis 0 0 direction.\n     link0 is frame 0, link i is D-H frame i, \"tip\" is frame 7 at W, \"tool\" the TCP.\n     Effort and velocity limits are placeholders (redres has no dynamics). -->",
        env!("CARGO_PKG_VERSION"),
        g.d1(),
        g.d2(),
        g.d3(),
        g.d4()
    );
    let _ = writeln!(s, "<robot name=\"redres_robot\">");
    for (name, rgba) in [
        ("grey", "0.6 0.6 0.6 1"),
        ("blue", "0 0.45 0.7 1"),
        ("orange", "0.9 0.62 0 1"),
    ] {
        let _ = writeln!(
            s,
            "  <material name=\"{name}\"><color rgba=\"{rgba}\"/></material>"
        );
    }
    let _ = writeln!(s, "  <link name=\"base_link\"/>");
    write_link(
        &mut s,
        "link0",
        &Cylinder {
            xyz: [0.0, 0.0, 0.5 * d1],
            rpy: [0.0; 3],
            radius,
            length: d1,
        },
        true,
        "grey",
    );
    for (i, (shape, colour)) in dh_link_shapes(d2, d3, d4, radius).iter().enumerate() {
        write_link(&mut s, &format!("link{}", i + 1), shape, true, colour);
    }
    let _ = writeln!(
        s,
        "  <link name=\"{TIP_LINK}\"/>\n  <link name=\"{TOOL_LINK}\"/>"
    );
    let base = robot.base();
    let _ = writeln!(
        s,
        "  <joint name=\"{BASE_JOINT}\" type=\"fixed\">\n    <parent link=\"base_link\"/>\n    <child link=\"link0\"/>\n    {}\n  </joint>",
        origin(xyz_m(base.position()), rpy_of(base.rotation()))
    );
    let rows: [(bool, f64, f64); 7] = [
        (false, 0.0, d1),
        (true, 0.0, 0.0),
        (false, d2, 0.0),
        (false, d3, 0.0),
        (true, 0.0, d4),
        (true, 0.0, 0.0),
        (true, 0.0, 0.0),
    ];
    for (i, &(half_pi, a, d)) in rows.iter().enumerate() {
        let map = robot.joint_maps()[i];
        let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), map.offset()).matrix();
        let (xyz, r) = if half_pi {
            let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
            ([a, if d == 0.0 { 0.0 } else { -d }, 0.0], rx * rz)
        } else {
            ([a, 0.0, d], rz)
        };
        let rpy = if map.offset() == 0.0 {
            [if half_pi { FRAC_PI_2 } else { 0.0 }, 0.0, 0.0]
        } else {
            rpy_of(&r)
        };
        let (kind, limit) = limit_tag(robot, i);
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"link{i}\"/>\n    <child link=\"link{}\"/>\n    {}\n    <axis xyz=\"0 0 {}\"/>\n    {limit}\n  </joint>",
            JOINT_NAMES[i],
            i + 1,
            origin(xyz, rpy),
            map.direction().as_i8()
        );
    }
    let tool = robot.tool();
    let _ = writeln!(
        s,
        "  <joint name=\"{TIP_JOINT}\" type=\"fixed\">\n    <parent link=\"link7\"/>\n    <child link=\"{TIP_LINK}\"/>\n    {}\n  </joint>",
        origin([0.0; 3], [0.0; 3])
    );
    let _ = writeln!(
        s,
        "  <joint name=\"{TOOL_JOINT}\" type=\"fixed\">\n    <parent link=\"{TIP_LINK}\"/>\n    <child link=\"{TOOL_LINK}\"/>\n    {}\n  </joint>",
        origin(xyz_m(tool.position()), rpy_of(tool.rotation()))
    );
    let _ = writeln!(s, "</robot>");
    s
}

/// The URDF joint type and `<limit>` of joint `i` (0-based): `revolute` with the user's
/// limits, or `continuous`.
fn limit_tag(robot: &crate::robot::Robot, i: usize) -> (&'static str, String) {
    match robot.limits()[i] {
        Some(l) => (
            "revolute",
            format!(
                "<limit lower=\"{}\" upper=\"{}\" effort=\"1\" velocity=\"{}\"/>",
                l.min(),
                l.max(),
                std::f64::consts::PI
            ),
        ),
        None => (
            "continuous",
            format!(
                "<limit effort=\"1\" velocity=\"{}\"/>",
                std::f64::consts::PI
            ),
        ),
    }
}

/// The true chain of a calibrated robot as a URDF: `base_link` (the chain's world),
/// `joint1` … `joint7` with the chain's origins (metres, rpy by [`crate::chain::rpy_of`])
/// and axes, links `link1` … `link7` (link i the frame of joint i, no geometry: redres
/// knows the chain, not the shapes), and a fixed `tool_joint` to the link `tool` (the
/// TCP). Limits as in [`robot_to_urdf`]. [`crate::urdf_import::import_urdf`] reads it back
/// as the same chain (to round-off of the metre and rpy conversions).
#[must_use]
pub fn chain_to_urdf(robot: &crate::robot::Robot, chain: &crate::chain::Chain) -> String {
    let m = |p: [f64; 3]| p.map(|x| x / 1000.0);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- 7-DOF arm of Shi et al. (Sensors 2021), its true (calibrated) chain exported by\n     redres {}: joint i's origin in link i-1 and its axis, as redres holds them (metres).\n     joint1..joint7 are the user's joints; \"tool\" is the TCP. Links carry no geometry.\n     Effort and velocity limits are placeholders (redres has no dynamics). -->",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(s, "<robot name=\"redres_robot\">");
    let _ = writeln!(s, "  <link name=\"base_link\"/>");
    for i in 1..=7 {
        let _ = writeln!(s, "  <link name=\"link{i}\"/>");
    }
    let _ = writeln!(s, "  <link name=\"{TOOL_LINK}\"/>");
    for (i, j) in chain.joints().iter().enumerate() {
        let (xyz, rpy) = j.origin().xyz_rpy();
        let a = j.axis();
        let (kind, limit) = limit_tag(robot, i);
        let parent = if i == 0 {
            "base_link".to_string()
        } else {
            format!("link{i}")
        };
        let _ = writeln!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{parent}\"/>\n    <child link=\"link{}\"/>\n    {}\n    <axis xyz=\"{} {} {}\"/>\n    {limit}\n  </joint>",
            JOINT_NAMES[i],
            i + 1,
            origin(m(xyz), rpy),
            a[0],
            a[1],
            a[2]
        );
    }
    let (xyz, rpy) = chain.tool().xyz_rpy();
    let _ = writeln!(
        s,
        "  <joint name=\"{TOOL_JOINT}\" type=\"fixed\">\n    <parent link=\"link7\"/>\n    <child link=\"{TOOL_LINK}\"/>\n    {}\n  </joint>",
        origin(m(xyz), rpy)
    );
    let _ = writeln!(s, "</robot>");
    s
}
