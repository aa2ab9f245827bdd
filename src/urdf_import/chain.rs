//! The URDF side of the import: the link tree, the joint path from the base link to the tip
//! link, the chain's zero configuration (the seven axes as lines, the frames the
//! extraction needs) and its own FK for the self-check.

use super::topology::Line;
use super::{UrdfImportError, SELF_CHECK_POSITION, SELF_CHECK_ROTATION, SELF_CHECK_SAMPLES};
use crate::arm::JointLimit;
use crate::joints::Joints;
use crate::robot::{Rigid, Robot};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use std::collections::{HashMap, HashSet};

/// One step of the chain.
#[derive(Debug, Clone)]
enum Step {
    Fixed(Rigid),
    Revolute { origin: Rigid, axis: Vector3<f64> },
}

/// The chain from base to tip.
#[derive(Debug, Clone)]
pub(super) struct Chain {
    steps: Vec<Step>,
}

impl Chain {
    /// The tip in the base link's frame (mm) for the 7 joint angles.
    pub(super) fn fk(&self, q: &[f64; 7]) -> Rigid {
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

pub(super) fn origin_of(joint: &str, o: &urdf_rs::Pose) -> Result<Rigid, UrdfImportError> {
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

/// The links of a URDF document and, for each child link, its parent joint.
pub(super) struct LinkTree<'a> {
    doc: &'a urdf_rs::Robot,
    links: HashSet<&'a str>,
    parent_joint: HashMap<&'a str, &'a urdf_rs::Joint>,
    /// The links that are some joint's parent.
    parents: HashSet<&'a str>,
}

impl<'a> LinkTree<'a> {
    /// Index `doc`: every joint names known links, and no link has two parent joints.
    pub(super) fn new(doc: &'a urdf_rs::Robot) -> Result<Self, UrdfImportError> {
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
        Ok(LinkTree {
            doc,
            links,
            parent_joint,
            parents,
        })
    }

    /// The base link: `given`, or the single root.
    pub(super) fn base(&self, given: Option<&str>) -> Result<String, UrdfImportError> {
        self.pick(
            given,
            &|n| !self.parent_joint.contains_key(n),
            "several roots",
            "base",
        )
    }

    /// The tip link: `given`, or the single leaf.
    pub(super) fn tip(&self, given: Option<&str>) -> Result<String, UrdfImportError> {
        self.pick(
            given,
            &|n| !self.parents.contains(n),
            "several leaves",
            "tip",
        )
    }

    /// The link `given` if it exists, else the single link that satisfies `pred`.
    fn pick(
        &self,
        given: Option<&str>,
        pred: &dyn Fn(&str) -> bool,
        what: &'static str,
        flag: &'static str,
    ) -> Result<String, UrdfImportError> {
        if let Some(n) = given {
            return if self.links.contains(n) {
                Ok(n.to_string())
            } else {
                Err(UrdfImportError::UnknownLink { name: n.into() })
            };
        }
        let mut c: Vec<String> = self
            .doc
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
    }

    /// The joints from `base` down to `tip`, in chain order (walked up from the tip).
    pub(super) fn path(
        &self,
        base: &str,
        tip: &str,
    ) -> Result<Vec<&'a urdf_rs::Joint>, UrdfImportError> {
        let mut path: Vec<&urdf_rs::Joint> = Vec::new();
        let mut cur = tip;
        while cur != base {
            match self.parent_joint.get(cur) {
                Some(j) => {
                    path.push(j);
                    cur = j.parent.link.as_str();
                }
                None => {
                    return Err(UrdfImportError::NotAChain {
                        base: base.to_string(),
                        tip: tip.to_string(),
                    })
                }
            }
        }
        path.reverse();
        Ok(path)
    }
}

/// The chain at the URDF's zero configuration, in the base link's frame (mm).
pub(super) struct ZeroChain {
    /// The steps, for the chain's own FK.
    pub(super) chain: Chain,
    /// The moving joints' names, in chain order.
    pub(super) names: Vec<String>,
    /// Their limits as written (`None`: continuous or unbounded).
    pub(super) limits: Vec<Option<JointLimit>>,
    /// Their axes as lines.
    pub(super) lines: Vec<Line>,
    /// Their child link frames.
    pub(super) child_frames: Vec<Rigid>,
    /// The frame of the first moving joint's parent link (`None` if there is none).
    pub(super) parent_of_first: Option<Rigid>,
    /// The tip link.
    pub(super) tip: Rigid,
}

impl ZeroChain {
    /// Compose the joints of `path` at zero; only revolute, continuous and fixed joints.
    pub(super) fn new(path: &[&urdf_rs::Joint]) -> Result<Self, UrdfImportError> {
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
        for j in path {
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
                    let axis = unit_axis(j)?;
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
                    limits.push(limit_of(j, names.len())?);
                }
                ref other => {
                    return Err(UrdfImportError::JointType {
                        joint: j.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    })
                }
            }
        }
        Ok(ZeroChain {
            chain: Chain { steps },
            names,
            limits,
            lines,
            child_frames,
            parent_of_first,
            tip: t,
        })
    }
}

