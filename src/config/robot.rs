//! The `[robot]` table: a robot as plain numbers ([`RobotSpec`]), checked into a
//! [`Robot`] with every error under its `robot.*` key ([`RobotSpec::to_robot`]), and
//! written back from a robot ([`RobotSpec::of`]).

use crate::arm::Geometry;
use crate::error::{Error, Result};
use crate::ik::Sign;
use crate::joints::JointLimit;
use crate::pose::Pose;
use crate::robot::{xyz_rpy_of, Robot};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub use super::robot_chain::{
    CalibrationSpec, ChainJointSpec, ChainSpec, ChainToolSpec, CorrectionSpec,
};

/// A limit as plain data: `[min, max]` (rad) or the word `"continuous"`.
///
/// ```
/// use redres::config::LimitSpec;
/// #[derive(serde::Deserialize)]
/// struct T { l: Vec<LimitSpec> }
/// let ok: T = toml::from_str(r#"l = [[-3.2, 3.2], "continuous"]"#).unwrap();
/// assert_eq!(ok.l[0], LimitSpec::Range([-3.2, 3.2]));
/// let e = toml::from_str::<T>(r#"l = [[1.0]]"#).err().unwrap().to_string();
/// assert!(e.contains("[min, max]"), "{e}");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged, try_from = "RawLimit")]
pub enum LimitSpec {
    /// `[min, max]`, rad, in the user's joint space.
    Range([f64; 2]),
    /// `"continuous"`: no limit.
    Continuous(Continuous),
}

/// What a limit entry may be before it is checked.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawLimit {
    Numbers(Vec<f64>),
    Word(String),
}

impl TryFrom<RawLimit> for LimitSpec {
    type Error = String;
    fn try_from(r: RawLimit) -> std::result::Result<Self, String> {
        match r {
            RawLimit::Numbers(v) => match v.as_slice() {
                [a, b] => Ok(LimitSpec::Range([*a, *b])),
                _ => Err(format!(
                    "a limit is [min, max] or \"continuous\", got {} numbers",
                    v.len()
                )),
            },
            RawLimit::Word(w) if w == "continuous" => {
                Ok(LimitSpec::Continuous(Continuous::Continuous))
            }
            RawLimit::Word(w) => Err(format!(
                "a limit is [min, max] or \"continuous\", got \"{w}\""
            )),
        }
    }
}

/// The word `"continuous"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Continuous {
    /// `"continuous"`.
    #[serde(rename = "continuous")]
    Continuous,
}

/// A robot as plain numbers (what a `[robot]` table holds); [`RobotSpec::to_robot`]
/// checks it and names the key at fault. Every field is optional and defaults to the
/// paper's arm.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// d1..d4, mm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub geometry: Option<Vec<f64>>,
    /// Frame 0 in the world: `[x, y, z, roll, pitch, yaw]`, mm and rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base: Option<Vec<f64>>,
    /// The TCP in frame 7: `[x, y, z, roll, pitch, yaw]`, mm and rad.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tool: Option<Vec<f64>>,
    /// Seven offsets, rad: θ_model = direction·θ_user + offset.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_offsets: Option<Vec<f64>>,
    /// Seven directions, each 1 or −1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_directions: Option<Vec<i64>>,
    /// Seven limits in the user's joint space, each `[min, max]` or `"continuous"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limits: Option<Vec<LimitSpec>>,
    /// `[robot.chain]`: the true chain ([`ChainSpec`]); the nominal arm is fitted to it,
    /// so `geometry`, `base`, `tool`, `joint_offsets` and `joint_directions` are refused
    /// beside it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainSpec>,
    /// `[robot.calibration]`: per-joint origin corrections ([`CalibrationSpec`]) applied to
    /// the robot's true chain (the ideal chain of the other fields, or `[robot.chain]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibration: Option<CalibrationSpec>,
    /// A URDF file holding the robot, relative to the config file's directory (to the
    /// working directory when the text has no file): read when the config loads, imported
    /// as `redres import-urdf` does (ideal or near-ideal, [`crate::urdf_import`]). Like
    /// `[robot.chain]`, it refuses `geometry`, `base`, `tool`, `joint_offsets` and
    /// `joint_directions` beside it; `limits` replace the URDF's, `[robot.calibration]`
    /// applies on top.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
    /// With `urdf`: the chain's first link (default: the URDF's root).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// With `urdf`: the chain's last link (default: the URDF's single leaf).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// The radii of the link capsules O-S, S-A, A-E, E-W, W-TCP, mm (default 2 each,
    /// [`crate::collision::LinkRadii::DEFAULT`]; with `urdf`, the URDF's `<collision>`
    /// radii, [`crate::urdf_import::CollisionImport`]); read by the collision check only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_radii: Option<Vec<f64>>,
}

