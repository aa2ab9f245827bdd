//! A real robot above the paper's arm: where the arm stands (base), what it holds (tool),
//! the manufacturer's joint zeros and directions, and joint limits in the user's joint space.
//!
//! # Frames and joints
//!
//! - **base**: the pose of the model's frame 0 in the world, `T_world_0`;
//! - **tool**: the tool centre point (TCP) in frame 7, whose origin is the wrist centre W,
//!   `T_7_tcp`;
//! - **joint conventions**: the user's joint i maps to the model's as
//!   θ_model = direction·θ_user + offset ([`JointMap`]);
//! - **limits**: any finite `[min, max]` per joint in the user's joint space (±170°, ±2π,
//!   [−3.2, 3.2]); a joint without a limit is continuous.
//!
//! Every operation speaks the user's frames: poses are the TCP in the world, joints are the
//! user's. FK is `T_world_tcp = T_world_0 · T_0_7(θ_model) · T_7_tcp`; IK solves the model
//! for the wrist pose `T_0_7 = base⁻¹ · T_world_tcp · tool⁻¹` and maps the joints back.
//! The defaults (identity base and tool, directions +1, offsets 0, continuous joints)
//! reproduce [`crate::fk`], [`crate::ik`] and [`crate::jacobian`] bit for bit.
//!
//! # Why singularity measures stay at W
//!
//! Let J_W be the geometric Jacobian (rows: angular velocity ω, linear velocity of W) in the
//! world frame. The Jacobian at the TCP, r = p_tcp − p_W, is
//!
//! J_tcp = M · J_W,  M = (I, 0; −r̂, I)  (block rows; r̂ the cross-product matrix of r),
//!
//! since v_tcp = v_W + ω × r = v_W − r̂ ω. M is invertible for every r, so J_tcp and J_W have the same
//! rank at every configuration: the singular configurations (the paper's four conditions)
//! do not depend on the reference point. The same holds for the base (J in the world is
//! diag(R, R)·J_0, R orthogonal) and for the joint directions (a column times −1). Moreover
//! det M = 1, so det(J_tcp J_tcpᵀ) = det(J_W J_Wᵀ): ω = √det(JJᵀ) is the same number at the
//! TCP. σ_min is not (M is not orthogonal: it mixes mm and rad by the lever r), so redres
//! keeps its singularity measures — ω, λ, σ_min, the singular φ sets — at W, where they
//! are the paper's and independent of the tool; [`Robot::jacobian_tcp`] is given for
//! velocity control at the TCP.
//!
//! # Representatives within limits
//!
//! The model's IK returns angles wrapped to (−π, π]; a user joint may go around further.
//! [`Robot::ik`] returns, per joint, the 2π-representative within the limits nearest a seed
//! (default 0), or [`Limits::Outside`] naming the first joint with none. Along a path,
//! [`Robot::continue_joints`] takes each joint's representative nearest the previous sample
//! — the one a joint reaches moving at most π — and checks the limits on it.
//!
//! ```
//! use redres::{robot::Robot, Branch, Joints, Pose, Sign};
//! let robot = Robot::paper()
//!     .with_base(Pose::from_xyz_rpy([100.0, 0.0, 50.0, 0.0, 0.0, 0.3]).unwrap())
//!     .with_tool(Pose::from_xyz_rpy([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]).unwrap())
//!     .with_joint_offsets([0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.1]).unwrap()
//!     .with_joint_directions([Sign::Pos, Sign::Neg, Sign::Pos, Sign::Pos, Sign::Pos, Sign::Pos, Sign::Pos]);
//! let q = Joints::try_new([0.3, -0.4, 0.9, 0.2, -1.0, 0.8, 0.1]).unwrap();
//! let tcp = robot.fk(&q).tcp;
//! let r = robot.recover(&q).unwrap();
//! let back = robot.ik(&tcp, r.phi, r.branch, None).unwrap();
//! assert!(back.joints.max_angle_diff(&q) < 1e-9);
//! ```

mod calibrated;
mod chain_branch;
mod error;
mod joint_map;
mod kinematics;
mod singular;

pub use error::RobotError;
pub use joint_map::JointMap;

use crate::arm::{Arm, Geometry, JointLimit};
use crate::fk::frames;
use crate::ik::{Branch, IkProblem, Sign};
use crate::jacobian::{self, Dexterity, Jacobian};
use crate::joints::{continue_from, representative_near, Joints};
use crate::pose::Pose;
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::Serialize;

/// A rigid transform (rotation matrix, translation in mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rigid {
    pub(crate) r: Matrix3<f64>,
    pub(crate) p: Vector3<f64>,
}

