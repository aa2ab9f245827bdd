//! URDF import: any serial chain with this arm's topology, whatever its link frames, as a
//! [`Robot`] (geometry d1..d4, base, tool, joint offsets and directions, limits).
//!
//! # What is accepted
//!
//! The chain runs from a base link (default: the root) to a tip link (default: the single
//! leaf) through exactly seven `revolute` or `continuous` joints and any number of `fixed`
//! ones. At the zero configuration the seven joint axes (lines in the base link's frame)
//! must have the structure of the model's D-H table — its α column and its zero entries,
//! only d1..d4 free:
//!
//! 1. axis 1 ⟂ axis 2, meeting at S;
//! 2. axes 2 ∥ 3 ∥ 4, with no offset along them: axis 5 meets axis 4 (at E) in the plane P
//!    through S perpendicular to them (A is where axis 3 crosses P);
//! 3. axis 5 ⟂ axis 4;
//! 4. axes 5, 6, 7 meet at one point W, with 5 ⟂ 6 and 6 ⟂ 7;
//! 5. d2 = |SA|, d3 = |AE|, d4 = |EW| are not zero.
//!
//! Checks are made in that order, to [`ANGLE_TOLERANCE`] and [`DISTANCE_TOLERANCE`]; the
//! first that fails is the error, naming the pair of axes and by how much
//! (e.g. "axes 3 and 4 are not parallel: 0.12 rad").
//!
//! # What is extracted
//!
//! The URDF only fixes the product base·Trans(0, 0, d1)·RotZ(offset1), and the sign of the
//! model axes 2, 6 and 7 only together with the offsets before them; redres takes:
//!
//! - frame 0: z0 along axis 1, pointing from the foot of the origin of joint 1's parent
//!   link on axis 1 towards S, and d1 the distance between the two (if they coincide:
//!   z0 as the axis rule below, d1 = d2); x0 the parent link's x axis (else y axis)
//!   made perpendicular to z0;
//! - the model axes z2, z6, z7: the child link's z axis if the URDF axis lies along it (an
//!   axis `0 0 -1` is a reversed joint), else the URDF axis;
//! - x7: the x axis (else y axis) of joint 7's child link made perpendicular to z7; the
//!   tool is then frame 7 → the tip link;
//! - every joint's direction: the sign of (URDF axis · model axis); its offset: the model's
//!   angle at the URDF's zero; the limits as written (`continuous`: no limit).
//!
//! A URDF written by [`crate::urdf::robot_to_urdf`] has link i = D-H frame i, so these
//! rules give back the robot that was exported.
//!
//! # Self-check
//!
//! The imported robot's FK is compared with the URDF chain's own FK (composed here from the
//! joint origins and axes) on [`SELF_CHECK_SAMPLES`] joint vectors (deterministic,
//! uniform in [−π, π]); beyond 1e-9 m or 1e-9 rad the import is refused.

use crate::arm::{Geometry, JointLimit};
use crate::ik::Sign;
use crate::joints::Joints;
use crate::pose::Pose;
use crate::robot::{Rigid, Robot, RobotError};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::collections::{HashMap, HashSet};
use std::fmt;
use thiserror::Error as ThisError;

/// Angular tolerance of the topology checks, rad.
pub const ANGLE_TOLERANCE: f64 = 1e-9;
/// Distance tolerance of the topology checks, mm (1e-9 m).
pub const DISTANCE_TOLERANCE: f64 = 1e-6;
/// Number of joint vectors of the self-check.
pub const SELF_CHECK_SAMPLES: usize = 1000;
/// Self-check tolerance on the TCP position, mm (1e-9 m).
pub const SELF_CHECK_POSITION: f64 = 1e-6;
/// Self-check tolerance on the TCP orientation, rad.
pub const SELF_CHECK_ROTATION: f64 = 1e-9;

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
    /// The extracted robot is invalid.
    #[error("URDF: {0}")]
    Robot(#[from] RobotError),
    /// The file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The system's message.
        reason: String,
    },
}