/// An error under `key` (its line is added by the caller that has the text).
fn at(key: String, reason: impl Into<String>) -> Error {
    Error::Config {
        file: None,
        line: None,
        key,
        reason: reason.into(),
    }
}

/// `robot.<field>[i] is not finite` for the first non-finite number of `v`.
fn finite(field: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => {
            let key = format!("robot.{field}[{index}]");
            Err(at(
                key.clone(),
                format!("{key} is not finite ({})", v[index]),
            ))
        }
        None => Ok(()),
    }
}

/// Exactly `N` entries of `field`.
fn count<T: Copy, const N: usize>(field: &str, v: &[T]) -> Result<[T; N]> {
    <[T; N]>::try_from(v).map_err(|_| {
        at(
            format!("robot.{field}"),
            format!("expected {N} entries, got {}", v.len()),
        )
    })
}

/// A pose `[x, y, z, roll, pitch, yaw]` of `field`.
fn six(field: &str, v: &[f64]) -> Result<Pose> {
    let a = count::<f64, 6>(field, v)?;
    finite(field, v)?;
    Pose::from_xyz_rpy(a).map_err(|e| at("robot".into(), e.to_string()))
}

impl RobotSpec {
    /// The robot, every field checked; an error names its `robot.*` key.
    ///
    /// ```
    /// use redres::config::RobotSpec;
    /// use redres::robot::Robot;
    /// let mut spec = RobotSpec::default();
    /// spec.joint_directions = Some(vec![1, 1, -1, 1, 1, 1, 0]);
    /// let e = spec.to_robot().unwrap_err().to_string();
    /// assert!(e.contains("robot.joint_directions[6]: 0 is not a direction (1 or -1)"), "{e}");
    /// assert_eq!(RobotSpec::default().to_robot().unwrap(), Robot::paper());
    /// ```
    pub fn to_robot(&self) -> Result<Robot> {
        self.to_robot_in(None)
    }

    /// [`Self::to_robot`] with a `urdf` file read relative to `dir` (the config file's
    /// directory; `None`: the working directory).
    pub fn to_robot_in(&self, dir: Option<&Path>) -> Result<Robot> {
        for (field, given) in [
            ("base_link", self.base_link.is_some()),
            ("tip_link", self.tip_link.is_some()),
        ] {
            if given && self.urdf.is_none() {
                return Err(at(
                    format!("robot.{field}"),
                    "read only with `urdf = \"file.urdf\"`",
                ));
            }
        }
        let mut robot = match (&self.chain, &self.urdf) {
            (None, None) => self.nominal_robot()?,
            (Some(_), Some(_)) => {
                return Err(at(
                    "robot.urdf".into(),
                    "not allowed beside [robot.chain]: give the robot once",
                ))
            }
            (Some(chain), None) => {
                self.refuse_fitted("[robot.chain]")?;
                Robot::from_chain(chain.to_chain()?)
                    .map_err(|e| at("robot.chain".into(), e.to_string()))?
            }
            (None, Some(file)) => {
                self.refuse_fitted("`urdf`")?;
                let path = dir.map_or_else(|| PathBuf::from(file), |d| d.join(file));
                crate::urdf_import::import_urdf_file(
                    &path,
                    self.base_link.as_deref(),
                    self.tip_link.as_deref(),
                )
                .map_err(|e| at("robot.urdf".into(), format!("{}: {e}", path.display())))?
                .robot
            }
        };
        if let Some(l) = &self.limits {
            let l = count::<LimitSpec, 7>("limits", l)?;
            let mut lim = [None; 7];
            for (j, (spec, slot)) in l.iter().zip(lim.iter_mut()).enumerate() {
                if let LimitSpec::Range([lo, hi]) = spec {
                    *slot = Some(
                        JointLimit::new_any(j + 1, *lo, *hi)
                            .map_err(|e| at(format!("robot.limits[{j}]"), e.to_string()))?,
                    );
                }
            }
            robot = robot.with_limits(lim);
        }
        if let Some(c) = &self.calibration {
            robot = c.apply(&robot)?;
        }
        Ok(robot)
    }