/// A moving joint's axis as a unit vector.
fn unit_axis(j: &urdf_rs::Joint) -> Result<Vector3<f64>, UrdfImportError> {
    let a = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
    let n = a.norm();
    if !(n.is_finite() && n > 1e-12) {
        return Err(UrdfImportError::BadJoint {
            joint: j.name.clone(),
            reason: format!("axis {:?} is not a direction", j.axis.xyz.0),
        });
    }
    Ok(a / n)
}

/// The limits of moving joint number `joint_no` (1-based) as written: `None` for a
/// continuous joint or infinite bounds.
fn limit_of(j: &urdf_rs::Joint, joint_no: usize) -> Result<Option<JointLimit>, UrdfImportError> {
    if j.joint_type == urdf_rs::JointType::Continuous {
        return Ok(None);
    }
    let (lo, hi) = (j.limit.lower, j.limit.upper);
    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        Ok(None)
    } else if lo == 0.0 && hi == 0.0 {
        Err(UrdfImportError::BadJoint {
            joint: j.name.clone(),
            reason: "revolute with limits [0, 0] (no <limit>?)".into(),
        })
    } else {
        Ok(Some(JointLimit::new_any(joint_no, lo, hi).map_err(
            |_| UrdfImportError::BadJoint {
                joint: j.name.clone(),
                reason: format!("limits [{lo}, {hi}] are not an interval"),
            },
        )?))
    }
}

/// The largest TCP position (mm) and orientation (rad) differences between `robot` and
/// the URDF `chain` on [`SELF_CHECK_SAMPLES`] joint vectors; an error beyond the tolerances.
pub(super) fn self_check(robot: &Robot, chain: &Chain) -> Result<(f64, f64), UrdfImportError> {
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
    Ok((pos, rot))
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

impl Chain {
    /// The URDF chain as a true chain: fixed joints folded into the next moving joint's
    /// origin (or into the tool after joint 7).
    pub(super) fn to_true_chain(&self) -> Result<crate::chain::Chain, UrdfImportError> {
        use crate::chain::{ChainJoint, Transform};
        let mut acc = Transform::IDENTITY;
        let mut joints = Vec::with_capacity(7);
        for s in &self.steps {
            match s {
                Step::Fixed(o) => acc = acc.then(&Transform { r: o.r, p: o.p }),
                Step::Revolute { origin, axis } => {
                    let o = acc.then(&Transform {
                        r: origin.r,
                        p: origin.p,
                    });
                    joints.push(
                        ChainJoint::from_transform(joints.len(), o, [axis.x, axis.y, axis.z])
                            .map_err(crate::robot::RobotError::from)?,
                    );
                    acc = Transform::IDENTITY;
                }
            }
        }
        let joints: [ChainJoint; 7] =
            joints
                .try_into()
                .map_err(|v: Vec<ChainJoint>| UrdfImportError::BadJoint {
                    joint: String::new(),
                    reason: format!("{} moving joints, 7 expected", v.len()),
                })?;
        Ok(crate::chain::Chain::new(joints, acc).map_err(crate::robot::RobotError::from)?)
    }
}
