//! The imported robot written as a TOML `[robot]` table.

use crate::config::{ChainSpec, LimitSpec, RobotSpec};
use crate::robot::Robot;

/// The robot as a TOML `[robot]` table (geometry, base, tool, joint_offsets,
/// joint_directions, limits), every number written so that it reads back exactly; what
/// `redres import-urdf` prints. A robot with a true chain is written as its limits and a
/// `[robot.chain]` table (joint1 … joint7 and the tool), its fitted nominal arm as a
/// comment. Base and tool rpy by [`crate::robot::rpy_of`].
///
/// ```
/// use redres::{config::RobotSpec, robot::Robot, urdf_import};
/// let text = urdf_import::robot_toml(&Robot::paper(), "");
/// #[derive(serde::Deserialize)]
/// struct File { robot: RobotSpec }
/// let back: File = toml::from_str(&text).unwrap();
/// assert_eq!(back.robot.to_robot().unwrap(), Robot::paper());
/// ```
#[must_use]
pub fn robot_toml(robot: &Robot, comment: &str) -> String {
    let spec = RobotSpec::of(robot);
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str("[robot]\n");
    if let Some(chain) = &spec.chain {
        return chain_toml(s, robot, chain, &spec.limits.unwrap_or_default());
    }
    let g = spec.geometry.unwrap_or_default();
    s.push_str(&format!("geometry = {}  # d1..d4, mm\n", list(&g)));
    let b = spec.base.unwrap_or_default();
    s.push_str(&format!(
        "base = {}  # frame 0 in the world: x, y, z (mm), roll, pitch, yaw (rad)\n",
        list(&b)
    ));
    let t = spec.tool.unwrap_or_default();
    s.push_str(&format!(
        "tool = {}  # TCP in frame 7 (at W): x, y, z (mm), roll, pitch, yaw (rad)\n",
        list(&t)
    ));
    let o = spec.joint_offsets.unwrap_or_default();
    s.push_str(&format!(
        "joint_offsets = {}  # rad: model = direction * user + offset\n",
        list(&o)
    ));
    let d: Vec<String> = spec
        .joint_directions
        .unwrap_or_default()
        .iter()
        .map(|d| d.to_string())
        .collect();
    s.push_str(&format!("joint_directions = [{}]\n", d.join(", ")));
    s.push_str(&limits_line(&spec.limits.unwrap_or_default()));
    s
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| fmt_f64(*x)).collect();
    format!("[{}]", items.join(", "))
}

fn limits_line(limits: &[LimitSpec]) -> String {
    let l: Vec<String> = limits
        .iter()
        .map(|l| match l {
            LimitSpec::Range([a, b]) => format!("[{}, {}]", fmt_f64(*a), fmt_f64(*b)),
            LimitSpec::Continuous(_) => "\"continuous\"".into(),
        })
        .collect();
    format!("limits = [{}]  # rad, user's joint space\n", l.join(", "))
}

/// The `[robot]` limits and the `[robot.chain]` table of a robot with a true chain, the
/// fitted nominal arm as a comment.
fn chain_toml(mut s: String, robot: &Robot, chain: &ChainSpec, limits: &[LimitSpec]) -> String {
    s.push_str(&limits_line(limits));
    s.push_str(
        "\n# The true chain: joint i's origin in link i-1 (xyz mm, rpy rad, as in a URDF) and\n",
    );
    s.push_str("# its axis; the tool is the TCP in link 7. The nominal arm is fitted to it:\n");
    let nominal = RobotSpec::of(&robot.nominal());
    s.push_str(&format!(
        "#   geometry {}, base {}, tool {},\n#   joint_offsets {}, joint_directions {:?}\n",
        list(&nominal.geometry.unwrap_or_default()),
        list(&nominal.base.unwrap_or_default()),
        list(&nominal.tool.unwrap_or_default()),
        list(&nominal.joint_offsets.unwrap_or_default()),
        nominal.joint_directions.unwrap_or_default()
    ));
    s.push_str("[robot.chain]\n");
    let joints = [
        &chain.joint1,
        &chain.joint2,
        &chain.joint3,
        &chain.joint4,
        &chain.joint5,
        &chain.joint6,
        &chain.joint7,
    ];
    for (i, j) in joints.iter().enumerate() {
        if let Some(j) = j {
            s.push_str(&format!(
                "joint{} = {{ xyz = {}, rpy = {}, axis = {} }}\n",
                i + 1,
                list(&j.xyz),
                list(&j.rpy),
                list(&j.axis)
            ));
        }
    }
    if let Some(t) = &chain.tool {
        s.push_str(&format!(
            "tool = {{ xyz = {}, rpy = {} }}\n",
            list(&t.xyz),
            list(&t.rpy)
        ));
    }
    s
}

/// A float as TOML: Rust's shortest round-trip form, with a `.0` on integers.
fn fmt_f64(x: f64) -> String {
    let s = format!("{x:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}
