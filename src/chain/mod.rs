//! The true chain: the seven revolute joints of a real arm as a general serial chain (each
//! joint's origin transform and unit axis, as in a URDF, plus a tool), with its FK and
//! Jacobian, the redundancy angle φ defined on it, the nearest ideal arm of the paper's
//! topology fitted to it ([`fit_nominal`]) and exact IK on it ([`solve`]): the closed form
//! on the nominal arm seeds Newton's method on the six pose equations plus one equation
//! fixing φ (docs/CONVENTIONS.md, "The true chain").
//!
//! # The chain
//!
//! Frames and joints as a URDF has them (lengths in mm):
//!
//! T_world_tcp(q) = O₁·Rot(a₁, q₁) · O₂·Rot(a₂, q₂) ··· O₇·Rot(a₇, q₇) · T_tool,
//!
//! with Oᵢ = Trans(xyz)·Rz(yaw)·Ry(pitch)·Rx(roll) the origin of joint i in the frame of
//! the link before it, aᵢ the unit axis in joint i's own frame and q the user's joint
//! angles (the URDF's). The world is the chain's base link.
//!
//! # Why per-joint origin transforms, not D-H
//!
//! A calibration must be able to move every joint origin by a small amount in any of its
//! six directions, and every small move must be a small change of the parameters.
//! Denavit–Hartenberg parameters fail that near parallel axes (joints 2, 3, 4 here): the
//! common normal of two nearly parallel axes runs far along them, so a tilt of 0.001 rad
//! turns d by metres, and at exactly parallel axes d is undefined (the well-known
//! singularity that Hayati's extra rotation works around). A full origin transform per
//! joint (xyz, rpy) is redundant — six numbers where four would do — but every joint
//! pose is continuous and well conditioned in it, it is what a URDF and an industrial
//! calibration file (dx, dy, dz, droll, dpitch, dyaw per joint) both write, and
//! corrections compose with it as one more transform ([`Chain::with_corrections`]).
//!
//! # The named points on the true chain
//!
//! - **S** (shoulder): the foot on axis 1 of the common perpendicular of axes 1 and 2 at the
//!   zero configuration. Axis 2 turns about axis 1, so S is the same point for every q.
//! - **z₀**: the direction of axis 1 from the foot on it of the world origin towards S (the
//!   axis as given if the two coincide), as the nominal fit takes it.
//! - **A**(q₁, q₂): where axis 3 crosses the plane through S perpendicular to axis 2.
//! - **W** (wrist centre): the foot on axis 7 of the common perpendicular of axes 6 and 7.
//!   Axis 6 turns about axis 7 relative to link 7, so W is a point fixed in link 7 (and
//!   in the tool frame): the target pose fixes it.
//! - **φ** = the signed angle from SW to SA about k = unit(SW × z₀), as on the ideal arm.
//!
//! On an ideal chain these are the paper's S, A, W and φ.

mod error;
mod fit;
mod kin;
mod motion;
mod newton;
mod phi;
mod polar;
mod singular;
mod solve;
mod trace;

pub use error::ChainError;
pub use fit::{fit_nominal, NominalParts};
pub use kin::ChainFrames;
pub use motion::{LinkPoints, UndefinedPoint};
#[doc(hidden)]
pub use newton::bench_step;
pub use singular::{refine_singular, self_motion_step, ChainSingular, SingularWindow};
pub use solve::{solve, solve7, solve_staged, ExactIk, MAX_ITERATIONS, TOLERANCE};
pub use trace::{solve_on_self_motion, solve_pose_holding, solve_traced, LOOP_STEPS};

use crate::arm::Geometry;
use crate::fk::dh_table;
use crate::ik::Sign;
use crate::pose::Pose;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use serde::Serialize;

