//! The collision geometry's errors: a link radius, an obstacle's numbers, an ignore list,
//! a robot whose links this module cannot place. They name the Rust field, never a config
//! key (the config layer adds the key and the line).

use super::{Link, Pair};
use thiserror::Error;

/// What is wrong with a link radius, an obstacle, a self-collision setting or a query.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CollisionError {
    /// A link radius is negative or not a number.
    #[error("link radius of {link} is {value}: it must be finite and >= 0 mm")]
    LinkRadius {
        /// The link.
        link: Link,
        /// The value given.
        value: f64,
    },
    /// A coordinate of an obstacle is not finite.
    #[error("{shape} {field}[{index}] is {value}: it must be finite")]
    NotFinite {
        /// The shape's name (`sphere`, `box`, `capsule`, `cylinder`, `half-space`).
        shape: &'static str,
        /// The field (`center`, `half_extents`, `rpy`, `a`, `b`, `point`, `normal`).
        field: &'static str,
        /// The component, 0-based.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// An obstacle's radius is negative or not a number (a cylinder's must be > 0).
    #[error("{shape} radius is {value}: it must be finite and {bound}")]
    Radius {
        /// The shape's name.
        shape: &'static str,
        /// The value given.
        value: f64,
        /// The bound it breaks (`>= 0 mm`, `> 0 mm`).
        bound: &'static str,
    },
    /// A box's half extent is negative.
    #[error("box half_extents[{axis}] is {value}: it must be >= 0 mm")]
    HalfExtent {
        /// The axis, 0-based (x, y, z of the box).
        axis: usize,
        /// The value given.
        value: f64,
    },
    /// A half-space's normal is the zero vector.
    #[error("half-space normal is the zero vector: it has no direction")]
    ZeroNormal,
    /// A cylinder's end points coincide: its axis has no direction.
    #[error("cylinder a = b: its axis has zero length and no direction")]
    ZeroAxis,
    /// A pair to ignore that is never checked (the same link twice, or adjacent links,
    /// which share a joint and are never checked).
    #[error(
        "self-collision pair {a}/{b} is never checked (same or adjacent links): nothing to ignore"
    )]
    NotChecked {
        /// The first link of the pair.
        a: Link,
        /// The second link of the pair.
        b: Link,
    },
    /// A point of the arm's skeleton is not finite.
    #[error("link point {index} ({name}) is not finite")]
    Point {
        /// 0-based: O, S, A, E, W, TCP.
        index: usize,
        /// Its name.
        name: &'static str,
    },
    /// The robot's true chain does not define a point of the skeleton (A: axis 3, E: axis
    /// 4 parallel to the plane through S perpendicular to axis 2).
    #[error("the true chain does not define the link point {name}: its axis is parallel to the plane through S perpendicular to axis 2")]
    ChainPoint {
        /// `A` or `E`.
        name: &'static str,
    },
    /// A calibrated robot's exact IK on its true chain has no solution at a candidate the
    /// nominal arm has (near a singular set): the candidate cannot be placed.
    #[error("no exact IK on the true chain at this candidate: {reason}")]
    TrueChainIk {
        /// The IK's error, in words.
        reason: String,
    },
    /// A number of an obstacle's motion is not finite.
    #[error("motion {field}[{index}] is {value}: it must be finite")]
    MotionNotFinite {
        /// The field (`velocity`, `angular_velocity`, `start`, `poses`).
        field: &'static str,
        /// The component, 0-based (for `poses`: 6·waypoint + component).
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A motion by poses has not one pose per waypoint of the path.
    #[error("{got} poses for {expected} waypoints: give one pose per waypoint of the path")]
    PoseCount {
        /// The poses given.
        got: usize,
        /// The path's waypoints.
        expected: usize,
    },
    /// A motion by poses cannot be interpolated (as the path's trajectory refuses it), or
    /// is asked outside the path's span.
    #[error("the obstacle's poses: {reason}")]
    MotionPath {
        /// The trajectory's error, in words.
        reason: String,
    },
    /// A pair names an obstacle the scene does not have.
    #[error("obstacle {index} does not exist: the scene has {count}")]
    NoSuchObstacle {
        /// The index given.
        index: usize,
        /// The number of obstacles.
        count: usize,
    },
    /// The distance library has no distance for this pair of shapes (no query for the
    /// pair, or no contact where the shapes overlap).
    #[error("the distance library gave no distance for the pair {pair}")]
    Unsupported {
        /// The pair.
        pair: Pair,
    },
}
