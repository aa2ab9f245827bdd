//! `[robot] link_radii`, `[[obstacles]]`, `[collision]` and `[constraints] min_clearance`:
//! the collision check of a plan ([`ClearanceSettings`]), every error under its key and line.
//!
//! ```toml
//! [robot]
//! link_radii = [2, 2, 2, 2, 2]   # mm: O-S, S-A, A-E, E-W, W-TCP (default 2 each)
//!
//! [[obstacles]]                  # world frame, mm
//! shape = "sphere"
//! center = [30, 0, 20]
//! radius = 5
//!
//! [[obstacles]]
//! shape = "box"                  # or "capsule"/"cylinder" (a, b, radius), "half_space" (point, normal)
//! center = [0, 40, 0]
//! half_extents = [10, 5, 5]
//! rpy = [0, 0, 0.3]              # rad, optional (default 0)
//!
//! [[obstacles]]                  # moving: as given at the path's start, then
//! shape = "sphere"               # 2 mm/s along -y (any shape; optional angular_velocity,
//! center = [25, 20, 20]          # rad/s about its centre)
//! radius = 2
//! velocity = [0, -2, 0]
//!
//! [[obstacles]]                  # or one displacement [x, y, z, roll, pitch, yaw] (mm, rad)
//! shape = "capsule"              # per waypoint, interpolated as the path's poses are
//! a = [20, 0, 0]
//! b = [20, 0, 10]
//! radius = 1
//! poses = [[0, 0, 0, 0, 0, 0], [0, 5, 0, 0, 0, 0.5]]
//!
//! [collision]
//! ignore_pairs = [["O-S", "E-W"]]  # self-collision pairs not checked
//! # self_collision = true          # false: no self-collision check at all
//!
//! [constraints]
//! min_clearance = 1.0            # mm (default 0 when obstacles are given)
//! ```
//!
//! The check is on when `[[obstacles]]` or `min_clearance` is given; otherwise nothing is
//! computed and no output changes. A moving obstacle ([`Motion`]) is placed at each
//! sample's time; it needs the plan's path (its start time, its waypoints for `poses`) and
//! a time law the plan keeps (not `timing = "time_optimal"`, which retimes the samples
//! after planning).

use super::cfg;
use super::raw::RawConfig;
use super::robot::RobotSpec;
use crate::collision::{CollisionError, Link, LinkRadii, Motion, Obstacle, Scene, Shape};
use crate::error::{Error, Result};
use crate::resolver::ClearanceSettings;
use crate::trajectory::{Timing, Trajectory};
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::Path;

/// One `[[obstacles]]` table, as read: `shape` and the keys of that shape.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    /// `"sphere"`, `"box"`, `"capsule"`, `"cylinder"` or `"half_space"` (required).
    pub shape: Option<String>,
    /// Sphere, box: the centre, 3 numbers, mm.
    pub center: Option<Vec<f64>>,
    /// Sphere, capsule, cylinder: mm.
    pub radius: Option<f64>,
    /// Box: half its edge lengths, 3 numbers ≥ 0, mm.
    pub half_extents: Option<Vec<f64>>,
    /// Box: roll, pitch, yaw of its axes, rad (default 0).
    pub rpy: Option<Vec<f64>>,
    /// Capsule, cylinder: one end of the axis, mm.
    pub a: Option<Vec<f64>>,
    /// Capsule, cylinder: the other end, mm.
    pub b: Option<Vec<f64>>,
    /// Half-space: a point of its boundary plane, mm.
    pub point: Option<Vec<f64>>,
    /// Half-space: the outward normal (into free space), any length > 0.
    pub normal: Option<Vec<f64>>,
    /// Any shape, moving: its reference point's velocity, 3 numbers, mm/s.
    pub velocity: Option<Vec<f64>>,
    /// Any shape, moving: its angular velocity about its reference point, 3 numbers, rad/s.
    pub angular_velocity: Option<Vec<f64>>,
    /// Any shape, moving: its displacement `[x, y, z, roll, pitch, yaw]` (mm, rad) at each
    /// waypoint of the path, one per waypoint.
    pub poses: Option<Vec<Vec<f64>>>,
}