/// A rigid transform: rotation matrix and translation (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The rotation.
    pub r: Matrix3<f64>,
    /// The translation, mm.
    pub p: Vector3<f64>,
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform {
        r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        p: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Trans(xyz)·Rz(yaw)·Ry(pitch)·Rx(roll) (the URDF's and redres's pose vector).
    #[must_use]
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Transform {
        Transform {
            r: *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix(),
            p: Vector3::from(xyz),
        }
    }

    /// The transform of a pose.
    #[must_use]
    pub fn of(pose: &Pose) -> Transform {
        Transform {
            r: *pose.rotation(),
            p: *pose.position(),
        }
    }

    /// The composition self·o.
    #[must_use]
    pub fn then(&self, o: &Transform) -> Transform {
        Transform {
            r: self.r * o.r,
            p: self.r * o.p + self.p,
        }
    }

    /// The inverse.
    #[must_use]
    pub fn inverse(&self) -> Transform {
        let rt = self.r.transpose();
        Transform {
            r: rt,
            p: -(rt * self.p),
        }
    }

    /// A point mapped by the transform.
    #[must_use]
    pub fn apply(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.r * x + self.p
    }

    /// As a pose (the rotation is the crate's own product of rotations: not re-checked).
    #[must_use]
    pub fn to_pose(self) -> Pose {
        Pose::new_unchecked(Rotation3::from_matrix_unchecked(self.r), self.p)
    }

    /// `([x, y, z], [roll, pitch, yaw])` with [`rpy_of`].
    #[must_use]
    pub fn xyz_rpy(&self) -> ([f64; 3], [f64; 3]) {
        ([self.p.x, self.p.y, self.p.z], rpy_of(&self.r))
    }
}

/// Roll, pitch, yaw of a rotation matrix (R = Rz(yaw)·Ry(pitch)·Rx(roll)), accurate to
/// round-off everywhere, also at pitch = ±π/2 where an `asin` loses half the digits: yaw
/// from the first column, then pitch and roll from Rz(−yaw)·R = Ry(pitch)·Rx(roll), whose
/// entries used are all of unit size.
#[must_use]
pub fn rpy_of(r: &Matrix3<f64>) -> [f64; 3] {
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let (sy, cy) = yaw.sin_cos();
    // M = Rz(−yaw)·R: rows 0 and 1 rotated back.
    let m00 = cy * r[(0, 0)] + sy * r[(1, 0)];
    let m11 = -sy * r[(0, 1)] + cy * r[(1, 1)];
    let m12 = -sy * r[(0, 2)] + cy * r[(1, 2)];
    let pitch = (-r[(2, 0)]).atan2(m00);
    let roll = (-m12).atan2(m11);
    [roll, pitch, yaw]
}

/// One revolute joint of the chain: its origin in the previous link's frame and its unit
/// axis in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainJoint {
    origin: Transform,
    axis: Vector3<f64>,
}

impl ChainJoint {
    /// A joint from its origin (xyz in mm, rpy in rad) and axis (any length > 1e-12,
    /// normalised here). `index` (0-based joint) is used in the errors.
    pub fn new(
        index: usize,
        xyz: [f64; 3],
        rpy: [f64; 3],
        axis: [f64; 3],
    ) -> Result<Self, ChainError> {
        check_finite(index, "origin", &[xyz, rpy].concat())?;
        Self::from_transform(index, Transform::from_xyz_rpy(xyz, rpy), axis)
    }

    /// A joint from its origin transform and axis (normalised here).
    pub fn from_transform(
        index: usize,
        origin: Transform,
        axis: [f64; 3],
    ) -> Result<Self, ChainError> {
        check_finite(index, "origin", origin.r.as_slice())?;
        check_finite(index, "origin", origin.p.as_slice())?;
        check_finite(index, "axis", &axis)?;
        let a = Vector3::from(axis);
        let n = a.norm();
        if !(n > 1e-12) {
            return Err(ChainError::ZeroAxis { joint: index + 1 });
        }
        Ok(ChainJoint {
            origin,
            axis: a / n,
        })
    }

    /// The origin transform.
    #[must_use]
    pub fn origin(&self) -> &Transform {
        &self.origin
    }

    /// The unit axis in the joint's own frame.
    #[must_use]
    pub fn axis(&self) -> [f64; 3] {
        [self.axis.x, self.axis.y, self.axis.z]
    }
}

fn check_finite(index: usize, what: &'static str, v: &[f64]) -> Result<(), ChainError> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(ChainError::NonFinite {
            joint: index + 1,
            what,
            index: i,
            value: v[i],
        }),
    }
}

/// The rotation taking e_z to the unit vector `a` (exactly I and RotX(π) for ±e_z).
fn z_to(a: &Vector3<f64>) -> Matrix3<f64> {
    if a.x == 0.0 && a.y == 0.0 {
        return if a.z > 0.0 {
            Matrix3::identity()
        } else {
            Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
        };
    }
    let z = Vector3::z();
    let c = z.cross(a);
    let s = c.norm();
    let angle = s.atan2(a.z);
    *Rotation3::from_axis_angle(&Unit::new_normalize(c), angle).matrix()
}

