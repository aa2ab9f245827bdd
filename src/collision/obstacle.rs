//! The obstacles: their shapes as given (world frame, mm), checked, and their parry cores.

use super::{CollisionError, Motion};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, HalfSpace, Segment, Shape as ParryShape};
use serde::Serialize;

/// An obstacle's shape, in the world frame, mm and rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[non_exhaustive]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Its centre.
        center: Vector3<f64>,
        /// Its radius, ≥ 0.
        radius: f64,
    },
    /// A box: its centre, half its edge lengths along its own axes, and the orientation
    /// of those axes, R = Rz(yaw)·Ry(pitch)·Rx(roll) as for a pose.
    Box {
        /// Its centre.
        center: Vector3<f64>,
        /// Half the edge lengths, each ≥ 0.
        half_extents: Vector3<f64>,
        /// Roll, pitch, yaw, rad.
        rpy: [f64; 3],
    },
    /// A capsule: the points within `radius` of the segment a–b.
    Capsule {
        /// One end of the axis.
        a: Vector3<f64>,
        /// The other end (may equal `a`: a ball).
        b: Vector3<f64>,
        /// Its radius, ≥ 0.
        radius: f64,
    },
    /// A solid cylinder with flat ends at a and b.
    Cylinder {
        /// The centre of one end.
        a: Vector3<f64>,
        /// The centre of the other end, ≠ a.
        b: Vector3<f64>,
        /// Its radius, > 0.
        radius: f64,
    },
    /// The half-space behind a plane: the points x with normal·(x − point) ≤ 0, so the
    /// normal points out of the obstacle into free space (a table top: its point on the
    /// top, normal up).
    HalfSpace {
        /// A point of the boundary plane.
        point: Vector3<f64>,
        /// The outward normal (any length > 0).
        normal: Vector3<f64>,
    },
}

impl Shape {
    /// The shape's name (`sphere`, `box`, `capsule`, `cylinder`, `half-space`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Box { .. } => "box",
            Shape::Capsule { .. } => "capsule",
            Shape::Cylinder { .. } => "cylinder",
            Shape::HalfSpace { .. } => "half-space",
        }
    }
}

/// The convex core of an obstacle: the obstacle is the core inflated by a margin.
#[derive(Debug, Clone, Copy)]
pub(super) enum Core {
    Ball(Ball),
    Segment(Segment),
    Cuboid(Cuboid),
    Cylinder(Cylinder),
    HalfSpace(HalfSpace),
}

/// A checked obstacle: its shape, and the core, pose, margin and bounds the queries use,
/// and how it moves ([`Motion`]; static unless [`Obstacle::with_motion`]). Its shape,
/// core and bounds are those of its placement as given; [`Obstacle::at`] places it at a
/// time.
///
/// ```
/// use nalgebra::Vector3;
/// use redres::collision::{Obstacle, Shape};
/// let ball = Obstacle::new(Shape::Sphere { center: Vector3::new(0.0, 0.0, 50.0), radius: 5.0 });
/// assert!(ball.is_ok());
/// let plane = Obstacle::new(Shape::HalfSpace { point: Vector3::zeros(), normal: Vector3::zeros() });
/// assert!(plane.is_err()); // a zero normal has no direction
/// ```
#[derive(Debug, Clone)]
pub struct Obstacle {
    shape: Shape,
    pub(super) core: Core,
    pub(super) pose: Pose,
    /// The radius the core is inflated by, mm.
    pub(super) margin: f64,
    /// The axis-aligned box around the obstacle (with its margin); `None`: unbounded.
    pub(super) bounds: Option<(Vector, Vector)>,
    motion: Motion,
}