impl Rigid {
    pub(crate) const IDENTITY: Rigid = Rigid {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };
    pub(crate) fn of(pose: &Pose) -> Rigid {
        Rigid {
            r: *pose.rotation(),
            p: *pose.position(),
        }
    }
    pub(crate) fn then(&self, o: &Rigid) -> Rigid {
        Rigid {
            r: self.r * o.r,
            p: self.r * o.p + self.p,
        }
    }
    pub(crate) fn inverse(&self) -> Rigid {
        let rt = self.r.transpose();
        Rigid {
            r: rt,
            p: -(rt * self.p),
        }
    }
    pub(crate) fn to_pose(self) -> Pose {
        Pose::new_unchecked(Rotation3::from_matrix_unchecked(self.r), self.p)
    }
}

pub use crate::chain::rpy_of;

/// `[x, y, z, roll, pitch, yaw]` of a pose with [`rpy_of`] (accurate at pitch = ±π/2).
#[must_use]
pub fn xyz_rpy_of(pose: &Pose) -> [f64; 6] {
    let p = pose.position();
    let [r, pi, y] = rpy_of(pose.rotation());
    [p.x, p.y, p.z, r, pi, y]
}

/// Whether a pose is the identity transform exactly.
fn is_identity(p: &Pose) -> bool {
    *p.rotation() == Matrix3::identity() && *p.position() == Vector3::zeros()
}

/// Whether a joint vector's angles are within the limits, or the first joint that is not.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Limits {
    /// Every joint is within its limits.
    Within,
    /// No 2π-representative of this joint (1-based) lies within its limits; its angle is
    /// then the representative nearest the seed.
    Outside {
        /// 1-based joint number.
        joint: usize,
    },
}

/// The TCP and the wrist, in the world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotFk {
    /// The tool centre point in the world.
    pub tcp: Pose,
    /// Frame 7 (at the wrist centre W) in the world.
    pub wrist: Pose,
}

/// One IK solution of a [`Robot`], in the user's joint space.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotIkSolution {
    /// The user's joints: per joint the 2π-representative within the limits nearest the
    /// seed (default 0); for a joint without one, the representative nearest the seed.
    pub joints: Joints,
    /// Whether every joint fits its limits, or the first that does not.
    pub limits: Limits,
    /// Axes 5 and 7 aligned (see [`crate::ik::IkSolution::wrist_aligned`]).
    pub wrist_aligned: bool,
}

impl RobotIkSolution {
    /// Whether every joint is within its limits.
    #[must_use]
    pub fn within_limits(&self) -> bool {
        self.limits == Limits::Within
    }
}

/// What a user joint vector means in redres's parametrisation, in user frames.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotRecovered {
    /// The TCP in the world.
    pub tcp: Pose,
    /// The redundancy angle φ ∈ (−π, π] (of the model, at W).
    pub phi: f64,
    /// The branch (GK1, GK2, GK3) of the model.
    pub branch: Branch,
}

/// The robot: the paper's arm (the model) with base, tool, joint conventions and limits.
///
/// Immutable and `Send + Sync`; build it with [`Robot::new`] and the `with_*` methods (the
/// `config` layer reads one from a `[robot]` table).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Robot {
    arm: Arm,
    base: Pose,
    tool: Pose,
    base_identity: bool,
    tool_identity: bool,
    /// base⁻¹ and tool⁻¹, kept for IK.
    #[serde(skip)]
    base_inv: Rigid,
    #[serde(skip)]
    tool_inv: Rigid,
    joints: [JointMap; 7],
    limits: [Option<JointLimit>; 7],
    /// The true chain, when it is not the nominal arm itself ([`Robot::from_chain`]).
    #[serde(
        skip_serializing_if = "Option::is_none",
        serialize_with = "serialize_chain"
    )]
    chain: Option<std::sync::Arc<crate::chain::Chain>>,
}

fn serialize_chain<S: serde::Serializer>(
    c: &Option<std::sync::Arc<crate::chain::Chain>>,
    s: S,
) -> Result<S::Ok, S::Error> {
    c.as_deref().serialize(s)
}

impl Default for Robot {
    fn default() -> Self {
        Self::paper()
    }
}

impl Robot {
    /// The paper's arm as a robot: identity base and tool, the paper's joint conventions,
    /// continuous joints.
    #[must_use]
    pub fn paper() -> Self {
        Self::new(Geometry::PAPER)
    }