/// The true chain: seven revolute joints and a tool (module docs).
///
/// Built with [`Chain::new`] (or [`Chain::ideal`] for the chain of an ideal arm), it holds
/// the joints as given and, derived once, the same chain re-framed so that every joint
/// turns about its local z axis (for a fast FK), and the points S, z₀ and W of the module
/// docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    joints: [ChainJoint; 7],
    tool: Transform,
    /// O'ᵢ = Qᵢ₋₁ᵀ·Oᵢ·Qᵢ with Qᵢ: e_z → aᵢ, so that joint i is O'ᵢ·RotZ(qᵢ).
    zframed: [Transform; 7],
    /// Q₇ᵀ·T_tool.
    ztool: Transform,
    /// `zframed` then `ztool` as 4-lane columns, for the Newton step's FK
    /// ([`Chain::frames4`]).
    zpad: [kin::Frame4; 8],
    /// Q₇ (link 7's frame is the z-framed frame 7 times Q₇ᵀ).
    q7: Matrix3<f64>,
    shoulder: Vector3<f64>,
    z0: Vector3<f64>,
    /// W in the tool (TCP) frame.
    wrist_in_tool: Vector3<f64>,
    /// A length scale of the chain (mm, ≥ 1): the sum of the distances between successive
    /// joint origins and the TCP at zero.
    scale: f64,
}

impl Chain {
    /// The chain of these joints and tool (the TCP in link 7's frame). Fails if axes 1 and
    /// 2 or axes 6 and 7 are parallel (S or W undefined) or axis 3 is parallel to the plane
    /// through S perpendicular to axis 2 (A undefined).
    pub fn new(joints: [ChainJoint; 7], tool: Transform) -> Result<Self, ChainError> {
        check_finite(7, "tool", tool.r.as_slice())?;
        check_finite(7, "tool", tool.p.as_slice())?;
        let qs: [Matrix3<f64>; 7] = std::array::from_fn(|i| z_to(&joints[i].axis));
        let zframed: [Transform; 7] = std::array::from_fn(|i| {
            let o = &joints[i].origin;
            let pre = if i == 0 {
                Matrix3::identity()
            } else {
                qs[i - 1].transpose()
            };
            Transform {
                r: pre * o.r * qs[i],
                p: pre * o.p,
            }
        });
        let ztool = Transform {
            r: qs[6].transpose() * tool.r,
            p: qs[6].transpose() * tool.p,
        };
        let zpad = std::array::from_fn(|i| kin::frame4(if i < 7 { &zframed[i] } else { &ztool }));
        let mut chain = Chain {
            joints,
            tool,
            zframed,
            ztool,
            zpad,
            q7: qs[6],
            shoulder: Vector3::zeros(),
            z0: Vector3::z(),
            wrist_in_tool: Vector3::zeros(),
            scale: 1.0,
        };
        let f = chain.frames(&[0.0; 7]);
        let shoulder = phi::foot_on_first(&f.origins[0], &f.axes[0], &f.origins[1], &f.axes[1])
            .ok_or(ChainError::Degenerate {
                what: "axes 1 and 2 are parallel: no shoulder point S",
            })?;
        let w = phi::foot_on_first(&f.origins[6], &f.axes[6], &f.origins[5], &f.axes[5]).ok_or(
            ChainError::Degenerate {
                what: "axes 6 and 7 are parallel: no wrist centre W",
            },
        )?;
        let foot = {
            let d = -f.origins[0];
            f.origins[0] + f.axes[0] * d.dot(&f.axes[0])
        };
        let z0 = if (shoulder - foot).norm() > fit::COINCIDE {
            (shoulder - foot).normalize()
        } else {
            fit::model_axis(&f.axes[0], &joints[0].axis)
        };
        let mut scale = (f.origins[0] - shoulder).norm();
        for i in 0..6 {
            scale += (f.origins[i + 1] - f.origins[i]).norm();
        }
        scale += (f.tcp.p - f.origins[6]).norm();
        chain.shoulder = shoulder;
        chain.z0 = z0;
        chain.wrist_in_tool = f.tcp.inverse().apply(&w);
        chain.scale = scale.max(1.0);
        // A must be defined at zero.
        if phi::point_a(&f, &shoulder).is_none() {
            return Err(ChainError::Degenerate {
                what: "axis 3 lies in the plane through S perpendicular to axis 2: no point A",
            });
        }
        Ok(chain)
    }