/// The path a moving obstacle moves along: its start time and time law, and its
/// trajectory when it has waypoints (not a CSV path's rows), which `poses` needs.
#[derive(Debug, Clone, Copy)]
pub struct ObstaclePath<'a> {
    /// The path's first time, s (a velocity's obstacle is as given there).
    pub start: f64,
    /// The path's time law.
    pub timing: Timing,
    /// The trajectory through the waypoints, `None` for a CSV path.
    pub waypoints: Option<&'a Trajectory>,
}

impl<'a> ObstaclePath<'a> {
    /// The path of a plan's trajectory; `waypoints`: whether its knots are waypoints.
    #[must_use]
    pub fn of(trajectory: &'a Trajectory, waypoints: bool) -> Self {
        ObstaclePath {
            start: trajectory.time_span().0,
            timing: trajectory.timing(),
            waypoints: waypoints.then_some(trajectory),
        }
    }
}

/// `[collision]`: the self-collision check.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCollision {
    /// Pairs of links (`"O-S"`, `"S-A"`, `"A-E"`, `"E-W"`, `"W-TCP"`) whose self-collision
    /// is not checked; only non-adjacent pairs are ever checked.
    pub ignore_pairs: Option<Vec<Vec<String>>>,
    /// `false`: no self-collision check (default `true`).
    pub self_collision: Option<bool>,
}

/// The keys each shape takes (besides `shape`), required unless marked optional.
fn keys_of(shape: &str) -> Option<&'static [&'static str]> {
    Some(match shape {
        "sphere" => &["center", "radius"],
        "box" => &["center", "half_extents", "rpy"],
        "capsule" | "cylinder" => &["a", "b", "radius"],
        "half_space" => &["point", "normal"],
        _ => return None,
    })
}