/// An imported robot and what the import measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The robot.
    pub robot: Robot,
    /// The base link used.
    pub base_link: String,
    /// The tip link used.
    pub tip_link: String,
    /// The seven moving joints, in chain order.
    pub joint_names: [String; 7],
    /// Largest self-check TCP position difference, mm.
    pub self_check_position_mm: f64,
    /// Largest self-check TCP orientation difference, rad.
    pub self_check_rotation_rad: f64,
}

/// One step of the chain.
#[derive(Debug, Clone)]
enum Step {
    Fixed(Rigid),
    Revolute { origin: Rigid, axis: Vector3<f64> },
}

/// The chain from base to tip.
#[derive(Debug, Clone)]
struct Chain {
    steps: Vec<Step>,
}

impl Chain {
    /// The tip in the base link's frame (mm) for the 7 joint angles.
    fn fk(&self, q: &[f64; 7]) -> Rigid {
        let mut t = Rigid {
            r: Matrix3::identity(),
            p: Vector3::zeros(),
        };
        let mut j = 0;
        for s in &self.steps {
            match s {
                Step::Fixed(o) => t = t.then(o),
                Step::Revolute { origin, axis } => {
                    let rot = Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), q[j]);
                    t = t.then(origin).then(&Rigid {
                        r: *rot.matrix(),
                        p: Vector3::zeros(),
                    });
                    j += 1;
                }
            }
        }
        t
    }
}

fn origin_of(joint: &str, o: &urdf_rs::Pose) -> Result<Rigid, UrdfImportError> {
    let v = [o.xyz[0], o.xyz[1], o.xyz[2], o.rpy[0], o.rpy[1], o.rpy[2]];
    if v.iter().any(|x| !x.is_finite()) {
        return Err(UrdfImportError::BadJoint {
            joint: joint.into(),
            reason: format!("origin is not finite ({v:?})"),
        });
    }
    Ok(Rigid {
        r: *Rotation3::from_euler_angles(v[3], v[4], v[5]).matrix(),
        p: Vector3::new(v[0], v[1], v[2]) * 1000.0,
    })
}

/// A line: point and unit direction.
#[derive(Debug, Clone, Copy)]
struct Line {
    p: Vector3<f64>,
    u: Vector3<f64>,
}

/// Closest points of two lines (None if parallel) and their distance.
fn closest(a: &Line, b: &Line) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let w = a.p - b.p;
    let c = a.u.dot(&b.u);
    let den = 1.0 - c * c;
    if !(den > 1e-12) {
        return None;
    }
    let d = a.u.dot(&w);
    let e = b.u.dot(&w);
    let s = (c * e - d) / den;
    let t = (e - c * d) / den;
    let pa = a.p + a.u * s;
    let pb = b.p + b.u * t;
    Some((pa, pb, (pa - pb).norm()))
}

fn parallel_angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v).abs())
}

fn perpendicular_angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.dot(v).abs().atan2(u.cross(v).norm())
}

fn distance_to_line(x: &Vector3<f64>, l: &Line) -> f64 {
    let w = x - l.p;
    (w - l.u * w.dot(&l.u)).norm()
}

fn topo(first: usize, second: usize, defect: Defect, amount: f64) -> UrdfImportError {
    UrdfImportError::Topology {
        first,
        second,
        defect,
        amount,
    }
}

fn check_perp(i: usize, k: usize, a: &Line, b: &Line) -> Result<(), UrdfImportError> {
    let e = perpendicular_angle(&a.u, &b.u);
    if e > ANGLE_TOLERANCE {
        return Err(topo(i, k, Defect::NotPerpendicular, e));
    }
    Ok(())
}

