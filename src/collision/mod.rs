//! Collision geometry of the arm and its cell: the link capsules, the obstacles, and the
//! clearance (signed distance, mm) between them and between the arm's own links.
//!
//! Everything is in the world frame, in mm.
//! - The arm's links are capsules around the segments O–S, S–A, A–E, E–W and W–TCP
//!   ([`Link`]), with one radius each ([`LinkRadii`]). O is the origin of the robot's base
//!   frame, S, A, E, W the named points of [`crate::fk::points`] placed by the base frame,
//!   TCP the tool centre point ([`crate::robot::Robot::fk`]); [`Skeleton::of`] computes them,
//!   on a calibrated robot from its true chain.
//! - Obstacles ([`Obstacle`]): spheres, boxes, capsules, cylinders and half-spaces, fixed
//!   or moving rigidly with time ([`Motion`]: a velocity, or a pose per waypoint of the
//!   path); [`Scene::at`] places them at a sample's time.
//! - [`Scene::clearance`] is the least signed distance over every link–obstacle pair and
//!   every self-collision pair (non-adjacent links, less an ignore list): negative when the
//!   shapes overlap (by the penetration depth), with the pair and its witness points.
//!
//! Distances come from parry3d-f64 (0.31, glam types; nalgebra is converted at this
//! module's boundary). A capsule is handled as its core segment inflated by its radius, so
//! that segment–segment and segment–point distances are parry's closed forms; overlapping
//! cores (a deep penetration) go to parry's contact query (GJK/EPA).

mod elbow;
mod error;
mod motion;
mod obstacle;
mod scene;
mod sweep;
#[cfg(test)]
mod tests;

pub(crate) use elbow::ElbowSweep;
pub use error::CollisionError;
pub use motion::Motion;
pub use obstacle::{Obstacle, Shape};
pub use scene::{Clearance, Pair, Scene};
pub(crate) use sweep::{Reach, RowSweep};

use crate::chain::UndefinedPoint;
use crate::joints::Joints;
use crate::robot::Robot;
use nalgebra::Vector3;
use serde::Serialize;

/// One link capsule of the arm, by the segment it is around.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Link {
    /// O–S: the base column, from the base frame's origin to the shoulder S.
    BaseShoulder,
    /// S–A.
    ShoulderA,
    /// A–E: to the elbow.
    AElbow,
    /// E–W: the forearm, to the wrist centre.
    ElbowWrist,
    /// W–TCP: the tool (a sphere at W when the tool frame has no offset).
    WristTcp,
}

impl Link {
    /// The five links, in their order (the order of [`LinkRadii`]).
    pub const ALL: [Link; 5] = [
        Link::BaseShoulder,
        Link::ShoulderA,
        Link::AElbow,
        Link::ElbowWrist,
        Link::WristTcp,
    ];

    /// The link's index in [`Link::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The link's name by its end points, e.g. `O-S`, `W-TCP`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Link::BaseShoulder => "O-S",
            Link::ShoulderA => "S-A",
            Link::AElbow => "A-E",
            Link::ElbowWrist => "E-W",
            Link::WristTcp => "W-TCP",
        }
    }

    /// Whether two links share a joint (adjacent in the chain), or are the same.
    #[must_use]
    pub fn adjacent_or_same(self, other: Link) -> bool {
        self.index().abs_diff(other.index()) <= 1
    }
}

impl std::fmt::Display for Link {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The radii of the five link capsules, mm, in the order of [`Link::ALL`].
///
/// ```
/// use redres::collision::{Link, LinkRadii};
/// let r = LinkRadii::try_new([3.0, 2.5, 2.5, 2.0, 1.0]).unwrap();
/// assert_eq!(r.get(Link::ElbowWrist), 2.0);
/// assert!(LinkRadii::try_new([3.0, -1.0, 2.5, 2.0, 1.0]).is_err());
/// assert_eq!(LinkRadii::default(), LinkRadii::DEFAULT);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinkRadii([f64; 5]);

impl LinkRadii {
    /// The default: 2 mm for every link, a tenth of the paper arm's 20 mm links (its
    /// lengths are d1 = 10, a2 = 20, a3 = 30, d4 = 20 mm).
    pub const DEFAULT: LinkRadii = LinkRadii([2.0; 5]);

