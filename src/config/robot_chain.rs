//! The `[robot.chain]` and `[robot.calibration]` tables: a robot's true chain as plain
//! numbers ([`ChainSpec`]) and per-joint origin corrections on top of a robot
//! ([`CalibrationSpec`]). Both are checked against the near-ideal bound of
//! [`crate::urdf_import`] ([`crate::urdf_import::NEAR_ANGLE`],
//! [`crate::urdf_import::NEAR_DISTANCE`]); every error names its `robot.chain.*` or
//! `robot.calibration.*` key.

use crate::chain::{Chain, ChainJoint, Transform};
use crate::error::{Error, Result};
use crate::robot::Robot;
use crate::urdf_import::{chain_deviations, deviation_lines, within_bound};
use serde::{Deserialize, Serialize};

/// One joint of `[robot.chain]`: its origin in the previous link's frame (`xyz` in mm,
/// `rpy` in rad: Trans(xyz)·Rz(yaw)·Ry(pitch)·Rx(roll), as in a URDF) and its `axis` in its
/// own frame (normalised when read).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainJointSpec {
    /// Origin translation, mm.
    pub xyz: Vec<f64>,
    /// Origin roll, pitch, yaw, rad.
    pub rpy: Vec<f64>,
    /// The joint axis in the joint's frame.
    pub axis: Vec<f64>,
}

/// The tool of `[robot.chain]`: the TCP in link 7's frame (mm, rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainToolSpec {
    /// Translation, mm.
    pub xyz: Vec<f64>,
    /// Roll, pitch, yaw, rad.
    pub rpy: Vec<f64>,
}

/// `[robot.chain]`: the seven joints `joint1` … `joint7` (all required) and the `tool`
/// (identity when absent). The world is the chain's base link; the joint angles are the
/// user's. The nominal arm is fitted to it ([`Robot::from_chain`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct ChainSpec {
    pub joint1: Option<ChainJointSpec>,
    pub joint2: Option<ChainJointSpec>,
    pub joint3: Option<ChainJointSpec>,
    pub joint4: Option<ChainJointSpec>,
    pub joint5: Option<ChainJointSpec>,
    pub joint6: Option<ChainJointSpec>,
    pub joint7: Option<ChainJointSpec>,
    /// The TCP in link 7's frame.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tool: Option<ChainToolSpec>,
}

/// One joint's correction in `[robot.calibration]`: `dx, dy, dz` (mm) and `droll, dpitch,
/// dyaw` (rad), each 0 when absent, applied to the joint's origin in its own frame
/// ([`Chain::with_corrections`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct CorrectionSpec {
    pub dx: Option<f64>,
    pub dy: Option<f64>,
    pub dz: Option<f64>,
    pub droll: Option<f64>,
    pub dpitch: Option<f64>,
    pub dyaw: Option<f64>,
}

/// `[robot.calibration]`: corrections of `joint1` … `joint7` (each optional: no
/// correction).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(missing_docs)]
pub struct CalibrationSpec {
    pub joint1: Option<CorrectionSpec>,
    pub joint2: Option<CorrectionSpec>,
    pub joint3: Option<CorrectionSpec>,
    pub joint4: Option<CorrectionSpec>,
    pub joint5: Option<CorrectionSpec>,
    pub joint6: Option<CorrectionSpec>,
    pub joint7: Option<CorrectionSpec>,
}

fn at(key: String, reason: impl Into<String>) -> Error {
    Error::Config {
        file: None,
        line: None,
        key,
        reason: reason.into(),
    }
}

/// Three finite numbers under `key`.
fn three(key: &str, v: &[f64]) -> Result<[f64; 3]> {
    let a = <[f64; 3]>::try_from(v)
        .map_err(|_| at(key.into(), format!("expected 3 entries, got {}", v.len())))?;
    if let Some(i) = a.iter().position(|x| !x.is_finite()) {
        let k = format!("{key}[{i}]");
        return Err(at(k.clone(), format!("{k} is not finite ({})", a[i])));
    }
    Ok(a)
}

/// The chain is near-ideal, else an error under `key` listing the deviations.
fn near_ideal(key: &str, chain: &Chain) -> Result<()> {
    let d = chain_deviations(chain);
    if within_bound(&d) {
        return Ok(());
    }
    Err(at(
        key.into(),
        format!(
            "the chain is not near-ideal (every axis pair within {} rad and {} mm of its ideal relation); deviations:\n{}",
            crate::urdf_import::NEAR_ANGLE,
            crate::urdf_import::NEAR_DISTANCE,
            deviation_lines(&d)
        ),
    ))
}

