//! The imported robot written as a TOML `[robot]` table.

use crate::config::{LimitSpec, RobotSpec};
use crate::robot::Robot;

/// The robot as a TOML `[robot]` table (geometry, base, tool, joint_offsets,
/// joint_directions, limits), every number written so that it reads back exactly; what
/// `redres import-urdf` prints. Base and tool rpy by [`crate::robot::rpy_of`].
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
    let list = |v: &[f64]| {
        let items: Vec<String> = v.iter().map(|x| fmt_f64(*x)).collect();
        format!("[{}]", items.join(", "))
    };
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str("[robot]\n");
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
    let l: Vec<String> = spec
        .limits
        .unwrap_or_default()
        .iter()
        .map(|l| match l {
            LimitSpec::Range([a, b]) => format!("[{}, {}]", fmt_f64(*a), fmt_f64(*b)),
            LimitSpec::Continuous(_) => "\"continuous\"".into(),
        })
        .collect();
    s.push_str(&format!(
        "limits = [{}]  # rad, user's joint space\n",
        l.join(", ")
    ));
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