/// nalgebra → glam.
pub(super) fn to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam → nalgebra.
pub(super) fn to_nalgebra(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

fn finite(
    shape: &'static str,
    field: &'static str,
    v: &Vector3<f64>,
) -> Result<(), CollisionError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(CollisionError::NotFinite {
            shape,
            field,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn radius(shape: &'static str, value: f64, strict: bool) -> Result<(), CollisionError> {
    let ok = value.is_finite() && if strict { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(CollisionError::Radius {
            shape,
            value,
            bound: if strict { "> 0 mm" } else { ">= 0 mm" },
        })
    }
}

impl Obstacle {
    /// Checks a shape and builds its core: finite numbers, radii ≥ 0 (a cylinder's > 0),
    /// half extents ≥ 0, a cylinder with a ≠ b, a half-space with a non-zero normal.
    pub fn new(shape: Shape) -> Result<Self, CollisionError> {
        let name = shape.name();
        let (core, pose, margin) = match shape {
            Shape::Sphere { center, radius: r } => {
                finite(name, "center", &center)?;
                radius(name, r, false)?;
                (
                    Core::Ball(Ball::new(0.0)),
                    Pose::from_translation(to_glam(&center)),
                    r,
                )
            }
            Shape::Box {
                center,
                half_extents,
                rpy,
            } => {
                finite(name, "center", &center)?;
                finite(name, "half_extents", &half_extents)?;
                finite(name, "rpy", &Vector3::from(rpy))?;
                if let Some(axis) = half_extents.iter().position(|h| *h < 0.0) {
                    return Err(CollisionError::HalfExtent {
                        axis,
                        value: half_extents[axis],
                    });
                }
                let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(
                    rpy[0], rpy[1], rpy[2],
                ));
                let c = q.coords; // i, j, k, w
                (
                    Core::Cuboid(Cuboid::new(to_glam(&half_extents))),
                    Pose::from_parts(to_glam(&center), Rot3::from_xyzw(c.x, c.y, c.z, c.w)),
                    0.0,
                )
            }
            Shape::Capsule { a, b, radius: r } => {
                finite(name, "a", &a)?;
                finite(name, "b", &b)?;
                radius(name, r, false)?;
                let core = if a == b {
                    Core::Ball(Ball::new(0.0))
                } else {
                    Core::Segment(Segment::new(to_glam(&a), to_glam(&b)))
                };
                let pose = match core {
                    Core::Ball(_) => Pose::from_translation(to_glam(&a)),
                    _ => Pose::IDENTITY,
                };
                (core, pose, r)
            }
            Shape::Cylinder { a, b, radius: r } => {
                finite(name, "a", &a)?;
                finite(name, "b", &b)?;
                radius(name, r, true)?;
                let axis = b - a;
                let len = axis.norm();
                if len == 0.0 {
                    return Err(CollisionError::ZeroAxis);
                }
                // parry's cylinder is centred at its origin, along its local y axis.
                let rot = Rot3::from_rotation_arc(Vector::Y, to_glam(&(axis / len)));
                (
                    Core::Cylinder(Cylinder::new(0.5 * len, r)),
                    Pose::from_parts(to_glam(&(0.5 * (a + b))), rot),
                    0.0,
                )
            }
            Shape::HalfSpace { point, normal } => {
                finite(name, "point", &point)?;
                finite(name, "normal", &normal)?;
                let n = normal.norm();
                if n == 0.0 || !n.is_finite() {
                    return Err(CollisionError::ZeroNormal);
                }
                (
                    Core::HalfSpace(HalfSpace::new(to_glam(&(normal / n)))),
                    Pose::from_translation(to_glam(&point)),
                    0.0,
                )
            }
        };
        let mut o = Obstacle {
            shape,
            core,
            pose,
            margin,
            bounds: None,
            motion: Motion::Static,
        };
        if !matches!(o.core, Core::HalfSpace(_)) {
            let b = o.parry().compute_aabb(&o.pose);
            let m = Vector::splat(margin);
            o.bounds = Some((b.mins - m, b.maxs + m));
        }
        Ok(o)
    }

    /// The shape as given.
    #[must_use]
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The obstacle moving by `motion` from its placement as given.
    #[must_use]
    pub fn with_motion(mut self, motion: Motion) -> Self {
        self.motion = motion;
        self
    }

    /// How it moves.
    #[must_use]
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The obstacle placed at time `t` (s), static: its shape displaced by its motion
    /// there ([`Shape::displaced`]), checked again ([`Obstacle::new`]); a clone of it when
    /// it is static.
    pub fn at(&self, t: f64) -> Result<Obstacle, CollisionError> {
        match self.motion.displacement(t)? {
            None => Ok(self.clone()),
            Some((p, r)) => Obstacle::new(self.shape.displaced(&p, &r)),
        }
    }

    /// The core as a parry shape.
    pub(super) fn parry(&self) -> &dyn ParryShape {
        match &self.core {
            Core::Ball(s) => s,
            Core::Segment(s) => s,
            Core::Cuboid(s) => s,
            Core::Cylinder(s) => s,
            Core::HalfSpace(s) => s,
        }
    }
}
