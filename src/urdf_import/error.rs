//! Why a URDF was not imported: [`UrdfImportError`], and [`Defect`] for the topology.

use crate::robot::RobotError;
use std::fmt;
use thiserror::Error as ThisError;

/// How a pair of axes breaks the topology.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defect {
    /// The axes should be perpendicular (amount: |angle − π/2|, rad).
    NotPerpendicular,
    /// The axes should be parallel (amount: angle, rad).
    NotParallel,
    /// The axes should intersect (amount: their distance, mm).
    DoNotIntersect,
    /// Parallel axes that should be apart coincide (amount: their distance, mm).
    Coincide,
    /// Parallel axes with an offset along them (amount: mm).
    OffsetAlongAxes,
    /// Three axes that should meet at one point do not (amount: distance, mm).
    NotConcurrent,
}

impl Defect {
    fn describe(self, amount: f64) -> String {
        match self {
            Defect::NotPerpendicular => format!("are not perpendicular: {amount:.3e} rad"),
            Defect::NotParallel => format!("are not parallel: {amount:.3e} rad"),
            Defect::DoNotIntersect => format!("do not intersect: {amount:.3e} mm apart"),
            Defect::Coincide => format!("coincide ({amount:.3e} mm apart)"),
            Defect::OffsetAlongAxes => format!(
                "have an offset along them: axis 5 meets axis 4 {amount:.3e} mm off the plane through S perpendicular to axes 2-4"
            ),
            Defect::NotConcurrent => {
                format!("do not meet axis 6 at one point: {amount:.3e} mm apart")
            }
        }
    }
}

/// Why a URDF was not imported.
#[derive(Debug, ThisError)]
#[non_exhaustive]
pub enum UrdfImportError {
    /// The text is not a URDF document urdf-rs can read.
    #[error("URDF: {reason}")]
    Parse {
        /// The parser's message.
        reason: String,
    },
    /// A link named on the command line (or as a joint's parent/child) does not exist.
    #[error("URDF: no link named '{name}'")]
    UnknownLink {
        /// The name.
        name: String,
    },
    /// The default base or tip link is ambiguous.
    #[error("URDF: {what}: {candidates:?} (choose one with --{flag}-link)")]
    Ambiguous {
        /// `"several roots"` or `"several leaves"`.
        what: &'static str,
        /// Their names.
        candidates: Vec<String>,
        /// `"base"` or `"tip"`.
        flag: &'static str,
    },
    /// The tip link is not below the base link.
    #[error("URDF: link '{tip}' is not below link '{base}'")]
    NotAChain {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A joint of a type the arm does not have (prismatic, floating, planar, mimic …).
    #[error(
        "URDF: joint '{joint}' is {kind}: only revolute, continuous and fixed joints are supported"
    )]
    JointType {
        /// Joint name.
        joint: String,
        /// What it is.
        kind: String,
    },
    /// Not seven moving joints between base and tip.
    #[error("URDF: {got} revolute/continuous joints between '{base}' and '{tip}', this arm has 7")]
    JointCount {
        /// How many.
        got: usize,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A joint's numbers are unusable (non-finite, zero axis, bad limits).
    #[error("URDF: joint '{joint}': {reason}")]
    BadJoint {
        /// Joint name.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// The chain is neither ideal nor near-ideal: the pair of axes farthest beyond the
    /// near-ideal bound ([`super::NEAR_ANGLE`], [`super::NEAR_DISTANCE`]).
    #[error("axes {first} and {second} are {angle:.3e} rad and {distance:.3e} mm from {relation}, beyond the near-ideal bound ({} rad, {} mm)", super::NEAR_ANGLE, super::NEAR_DISTANCE)]
    NotNearIdeal {
        /// First axis (1-based).
        first: usize,
        /// Second axis (1-based).
        second: usize,
        /// The ideal relation of the pair.
        relation: &'static str,
        /// Angle from it, rad.
        angle: f64,
        /// Distance from it, mm.
        distance: f64,
    },
    /// The chain does not have this arm's topology.
    #[error("axes {first} and {second} {}", defect.describe(*amount))]
    Topology {
        /// First axis (1-based).
        first: usize,
        /// Second axis (1-based).
        second: usize,
        /// What is wrong.
        defect: Defect,
        /// By how much (rad or mm, see [`Defect`]).
        amount: f64,
    },
    /// The imported robot's FK differs from the URDF's.
    #[error("URDF import self-check failed: FK differs by {position_mm:.3e} mm / {rotation_rad:.3e} rad (tolerance 1e-9 m, 1e-9 rad)")]
    SelfCheck {
        /// Largest TCP position difference, mm.
        position_mm: f64,
        /// Largest TCP orientation difference, rad.
        rotation_rad: f64,
    },
    /// The extracted link lengths d1..d4 are invalid (the `geometry` of the `[robot]`
    /// table it would write).
    #[error("URDF: robot.geometry: {0}")]
    Geometry(crate::error::KinematicsError),
    /// The extracted robot is invalid.
    #[error("URDF: {0}")]
    Robot(#[from] RobotError),
    /// A link's `<collision>` element is invalid (a negative or non-finite size, a mesh
    /// that cannot be parsed).
    #[error("URDF: link '{link}' <collision> {index}: {reason}")]
    Collision {
        /// The URDF link.
        link: String,
        /// The `<collision>` element's index in the link, 0-based.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// The file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        reason: String,
    },
}

impl fmt::Display for Defect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Defect::NotPerpendicular => "not perpendicular",
            Defect::NotParallel => "not parallel",
            Defect::DoNotIntersect => "do not intersect",
            Defect::Coincide => "coincide",
            Defect::OffsetAlongAxes => "offset along parallel axes",
            Defect::NotConcurrent => "not concurrent",
        };
        f.write_str(s)
    }
}