fn meet(i: usize, k: usize, a: &Line, b: &Line) -> Result<Vector3<f64>, UrdfImportError> {
    match closest(a, b) {
        Some((pa, pb, d)) if d <= DISTANCE_TOLERANCE => Ok((pa + pb) * 0.5),
        Some((_, _, d)) => Err(topo(i, k, Defect::DoNotIntersect, d)),
        None => Err(topo(i, k, Defect::NotPerpendicular, FRAC_PI_2_VALUE)),
    }
}

const FRAC_PI_2_VALUE: f64 = std::f64::consts::FRAC_PI_2;

/// The unit vector of `v` made perpendicular to `z`, or of `alt` if `v` is along `z`.
fn perpendicular_part(v: &Vector3<f64>, alt: &Vector3<f64>, z: &Vector3<f64>) -> Vector3<f64> {
    let p = v - z * v.dot(z);
    if p.norm() > 1e-6 {
        p.normalize()
    } else {
        (alt - z * alt.dot(z)).normalize()
    }
}

/// The model axis for a URDF axis `a` whose child link has z axis `c`.
fn model_axis(a: &Vector3<f64>, c: &Vector3<f64>) -> Vector3<f64> {
    if parallel_angle(a, c) <= ANGLE_TOLERANCE {
        *c
    } else {
        *a
    }
}