impl RawObstacle {
    /// The keys given, by name.
    fn given(&self) -> Vec<&'static str> {
        let mut out = Vec::new();
        let v = |b: bool, k: &'static str, out: &mut Vec<&'static str>| {
            if b {
                out.push(k);
            }
        };
        v(self.center.is_some(), "center", &mut out);
        v(self.radius.is_some(), "radius", &mut out);
        v(self.half_extents.is_some(), "half_extents", &mut out);
        v(self.rpy.is_some(), "rpy", &mut out);
        v(self.a.is_some(), "a", &mut out);
        v(self.b.is_some(), "b", &mut out);
        v(self.point.is_some(), "point", &mut out);
        v(self.normal.is_some(), "normal", &mut out);
        out
    }

    /// The checked obstacle, moving along `path` when it has motion keys; errors name
    /// `obstacles[i].<key>`.
    pub(crate) fn obstacle(&self, i: usize, path: Option<ObstaclePath>) -> Result<Obstacle> {
        let o = self.fixed(i)?;
        Ok(match self.motion(i, path)? {
            Some(m) => o.with_motion(m),
            None => o,
        })
    }

    /// The motion of `velocity`, `angular_velocity` or `poses` along `path` (`None` for a
    /// static obstacle).
    fn motion(&self, i: usize, path: Option<ObstaclePath>) -> Result<Option<Motion>> {
        let key = |k: &str| format!("obstacles[{i}].{k}");
        let first = match (&self.velocity, &self.angular_velocity, &self.poses) {
            (None, None, None) => return Ok(None),
            (_, _, Some(_)) if self.velocity.is_some() || self.angular_velocity.is_some() => {
                return Err(cfg(
                    key("poses"),
                    "give poses, or velocity (and angular_velocity), not both",
                ))
            }
            (_, _, Some(_)) => "poses",
            (Some(_), _, _) => "velocity",
            _ => "angular_velocity",
        };
        let Some(path) = path else {
            return Err(cfg(
                key(first),
                "a moving obstacle needs a plan's path (a config with [trajectory])",
            ));
        };
        if path.timing == Timing::TimeOptimal {
            return Err(cfg(
                key(first),
                "a moving obstacle is placed at the sample times, which trajectory.timing = \
                 \"time_optimal\" changes after planning: use \"as_given\" or \"rest_to_rest\"",
            ));
        }
        let err = |e: CollisionError| motion_error(i, e);
        if let Some(poses) = &self.poses {
            let Some(trajectory) = path.waypoints else {
                return Err(cfg(
                    key("poses"),
                    "a CSV path has rows, not waypoints: give velocity (and angular_velocity)",
                ));
            };
            let mut p = Vec::with_capacity(poses.len());
            for (k, v) in poses.iter().enumerate() {
                let six: [f64; 6] = v.as_slice().try_into().map_err(|_| {
                    cfg(
                        key(&format!("poses[{k}]")),
                        format!(
                            "expected 6 numbers (x, y, z mm, roll, pitch, yaw rad), got {}",
                            v.len()
                        ),
                    )
                })?;
                p.push(six);
            }
            return Motion::poses(trajectory, &p).map(Some).map_err(err);
        }
        let vec3 = |k: &str, v: &Option<Vec<f64>>| -> Result<nalgebra::Vector3<f64>> {
            match v {
                None => Ok(nalgebra::Vector3::zeros()),
                Some(v) if v.len() == 3 => Ok(nalgebra::Vector3::new(v[0], v[1], v[2])),
                Some(v) => Err(cfg(key(k), format!("expected 3 numbers, got {}", v.len()))),
            }
        };
        let linear = vec3("velocity", &self.velocity)?;
        let angular = vec3("angular_velocity", &self.angular_velocity)?;
        Motion::velocity(linear, angular, path.start)
            .map(Some)
            .map_err(err)
    }

    /// The obstacle as given (static); errors name `obstacles[i].<key>`.
    fn fixed(&self, i: usize) -> Result<Obstacle> {
        let key = |k: &str| format!("obstacles[{i}].{k}");
        let Some(shape) = self.shape.as_deref() else {
            return Err(cfg(
                format!("obstacles[{i}]"),
                "missing `shape`: sphere | box | capsule | cylinder | half_space",
            ));
        };
        let Some(allowed) = keys_of(shape) else {
            return Err(cfg(
                key("shape"),
                format!(
                    "unknown shape \"{shape}\": sphere | box | capsule | cylinder | half_space"
                ),
            ));
        };
        if let Some(k) = self.given().into_iter().find(|k| !allowed.contains(k)) {
            return Err(cfg(
                key(k),
                format!("not a key of a {shape} (it takes {})", allowed.join(", ")),
            ));
        }
        let vec3 = |k: &str, v: &Option<Vec<f64>>| -> Result<Vector3<f64>> {
            match v {
                None => Err(cfg(
                    format!("obstacles[{i}]"),
                    format!("a {shape} needs `{k}`"),
                )),
                Some(v) if v.len() == 3 => Ok(Vector3::new(v[0], v[1], v[2])),
                Some(v) => Err(cfg(key(k), format!("expected 3 numbers, got {}", v.len()))),
            }
        };
        let radius = || {
            self.radius.ok_or_else(|| {
                cfg(
                    format!("obstacles[{i}]"),
                    format!("a {shape} needs `radius`"),
                )
            })
        };
        let s = match shape {
            "sphere" => Shape::Sphere {
                center: vec3("center", &self.center)?,
                radius: radius()?,
            },
            "box" => {
                let rpy = match &self.rpy {
                    None => [0.0; 3],
                    Some(_) => vec3("rpy", &self.rpy)?.into(),
                };
                Shape::Box {
                    center: vec3("center", &self.center)?,
                    half_extents: vec3("half_extents", &self.half_extents)?,
                    rpy,
                }
            }
            "capsule" => Shape::Capsule {
                a: vec3("a", &self.a)?,
                b: vec3("b", &self.b)?,
                radius: radius()?,
            },
            "cylinder" => Shape::Cylinder {
                a: vec3("a", &self.a)?,
                b: vec3("b", &self.b)?,
                radius: radius()?,
            },
            _ => Shape::HalfSpace {
                point: vec3("point", &self.point)?,
                normal: vec3("normal", &self.normal)?,
            },
        };
        Obstacle::new(s).map_err(|e| obstacle_error(i, e))
    }
}