    /// Beside a chain (`[robot.chain]` or `urdf`), the fields of the fitted nominal arm
    /// are refused.
    fn refuse_fitted(&self, beside: &str) -> Result<()> {
        let fitted = [
            ("geometry", self.geometry.is_some()),
            ("base", self.base.is_some()),
            ("tool", self.tool.is_some()),
            ("joint_offsets", self.joint_offsets.is_some()),
            ("joint_directions", self.joint_directions.is_some()),
        ];
        match fitted.iter().find(|(_, given)| *given) {
            Some((field, _)) => Err(at(
                format!("robot.{field}"),
                format!("not allowed beside {beside}: the nominal arm is fitted to the chain"),
            )),
            None => Ok(()),
        }
    }

    /// The ideal robot of the fields beside `chain` and `calibration` (limits not applied).
    fn nominal_robot(&self) -> Result<Robot> {
        let geometry = match &self.geometry {
            None => Geometry::PAPER,
            Some(g) => {
                finite("geometry", g)?;
                let [d1, d2, d3, d4] = count::<f64, 4>("geometry", g)?;
                Geometry::new(d1, d2, d3, d4)
                    .map_err(|e| at("robot.geometry".into(), e.to_string()))?
            }
        };
        let mut robot = Robot::new(geometry);
        if let Some(b) = &self.base {
            robot = robot.with_base(six("base", b)?);
        }
        if let Some(t) = &self.tool {
            robot = robot.with_tool(six("tool", t)?);
        }
        if let Some(o) = &self.joint_offsets {
            let offsets = count::<f64, 7>("joint_offsets", o)?;
            finite("joint_offsets", o)?;
            robot = robot
                .with_joint_offsets(offsets)
                .map_err(|e| at("robot".into(), e.to_string()))?;
        }
        if let Some(d) = &self.joint_directions {
            let d = count::<i64, 7>("joint_directions", d)?;
            let mut dirs = [Sign::Pos; 7];
            for (index, (&value, slot)) in d.iter().zip(dirs.iter_mut()).enumerate() {
                *slot = Sign::from_i64(value).ok_or_else(|| {
                    at(
                        format!("robot.joint_directions[{index}]"),
                        format!("{value} is not a direction (1 or -1)"),
                    )
                })?;
            }
            robot = robot.with_joint_directions(dirs);
        }
        Ok(robot)
    }

    /// A robot as plain numbers (every field written; rpy by
    /// [`crate::robot::rpy_of`]; a robot with a true chain as its `chain` and `limits`). `RobotSpec::of(&r).to_robot()` gives `r` back (base and
    /// tool to round-off of the rpy conversion).
    #[must_use]
    pub fn of(robot: &Robot) -> RobotSpec {
        let limits = Some(
            robot
                .limits()
                .iter()
                .map(|l| match l {
                    Some(l) => LimitSpec::Range([l.min(), l.max()]),
                    None => LimitSpec::Continuous(Continuous::Continuous),
                })
                .collect(),
        );
        if let Some(chain) = robot.chain() {
            return RobotSpec {
                limits,
                chain: Some(ChainSpec::of(chain)),
                ..RobotSpec::default()
            };
        }
        RobotSpec {
            geometry: Some(robot.arm().geometry().as_array().to_vec()),
            base: Some(xyz_rpy_of(robot.base()).to_vec()),
            tool: Some(xyz_rpy_of(robot.tool()).to_vec()),
            joint_offsets: Some(robot.joint_maps().iter().map(|m| m.offset()).collect()),
            joint_directions: Some(
                robot
                    .joint_maps()
                    .iter()
                    .map(|m| i64::from(m.direction().as_i8()))
                    .collect(),
            ),
            limits,
            chain: None,
            calibration: None,
            urdf: None,
            base_link: None,
            tip_link: None,
            link_radii: None,
        }
    }
}