    /// A robot with this geometry and the defaults (identity base and tool, directions +1,
    /// offsets 0, continuous joints).
    #[must_use]
    pub fn new(geometry: Geometry) -> Self {
        Robot {
            arm: Arm::new(geometry),
            base: Pose::new_unchecked(Rotation3::identity(), Vector3::zeros()),
            tool: Pose::new_unchecked(Rotation3::identity(), Vector3::zeros()),
            base_identity: true,
            tool_identity: true,
            base_inv: Rigid::IDENTITY,
            tool_inv: Rigid::IDENTITY,
            joints: [JointMap::IDENTITY; 7],
            limits: [None; 7],
            chain: None,
        }
    }

    /// The robot of an [`Arm`]: its geometry, and its limits as the user's (a free joint,
    /// [`JointLimit::is_free`], becomes continuous); identity base, tool and conventions.
    #[must_use]
    pub fn from_arm(arm: &Arm) -> Self {
        let limits = std::array::from_fn(|j| {
            let l = arm.limits()[j];
            (!l.is_free()).then_some(l)
        });
        Self::new(*arm.geometry()).with_limits(limits)
    }

    /// The same robot on a model arm of this geometry (frames, conventions, limits kept).
    ///
    /// These `with_*` setters define the ideal robot: on a robot with a true chain
    /// ([`Robot::from_chain`]) they drop the chain (the robot becomes ideal).
    #[must_use]
    pub fn with_geometry(mut self, geometry: Geometry) -> Self {
        self.chain = None;
        self.arm = Arm::new(geometry);
        self
    }

    /// The same robot with frame 0 at `base` in the world.
    ///
    /// These `with_*` setters define the ideal robot: on a robot with a true chain
    /// ([`Robot::from_chain`]) they drop the chain (the robot becomes ideal).
    #[must_use]
    pub fn with_base(mut self, base: Pose) -> Self {
        self.chain = None;
        self.base_identity = is_identity(&base);
        self.base_inv = Rigid::of(&base).inverse();
        self.base = base;
        self
    }

    /// The same robot with the TCP at `tool` in frame 7.
    ///
    /// These `with_*` setters define the ideal robot: on a robot with a true chain
    /// ([`Robot::from_chain`]) they drop the chain (the robot becomes ideal).
    #[must_use]
    pub fn with_tool(mut self, tool: Pose) -> Self {
        self.chain = None;
        self.tool_identity = is_identity(&tool);
        self.tool_inv = Rigid::of(&tool).inverse();
        self.tool = tool;
        self
    }

    /// The same robot with these joint offsets (rad, finite; any size).
    ///
    /// This setter defines the ideal robot: on a robot with a true chain
    /// ([`Robot::from_chain`]) it drops the chain (the robot becomes ideal).
    pub fn with_joint_offsets(mut self, offsets: [f64; 7]) -> Result<Self, RobotError> {
        self.chain = None;
        if let Some(index) = offsets.iter().position(|x| !x.is_finite()) {
            return Err(RobotError::Kinematics(
                crate::error::kinematics::KinematicsError::NonFinite {
                    what: "joint_offsets",
                    index,
                    value: offsets[index],
                },
            ));
        }
        for (m, o) in self.joints.iter_mut().zip(offsets) {
            m.offset = o;
        }
        Ok(self)
    }

    /// The same robot with these joint directions.
    ///
    /// These `with_*` setters define the ideal robot: on a robot with a true chain
    /// ([`Robot::from_chain`]) they drop the chain (the robot becomes ideal).
    #[must_use]
    pub fn with_joint_directions(mut self, directions: [Sign; 7]) -> Self {
        self.chain = None;
        for (m, d) in self.joints.iter_mut().zip(directions) {
            m.direction = d;
        }
        self
    }

    /// The same robot with these limits in the user's joint space (`None`: continuous).
    /// Build wide limits with [`JointLimit::new_any`].
    #[must_use]
    pub fn with_limits(mut self, limits: [Option<JointLimit>; 7]) -> Self {
        self.limits = limits;
        self
    }

    /// The model: the paper's arm with this geometry and no joint limits (limits are the
    /// robot's, in the user's joint space: see [`Self::model_arm`]).
    #[must_use]
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The model with the user's limits mapped to model angles
    /// ([min, max] → direction·[min, max] + offset, checked modulo 2π by
    /// [`Arm::within_limits`]; continuous joints free). For the resolver's candidate
    /// exclusion on wrapped model angles.
    #[must_use]
    pub fn model_arm(&self) -> Arm {
        let lim: [JointLimit; 7] = std::array::from_fn(|j| match self.limits[j] {
            None => JointLimit::FREE,
            Some(l) => {
                let (a, b) = (
                    self.joints[j].to_model(l.min()),
                    self.joints[j].to_model(l.max()),
                );
                JointLimit::new_any(j + 1, a.min(b), a.max(b)).unwrap_or(JointLimit::FREE)
            }
        });
        self.arm.clone().with_limits(lim)
    }