/// A shape's error under its `obstacles[i].*` key.
fn obstacle_error(i: usize, e: CollisionError) -> Error {
    let key = match &e {
        CollisionError::NotFinite { field, index, .. } => format!("{field}[{index}]"),
        CollisionError::Radius { .. } => "radius".into(),
        CollisionError::HalfExtent { axis, .. } => format!("half_extents[{axis}]"),
        CollisionError::ZeroNormal => "normal".into(),
        CollisionError::ZeroAxis => "b".into(),
        _ => String::new(),
    };
    let key = if key.is_empty() {
        format!("obstacles[{i}]")
    } else {
        format!("obstacles[{i}].{key}")
    };
    cfg(key, e.to_string())
}

/// A motion's error under its `obstacles[i].*` key.
fn motion_error(i: usize, e: CollisionError) -> Error {
    let key = match &e {
        CollisionError::MotionNotFinite {
            field: "poses",
            index,
            ..
        } => format!("poses[{}][{}]", index / 6, index % 6),
        CollisionError::MotionNotFinite { field, index, .. } => format!("{field}[{index}]"),
        _ => "poses".into(),
    };
    cfg(format!("obstacles[{i}].{key}"), e.to_string())
}

/// A link by its name (`O-S`, …).
fn link_named(name: &str) -> Option<Link> {
    Link::ALL.into_iter().find(|l| l.name() == name)
}

/// The link radii of a `[robot]` table: `link_radii` when given (errors name the key and
/// entry), else those of its URDF's `<collision>` geometry with `urdf = "file.urdf"` (the
/// default for the links it has none for; [`crate::urdf_import::CollisionImport`]), else
/// the default. `base_dir` resolves the URDF's path.
pub(super) fn link_radii_of(spec: &RobotSpec, base_dir: Option<&Path>) -> Result<LinkRadii> {
    let Some(v) = &spec.link_radii else {
        let Some(file) = &spec.urdf else {
            return Ok(LinkRadii::DEFAULT);
        };
        let path = super::trajectory::resolve_file(base_dir, file);
        let imp = crate::urdf_import::import_urdf_file(
            &path,
            spec.base_link.as_deref(),
            spec.tip_link.as_deref(),
        )
        .map_err(|e| cfg("robot.urdf", format!("{}: {e}", path.display())))?;
        return Ok(imp.collision.link_radii().unwrap_or(LinkRadii::DEFAULT));
    };
    let r: [f64; 5] = v.as_slice().try_into().map_err(|_| {
        cfg(
            "robot.link_radii",
            format!(
                "expected 5 numbers (O-S, S-A, A-E, E-W, W-TCP, mm), got {}",
                v.len()
            ),
        )
    })?;
    LinkRadii::try_new(r).map_err(|e| match e {
        CollisionError::LinkRadius { link, .. } => {
            cfg(format!("robot.link_radii[{}]", link.index()), e.to_string())
        }
        other => cfg("robot.link_radii", other.to_string()),
    })
}

impl RawConfig {
    /// The link radii of `[robot]` ([`link_radii_of`]), whether or not a collision check
    /// is configured.
    pub(super) fn link_radii(&self) -> Result<LinkRadii> {
        link_radii_of(&self.robot, self.base_dir.as_deref())
    }