    /// Checked constructor: each radius finite and ≥ 0 (0 makes the link a segment).
    pub fn try_new(radii: [f64; 5]) -> Result<Self, CollisionError> {
        for (link, &value) in Link::ALL.iter().zip(&radii) {
            if !(value.is_finite() && value >= 0.0) {
                return Err(CollisionError::LinkRadius { link: *link, value });
            }
        }
        Ok(LinkRadii(radii))
    }

    /// The radius of one link, mm.
    #[must_use]
    pub fn get(&self, link: Link) -> f64 {
        self.0[link.index()]
    }

    /// The five radii, mm.
    #[must_use]
    pub fn to_array(&self) -> [f64; 5] {
        self.0
    }
}

impl Default for LinkRadii {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The names of the skeleton's points, in their order.
pub const POINT_NAMES: [&str; 6] = ["O", "S", "A", "E", "W", "TCP"];

/// The arm's skeleton at one configuration: the points O, S, A, E, W, TCP in the world, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Skeleton {
    points: [Vector3<f64>; 6],
}

impl Skeleton {
    /// The skeleton of `robot` at the user's joints `q`: O the base frame's origin, S, A,
    /// E, W the model's points placed by the base frame, TCP by the tool frame.
    ///
    /// On a robot with a true chain ([`Robot::chain`]) the points are the chain's
    /// ([`crate::chain::Chain::link_points`]): S, A, W of φ's definition, E where axis 4
    /// crosses the plane through S perpendicular to axis 2, the TCP of the chain's FK, and
    /// O the nominal arm's frame-0 origin, which the fit puts on the true axis 1, d1 below S
    /// (the foot of the world origin on axis 1). On an ideal chain these are the points
    /// above; an ideal robot keeps no chain and takes the first path, bit for bit.
    /// [`CollisionError::ChainPoint`] where the chain does not define A or E.
    ///
    /// ```
    /// use redres::collision::{Link, Skeleton};
    /// use redres::{robot::Robot, Joints};
    /// let s = Skeleton::of(&Robot::paper(), &Joints::try_new([0.0; 7]).unwrap()).unwrap();
    /// let (o, shoulder) = s.segment(Link::BaseShoulder);
    /// assert_eq!((o.z, shoulder.z), (0.0, 10.0)); // the column is d1 = 10 mm high
    /// ```
    pub fn of(robot: &Robot, q: &Joints) -> Result<Self, CollisionError> {
        if let Some(chain) = robot.chain() {
            let p = chain
                .link_points(&q.to_array())
                .map_err(|e| CollisionError::ChainPoint {
                    name: match e {
                        UndefinedPoint::A => "A",
                        UndefinedPoint::E => "E",
                    },
                })?;
            let [s, a, e, w, tcp] = p.points;
            return Self::from_points([*robot.base().position(), s, a, e, w, tcp]);
        }
        let f = robot.frames_world(q);
        let tcp = robot.fk(q).tcp;
        Self::from_points([
            *robot.base().position(),
            f[1].origin,
            f[2].origin,
            f[3].origin,
            f[4].origin,
            *tcp.position(),
        ])
    }

    /// A skeleton from its six points O, S, A, E, W, TCP (world, mm), each finite.
    pub fn from_points(points: [Vector3<f64>; 6]) -> Result<Self, CollisionError> {
        for (index, p) in points.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(CollisionError::Point {
                    index,
                    name: POINT_NAMES[index],
                });
            }
        }
        Ok(Skeleton { points })
    }

    /// The six points O, S, A, E, W, TCP.
    #[must_use]
    pub fn points(&self) -> &[Vector3<f64>; 6] {
        &self.points
    }

    /// The end points of one link's segment.
    #[must_use]
    pub fn segment(&self, link: Link) -> (Vector3<f64>, Vector3<f64>) {
        let i = link.index();
        (self.points[i], self.points[i + 1])
    }
}