    /// Frame 0 in the world.
    #[must_use]
    pub fn base(&self) -> &Pose {
        &self.base
    }

    /// The TCP in frame 7.
    #[must_use]
    pub fn tool(&self) -> &Pose {
        &self.tool
    }

    /// The joint conventions θ_model = direction·θ_user + offset.
    #[must_use]
    pub fn joint_maps(&self) -> &[JointMap; 7] {
        &self.joints
    }

    /// The limits in the user's joint space (`None`: continuous).
    #[must_use]
    pub fn limits(&self) -> &[Option<JointLimit>; 7] {
        &self.limits
    }

    /// The first joint (1-based) whose angle, as given, lies outside its limits.
    #[must_use]
    pub fn limit_violation(&self, q: &Joints) -> Option<usize> {
        (0..7)
            .find(|&j| {
                self.limits[j]
                    .is_some_and(|l| !(q.as_vector()[j] >= l.min() && q.as_vector()[j] <= l.max()))
            })
            .map(|j| j + 1)
    }

    /// The model's joints for the user's: θ_model = direction·θ_user + offset.
    #[must_use]
    pub fn to_model(&self, q: &Joints) -> Joints {
        Joints::new_unchecked(std::array::from_fn(|j| {
            self.joints[j].to_model(q.as_vector()[j])
        }))
    }

    /// The user's joints for the model's: θ_user = direction·(θ_model − offset).
    #[must_use]
    pub fn to_user(&self, theta: &Joints) -> Joints {
        Joints::new_unchecked(std::array::from_fn(|j| {
            self.joints[j].to_user(theta.as_vector()[j])
        }))
    }

    /// Whether the base and the tool are both the identity (the TCP is the model's W in
    /// frame 0).
    #[must_use]
    pub fn frames_are_identity(&self) -> bool {
        self.base_identity && self.tool_identity
    }

    /// The wrist pose and twist (frame 7 in frame 0) for a TCP pose and twist in the world
    /// (angular velocity ω, linear velocity v_tcp, both in the world): pose
    /// base⁻¹·T·tool⁻¹, ω_W = ω, v_W = v_tcp − ω × (p_tcp − p_W), both rotated into
    /// frame 0. Returns (pose, ω_W, v_W).
    #[must_use]
    pub fn wrist_twist(
        &self,
        tcp: &Pose,
        angular_velocity: [f64; 3],
        linear_velocity: [f64; 3],
    ) -> (Pose, [f64; 3], [f64; 3]) {
        let pose = self.wrist_pose(tcp);
        let w = Vector3::from(angular_velocity);
        let wrist_world = Rigid::of(&self.base).then(&Rigid::of(&pose));
        let r = tcp.position() - wrist_world.p;
        let vw = Vector3::from(linear_velocity) - w.cross(&r);
        let rbt = self.base.rotation().transpose();
        let (w0, v0) = (rbt * w, rbt * vw);
        (pose, [w0.x, w0.y, w0.z], [v0.x, v0.y, v0.z])
    }

    /// The wrist pose in frame 0 for a TCP pose in the world: base⁻¹ · T · tool⁻¹.
    #[must_use]
    pub fn wrist_pose(&self, tcp: &Pose) -> Pose {
        if self.base_identity && self.tool_identity {
            return *tcp;
        }
        let mut t = Rigid::of(tcp);
        if !self.tool_identity {
            t = t.then(&self.tool_inv);
        }
        if !self.base_identity {
            t = self.base_inv.then(&t);
        }
        t.to_pose()
    }

    /// The TCP in the world for a frame-7 pose in frame 0: base · T · tool.
    #[must_use]
    pub fn tcp_pose(&self, wrist_in_frame0: &Pose) -> Pose {
        self.tcp_and_wrist(wrist_in_frame0).0
    }

    fn tcp_and_wrist(&self, w0: &Pose) -> (Pose, Pose) {
        if self.base_identity && self.tool_identity {
            return (*w0, *w0);
        }
        let mut w = Rigid::of(w0);
        if !self.base_identity {
            w = Rigid::of(&self.base).then(&w);
        }
        let tcp = if self.tool_identity {
            w
        } else {
            w.then(&Rigid::of(&self.tool))
        };
        (tcp.to_pose(), w.to_pose())
    }
}