    /// The chain of an ideal arm (the nominal model): geometry d1..d4, frame 0 at `base`,
    /// the TCP at `tool` in frame 7, joint offsets and directions (θ_model = direction·q +
    /// offset). Joint i's origin is the D-H row's Trans·RotX(α) followed by RotZ(offsetᵢ)
    /// (joint 1's also preceded by the base), its axis (0, 0, directionᵢ).
    pub fn ideal(
        geometry: &Geometry,
        base: &Pose,
        tool: &Pose,
        offsets: [f64; 7],
        directions: [Sign; 7],
    ) -> Result<Self, ChainError> {
        let table = dh_table(geometry);
        let mut joints = [ChainJoint {
            origin: Transform::IDENTITY,
            axis: Vector3::z(),
        }; 7];
        for (i, row) in table.iter().enumerate() {
            let (rx, p) = if row.alpha_half_pi {
                (
                    Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0),
                    Vector3::new(row.a, -row.d, 0.0),
                )
            } else {
                (Matrix3::identity(), Vector3::new(row.a, 0.0, row.d))
            };
            let (s, c) = offsets[i].sin_cos();
            let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            let mut o = Transform { r: rx * rz, p };
            if i == 0 {
                o = Transform::of(base).then(&o);
            }
            joints[i] = ChainJoint::from_transform(i, o, [0.0, 0.0, directions[i].as_f64()])?;
        }
        Self::new(joints, Transform::of(tool))
    }

    /// The same chain with per-joint corrections `[dx, dy, dz, droll, dpitch, dyaw]` (mm,
    /// rad) applied to each joint's origin in the joint's own frame:
    /// Oᵢ' = Oᵢ·Trans(dx, dy, dz)·Rz(dyaw)·Ry(dpitch)·Rx(droll).
    pub fn with_corrections(&self, corrections: &[[f64; 6]; 7]) -> Result<Self, ChainError> {
        let mut joints = self.joints;
        for (i, (j, c)) in joints.iter_mut().zip(corrections).enumerate() {
            check_finite(i, "correction", c)?;
            let d = Transform::from_xyz_rpy([c[0], c[1], c[2]], [c[3], c[4], c[5]]);
            j.origin = j.origin.then(&d);
        }
        Self::new(joints, self.tool)
    }

    /// The joints as given.
    #[must_use]
    pub fn joints(&self) -> &[ChainJoint; 7] {
        &self.joints
    }

    /// The tool: the TCP in link 7's frame.
    #[must_use]
    pub fn tool(&self) -> &Transform {
        &self.tool
    }

    /// S, the shoulder point (world, mm).
    #[must_use]
    pub fn shoulder(&self) -> Vector3<f64> {
        self.shoulder
    }

    /// z₀, the direction of axis 1 that φ is measured with (module docs).
    #[must_use]
    pub fn z0(&self) -> Vector3<f64> {
        self.z0
    }

    /// W in the TCP frame (mm).
    #[must_use]
    pub fn wrist_in_tool(&self) -> Vector3<f64> {
        self.wrist_in_tool
    }

    /// The chain's length scale, mm (≥ 1): the position tolerance of [`solve`] is
    /// [`TOLERANCE`] times it.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.scale
    }
}

/// The chain as `{ joints: [{xyz, rpy, axis}; 7], tool: {xyz, rpy} }` (mm, rad).
impl Serialize for Chain {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct J {
            xyz: [f64; 3],
            rpy: [f64; 3],
            axis: [f64; 3],
        }
        #[derive(Serialize)]
        struct T {
            xyz: [f64; 3],
            rpy: [f64; 3],
        }
        #[derive(Serialize)]
        struct C {
            joints: Vec<J>,
            tool: T,
        }
        let joints = self
            .joints
            .iter()
            .map(|j| {
                let (xyz, rpy) = j.origin.xyz_rpy();
                J {
                    xyz,
                    rpy,
                    axis: j.axis(),
                }
            })
            .collect();
        let (xyz, rpy) = self.tool.xyz_rpy();
        C {
            joints,
            tool: T { xyz, rpy },
        }
        .serialize(s)
    }
}

#[cfg(test)]
mod tests;