    /// The collision check, when `[[obstacles]]` or `constraints.min_clearance` is given
    /// (`None` otherwise), from `[robot] link_radii`, `[[obstacles]]`, `[collision]` and
    /// `[constraints] min_clearance`; errors name the key (the Python `Arm.clearance`
    /// reads its obstacles through it). A moving obstacle is an error here: it needs the
    /// plan's path ([`RawConfig::validate`] gives it).
    pub fn clearance_settings(&self) -> Result<Option<ClearanceSettings>> {
        self.clearance_settings_on(None)
    }

    /// [`Self::clearance_settings`], moving obstacles along `path`.
    pub fn clearance_settings_on(
        &self,
        path: Option<ObstaclePath>,
    ) -> Result<Option<ClearanceSettings>> {
        self.clearance_settings_with(self.link_radii()?, path)
    }

    /// [`Self::clearance_settings_on`] with the link radii already read.
    pub(super) fn clearance_settings_with(
        &self,
        radii: LinkRadii,
        path: Option<ObstaclePath>,
    ) -> Result<Option<ClearanceSettings>> {
        let obstacles = self
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| o.obstacle(i, path))
            .collect::<Result<Vec<_>>>()?;
        let min = self.constraints.min_clearance;
        let (band, weight) = (self.constraints.clearance_band, self.weights.clearance);
        if obstacles.is_empty() && min.is_none() {
            return match (band, weight) {
                (Some(_), _) => Err(cfg(
                    "constraints.clearance_band",
                    "a clearance band needs [[obstacles]] or constraints.min_clearance",
                )),
                (None, Some(w)) if w != 0.0 => Err(cfg(
                    "weights.clearance",
                    "a clearance weight needs [[obstacles]] and constraints.clearance_band",
                )),
                _ => Ok(None),
            };
        }
        let mut scene = Scene::new(radii, obstacles);
        let c = &self.collision;
        if c.self_collision == Some(false) {
            scene = scene.without_self_collision();
        }
        let mut ignore = Vec::new();
        for (k, pair) in c.ignore_pairs.iter().flatten().enumerate() {
            let key = format!("collision.ignore_pairs[{k}]");
            let names = || {
                format!(
                    "expected two link names (O-S, S-A, A-E, E-W, W-TCP), got {:?}",
                    pair
                )
            };
            let [a, b] = pair.as_slice() else {
                return Err(cfg(key, names()));
            };
            let (Some(a), Some(b)) = (link_named(a), link_named(b)) else {
                return Err(cfg(key, names()));
            };
            if a.adjacent_or_same(b) {
                return Err(cfg(key, CollisionError::NotChecked { a, b }.to_string()));
            }
            ignore.push((a, b));
        }
        scene = scene
            .ignoring(&ignore)
            .map_err(|e| cfg("collision.ignore_pairs", e.to_string()))?;
        let min = min.unwrap_or(0.0);
        let settings = ClearanceSettings::new(scene, min).map_err(|e| match e {
            crate::resolver::ResolveError::InvalidSetting {
                value, expected, ..
            } => super::setting("constraints.min_clearance", value, &expected),
            other => cfg("constraints.min_clearance", other.to_string()),
        })?;
        let weight = weight.unwrap_or(0.0);
        if weight != 0.0 && band.is_none() {
            return Err(cfg(
                "weights.clearance",
                "a clearance weight needs constraints.clearance_band (mm)",
            ));
        }
        settings
            .with_soft_cost(band.unwrap_or(0.0), weight)
            .map(Some)
            .map_err(|e| match e {
                crate::resolver::ResolveError::InvalidSetting {
                    field,
                    value,
                    expected,
                    ..
                } => super::setting(
                    super::key_of_field(field).unwrap_or("weights.clearance"),
                    value,
                    &expected,
                ),
                other => cfg("weights.clearance", other.to_string()),
            })
    }
}