fn angle_about(from: &Vector3<f64>, to: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

fn sign_of(a: &Vector3<f64>, z: &Vector3<f64>) -> Sign {
    Sign::of(a.dot(z))
}

/// A deterministic uniform sequence in [−π, π] (SplitMix64): the self-check needs
/// reproducible samples, not a random-number crate in the library.
struct SplitMix(u64);

impl SplitMix {
    fn next_angle(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        let unit = (z >> 11) as f64 / (1u64 << 53) as f64;
        (2.0 * unit - 1.0) * std::f64::consts::PI
    }
}

/// Read a URDF file and import it ([`import_urdf`]).
pub fn import_urdf_file(
    path: &std::path::Path,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Imported, UrdfImportError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfImportError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    import_urdf(&text, base_link, tip_link)
}

/// Import the chain `base_link` → `tip_link` (defaults: the root and the single leaf) of a
/// URDF document as a [`Robot`], checking its topology and its FK (module docs).
///
/// ```
/// use redres::{robot::Robot, urdf, urdf_import};
/// let text = urdf::robot_to_urdf(&Robot::paper());
/// let imported = urdf_import::import_urdf(&text, None, None).unwrap();
/// assert!(imported.self_check_position_mm < 1e-9);
/// let g = imported.robot.arm().geometry();
/// assert!((g.d3() - 30.0).abs() < 1e-12);
/// ```
pub fn import_urdf(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Imported, UrdfImportError> {
    let doc = urdf_rs::read_from_string(text).map_err(|e| UrdfImportError::Parse {
        reason: e.to_string(),
    })?;
    let links: HashSet<&str> = doc.links.iter().map(|l| l.name.as_str()).collect();
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut parents: HashSet<&str> = HashSet::new();
    for j in &doc.joints {
        for name in [j.parent.link.as_str(), j.child.link.as_str()] {
            if !links.contains(name) {
                return Err(UrdfImportError::UnknownLink { name: name.into() });
            }
        }
        if parent_joint.insert(j.child.link.as_str(), j).is_some() {
            return Err(UrdfImportError::BadJoint {
                joint: j.name.clone(),
                reason: format!("link '{}' has two parent joints", j.child.link),
            });
        }
        parents.insert(j.parent.link.as_str());
    }
    let pick = |given: Option<&str>,
                pred: &dyn Fn(&str) -> bool,
                what: &'static str,
                flag: &'static str|
     -> Result<String, UrdfImportError> {
        if let Some(n) = given {
            return if links.contains(n) {
                Ok(n.to_string())
            } else {
                Err(UrdfImportError::UnknownLink { name: n.into() })
            };
        }
        let mut c: Vec<String> = doc
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| pred(n))
            .map(String::from)
            .collect();
        if c.len() == 1 {
            Ok(c.remove(0))
        } else {
            Err(UrdfImportError::Ambiguous {
                what,
                candidates: c,
                flag,
            })
        }
    };
    let base = pick(
        base_link,
        &|n| !parent_joint.contains_key(n),
        "several roots",
        "base",
    )?;
    let tip = pick(tip_link, &|n| !parents.contains(n), "several leaves", "tip")?;

    // Walk up from the tip to the base.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut cur = tip.as_str();
    while cur != base {
        match parent_joint.get(cur) {
            Some(j) => {
                path.push(j);
                cur = j.parent.link.as_str();
            }
            None => {
                return Err(UrdfImportError::NotAChain {
                    base: base.clone(),
                    tip: tip.clone(),
                })
            }
        }
    }
    path.reverse();

    // Steps, and the zero-configuration geometry.
    let mut steps = Vec::new();
    let mut names: Vec<String> = Vec::new();
    let mut limits: Vec<Option<JointLimit>> = Vec::new();
    let mut lines: Vec<Line> = Vec::new();
    let mut child_frames: Vec<Rigid> = Vec::new();
    let mut parent_of_first: Option<Rigid> = None;
    let mut t = Rigid {
        r: Matrix3::identity(),
        p: Vector3::zeros(),
    };
    for j in &path {
        if j.mimic.is_some() {
            return Err(UrdfImportError::JointType {
                joint: j.name.clone(),
                kind: "a mimic joint".into(),
            });
        }
        let origin = origin_of(&j.name, &j.origin)?;
        match j.joint_type {
            urdf_rs::JointType::Fixed => {
                steps.push(Step::Fixed(origin));
                t = t.then(&origin);
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
                let n = a.norm();
                if !(n.is_finite() && n > 1e-12) {
                    return Err(UrdfImportError::BadJoint {
                        joint: j.name.clone(),
                        reason: format!("axis {:?} is not a direction", j.axis.xyz.0),
                    });
                }
                let axis = a / n;
                if names.is_empty() {
                    parent_of_first = Some(t);
                }
                let jt = t.then(&origin);
                lines.push(Line {
                    p: jt.p,
                    u: jt.r * axis,
                });
                child_frames.push(jt);
                t = jt;
                steps.push(Step::Revolute { origin, axis });
                names.push(j.name.clone());
                let joint_no = names.len();
                limits.push(if j.joint_type == urdf_rs::JointType::Continuous {
                    None
                } else {
                    let (lo, hi) = (j.limit.lower, j.limit.upper);
                    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                        None
                    } else if lo == 0.0 && hi == 0.0 {
                        return Err(UrdfImportError::BadJoint {
                            joint: j.name.clone(),
                            reason: "revolute with limits [0, 0] (no <limit>?)".into(),
                        });
                    } else {
                        Some(JointLimit::new_any(joint_no, lo, hi).map_err(|_| {
                            UrdfImportError::BadJoint {
                                joint: j.name.clone(),
                                reason: format!("limits [{lo}, {hi}] are not an interval"),
                            }
                        })?)
                    }
                });
            }
            ref other => {
                return Err(UrdfImportError::JointType {
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
    }
    if lines.len() != 7 {
        return Err(UrdfImportError::JointCount {
            got: lines.len(),
            base,
            tip,
        });
    }
    let tip_zero = t;
    let chain = Chain { steps };
    let robot = extract(&lines, &child_frames, parent_of_first, &tip_zero, &limits)?;

    // Self-check.
    let mut rng = SplitMix(0x7265_6472_6573);
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    for _ in 0..SELF_CHECK_SAMPLES {
        let q: [f64; 7] = std::array::from_fn(|_| rng.next_angle());
        let ours = robot.fk(&Joints::new_unchecked(q)).tcp;
        let theirs = chain.fk(&q).to_pose();
        pos = pos.max(ours.position_error(&theirs));
        rot = rot.max(ours.rotation_error(&theirs));
    }
    if !(pos <= SELF_CHECK_POSITION && rot <= SELF_CHECK_ROTATION) {
        return Err(UrdfImportError::SelfCheck {
            position_mm: pos,
            rotation_rad: rot,
        });
    }
    let joint_names: [String; 7] = std::array::from_fn(|i| names[i].clone());
    Ok(Imported {
        robot,
        base_link: base,
        tip_link: tip,
        joint_names,
        self_check_position_mm: pos,
        self_check_rotation_rad: rot,
    })
}

/// The topology checks and the extraction of the model (module docs).
fn extract(
    l: &[Line],
    child: &[Rigid],
    parent_of_first: Option<Rigid>,
    tip_zero: &Rigid,
    limits: &[Option<JointLimit>],
) -> Result<Robot, UrdfImportError> {
    // 1. Axes 1 ⟂ 2 meeting at S.
    check_perp(1, 2, &l[0], &l[1])?;
    let s = meet(1, 2, &l[0], &l[1])?;
    // 2. Axes 2 ∥ 3 ∥ 4.
    for (i, k) in [(2, 3), (3, 4)] {
        let e = parallel_angle(&l[i - 1].u, &l[k - 1].u);
        if e > ANGLE_TOLERANCE {
            return Err(topo(i, k, Defect::NotParallel, e));
        }
    }
    let n = l[1].u; // normal of P
    let a_pt = {
        let tt = (s - l[2].p).dot(&n) / l[2].u.dot(&n);
        l[2].p + l[2].u * tt
    };
    let d2 = (a_pt - s).norm();
    if d2 <= DISTANCE_TOLERANCE {
        return Err(topo(2, 3, Defect::Coincide, d2));
    }
    // 3. Axis 5 ⟂ axis 4, meeting it at E in P.
    check_perp(4, 5, &l[3], &l[4])?;
    let e_pt = meet(4, 5, &l[3], &l[4])?;
    let off = (e_pt - s).dot(&n).abs();
    if off > DISTANCE_TOLERANCE {
        return Err(topo(2, 4, Defect::OffsetAlongAxes, off));
    }
    let d3 = (e_pt - a_pt).norm();
    if d3 <= DISTANCE_TOLERANCE {
        return Err(topo(3, 4, Defect::Coincide, d3));
    }
    // 4. Axes 5, 6, 7 at W.
    check_perp(5, 6, &l[4], &l[5])?;
    let w = meet(5, 6, &l[4], &l[5])?;
    check_perp(6, 7, &l[5], &l[6])?;
    let w67 = meet(6, 7, &l[5], &l[6])?;
    let miss = (w - w67).norm().max(distance_to_line(&w, &l[6]));
    if miss > DISTANCE_TOLERANCE {
        return Err(topo(5, 7, Defect::NotConcurrent, miss));
    }
    let d4 = (w - e_pt).norm();
    if d4 <= DISTANCE_TOLERANCE {
        return Err(topo(4, 6, Defect::Coincide, d4));
    }

    // Frame 0.
    let zc = |i: usize| child[i].r.column(2).into_owned();
    let parent = parent_of_first.unwrap_or(Rigid {
        r: Matrix3::identity(),
        p: Vector3::zeros(),
    });
    let foot = {
        let w0 = parent.p - l[0].p;
        l[0].p + l[0].u * w0.dot(&l[0].u)
    };
    let (z0, d1) = if (s - foot).norm() > DISTANCE_TOLERANCE {
        ((s - foot).normalize(), (s - foot).norm())
    } else {
        (model_axis(&l[0].u, &zc(0)), d2)
    };
    let x0 = perpendicular_part(
        &parent.r.column(0).into_owned(),
        &parent.r.column(1).into_owned(),
        &z0,
    );
    let y0 = z0.cross(&x0);
    let origin0 = s - z0 * d1;
    let r0 = Matrix3::from_columns(&[x0, y0, z0]);

    // Model axes and angles at the URDF's zero.
    let z2 = model_axis(&l[1].u, &zc(1));
    let y1 = -z2;
    let x1 = y1.cross(&z0);
    let x2 = (a_pt - s).normalize();
    let x3 = (e_pt - a_pt).normalize();
    let y4 = -(w - e_pt).normalize();
    let x4 = y4.cross(&z2);
    let z5 = -y4;
    let z6 = model_axis(&l[5].u, &zc(5));
    let x5 = (-z6).cross(&z5);
    let z7 = model_axis(&l[6].u, &zc(6));
    let x6 = (-z7).cross(&z6);
    let x7 = perpendicular_part(
        &child[6].r.column(0).into_owned(),
        &child[6].r.column(1).into_owned(),
        &z7,
    );
    let theta = [
        angle_about(&x0, &x1, &z0),
        angle_about(&x1, &x2, &z2),
        angle_about(&x2, &x3, &z2),
        angle_about(&x3, &x4, &z2),
        angle_about(&x4, &x5, &z5),
        angle_about(&x5, &x6, &z6),
        angle_about(&x6, &x7, &z7),
    ];
    let model_z = [z0, z2, z2, z2, z5, z6, z7];
    let dirs: [Sign; 7] = std::array::from_fn(|i| sign_of(&l[i].u, &model_z[i]));

    let geometry = Geometry::new(d1, d2, d3, d4).map_err(RobotError::Geometry)?;
    let base = Pose::try_from_matrix(r0, origin0).map_err(RobotError::Kinematics)?;
    let lim: [Option<JointLimit>; 7] = std::array::from_fn(|i| limits[i]);
    let no_tool = Robot::new(geometry)
        .with_base(base)
        .with_joint_offsets(theta)?
        .with_joint_directions(dirs)
        .with_limits(lim);
    let wrist = Rigid::of(&no_tool.fk(&Joints::new_unchecked([0.0; 7])).wrist);
    let tool = wrist.inverse().then(tip_zero);
    let tool = Pose::try_from_matrix(tool.r, tool.p).map_err(RobotError::Kinematics)?;
    Ok(no_tool.with_tool(tool))
}

/// The robot as a TOML `[robot]` table (geometry, base, tool, joint_offsets,
/// joint_directions, limits), every number written so that it reads back exactly; what
/// `redres import-urdf` prints. Base and tool rpy by [`crate::robot::rpy_of`].
///
/// ```
/// use redres::{robot::{Robot, RobotSpec}, urdf_import};
/// let text = urdf_import::robot_toml(&Robot::paper(), "");
/// #[derive(serde::Deserialize)]
/// struct File { robot: RobotSpec }
/// let back: File = toml::from_str(&text).unwrap();
/// assert_eq!(Robot::from_spec(&back.robot).unwrap(), Robot::paper());
/// ```
#[must_use]
pub fn robot_toml(robot: &Robot, comment: &str) -> String {
    let spec = robot.to_spec();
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
            crate::robot::LimitSpec::Range([a, b]) => format!("[{}, {}]", fmt_f64(*a), fmt_f64(*b)),
            crate::robot::LimitSpec::Continuous(_) => "\"continuous\"".into(),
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

/// What `redres import-urdf FILE [--base-link NAME] [--tip-link NAME]` prints: the robot
/// TOML of the imported chain, headed by a comment naming the file's chain and the
/// self-check.
pub fn import_urdf_toml(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<String, UrdfImportError> {
    let imp = import_urdf(text, base_link, tip_link)?;
    let comment = format!(
        "Imported by redres {} from the URDF chain '{}' -> '{}' (joints {}).\nSelf-check on {} joint vectors: FK agrees to {:.1e} mm and {:.1e} rad.",
        env!("CARGO_PKG_VERSION"),
        imp.base_link,
        imp.tip_link,
        imp.joint_names.join(", "),
        SELF_CHECK_SAMPLES,
        imp.self_check_position_mm,
        imp.self_check_rotation_rad
    );
    Ok(robot_toml(&imp.robot, &comment))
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