impl ChainSpec {
    fn joints(&self) -> [&Option<ChainJointSpec>; 7] {
        [
            &self.joint1,
            &self.joint2,
            &self.joint3,
            &self.joint4,
            &self.joint5,
            &self.joint6,
            &self.joint7,
        ]
    }

    /// The chain, every entry checked (keys `robot.chain.jointN.xyz[i]` …), and checked
    /// near-ideal.
    pub fn to_chain(&self) -> Result<Chain> {
        let mut joints = Vec::with_capacity(7);
        for (i, j) in self.joints().iter().enumerate() {
            let key = format!("robot.chain.joint{}", i + 1);
            let j = j
                .as_ref()
                .ok_or_else(|| at(key.clone(), "missing: [robot.chain] needs joint1 … joint7"))?;
            let xyz = three(&format!("{key}.xyz"), &j.xyz)?;
            let rpy = three(&format!("{key}.rpy"), &j.rpy)?;
            let axis = three(&format!("{key}.axis"), &j.axis)?;
            joints.push(
                ChainJoint::new(i, xyz, rpy, axis)
                    .map_err(|e| at(format!("{key}.axis"), e.to_string()))?,
            );
        }
        let tool = match &self.tool {
            None => Transform::IDENTITY,
            Some(t) => Transform::from_xyz_rpy(
                three("robot.chain.tool.xyz", &t.xyz)?,
                three("robot.chain.tool.rpy", &t.rpy)?,
            ),
        };
        let joints: [ChainJoint; 7] = std::array::from_fn(|i| joints[i]);
        let chain =
            Chain::new(joints, tool).map_err(|e| at("robot.chain".into(), e.to_string()))?;
        near_ideal("robot.chain", &chain)?;
        Ok(chain)
    }

    /// The chain as plain numbers (rpy by [`crate::chain::rpy_of`]).
    #[must_use]
    pub fn of(chain: &Chain) -> ChainSpec {
        let j = |i: usize| {
            let joint = &chain.joints()[i];
            let (xyz, rpy) = joint.origin().xyz_rpy();
            Some(ChainJointSpec {
                xyz: xyz.to_vec(),
                rpy: rpy.to_vec(),
                axis: joint.axis().to_vec(),
            })
        };
        let (xyz, rpy) = chain.tool().xyz_rpy();
        ChainSpec {
            joint1: j(0),
            joint2: j(1),
            joint3: j(2),
            joint4: j(3),
            joint5: j(4),
            joint6: j(5),
            joint7: j(6),
            tool: Some(ChainToolSpec {
                xyz: xyz.to_vec(),
                rpy: rpy.to_vec(),
            }),
        }
    }
}

impl CalibrationSpec {
    /// The corrections `[dx, dy, dz, droll, dpitch, dyaw]` of each joint, each checked
    /// finite (key `robot.calibration.jointN.<name>`).
    pub fn corrections(&self) -> Result<[[f64; 6]; 7]> {
        let joints = [
            &self.joint1,
            &self.joint2,
            &self.joint3,
            &self.joint4,
            &self.joint5,
            &self.joint6,
            &self.joint7,
        ];
        let mut out = [[0.0; 6]; 7];
        for (i, (c, slot)) in joints.iter().zip(out.iter_mut()).enumerate() {
            let Some(c) = c else { continue };
            let named = [
                ("dx", c.dx),
                ("dy", c.dy),
                ("dz", c.dz),
                ("droll", c.droll),
                ("dpitch", c.dpitch),
                ("dyaw", c.dyaw),
            ];
            for (k, (name, v)) in named.iter().enumerate() {
                let v = v.unwrap_or(0.0);
                if !v.is_finite() {
                    let key = format!("robot.calibration.joint{}.{name}", i + 1);
                    return Err(at(key.clone(), format!("{key} is not finite ({v})")));
                }
                slot[k] = v;
            }
        }
        Ok(out)
    }

    /// `robot` with the corrections applied ([`Robot::with_corrections`]), the corrected
    /// chain checked near-ideal (else an error under `robot.calibration`).
    pub fn apply(&self, robot: &Robot) -> Result<Robot> {
        let c = self.corrections()?;
        let key = || "robot.calibration".to_string();
        let chain = robot
            .true_chain()
            .and_then(|t| t.with_corrections(&c).map_err(Into::into))
            .map_err(|e| at(key(), e.to_string()))?;
        near_ideal("robot.calibration", &chain)?;
        robot
            .with_corrections(&c)
            .map_err(|e| at(key(), e.to_string()))
    }
}
