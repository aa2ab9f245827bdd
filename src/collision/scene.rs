//! The scene (link radii, obstacles, self-collision pairs) and the clearance query.

use super::obstacle::{to_glam, to_nalgebra, Obstacle};
use super::{CollisionError, Link, LinkRadii, Skeleton};
use crate::joints::Joints;
use crate::robot::Robot;
use nalgebra::Vector3;
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::{self, ClosestPoints, Unsupported};
use parry3d_f64::shape::{Ball, HalfSpace, Segment, Shape as ParryShape};
use serde::Serialize;

/// A pair of shapes whose distance is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
pub enum Pair {
    /// A link and an obstacle.
    Obstacle {
        /// The link.
        link: Link,
        /// The obstacle's index in [`Scene::obstacles`].
        obstacle: usize,
    },
    /// Two non-adjacent links of the arm.
    SelfCollision {
        /// The first link (the lower in [`Link::ALL`]).
        a: Link,
        /// The second link.
        b: Link,
    },
}

impl std::fmt::Display for Pair {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Pair::Obstacle { link, obstacle } => write!(f, "{link}/obstacle {obstacle}"),
            Pair::SelfCollision { a, b } => write!(f, "{a}/{b}"),
        }
    }
}

/// The clearance of a configuration: the least signed distance over the checked pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Clearance {
    /// Signed distance between the two shapes' surfaces, mm: > 0 apart, 0 touching, < 0
    /// overlapping (minus the penetration depth).
    pub distance: f64,
    /// The pair that attains it (the first in [`Scene::pairs`] order among equal ones).
    pub pair: Pair,
    /// The witness points, world mm: on the link's surface, then on the obstacle's (or
    /// the second link's). Their distance is |`distance`|.
    pub witness: [Vector3<f64>; 2],
}

/// What is checked: the link radii, the obstacles and the self-collision pairs.
///
/// ```
/// use nalgebra::Vector3;
/// use redres::collision::{Link, LinkRadii, Obstacle, Pair, Scene, Shape};
/// use redres::{robot::Robot, Joints};
/// let table = Obstacle::new(Shape::HalfSpace {
///     point: Vector3::new(0.0, 0.0, -30.0),
///     normal: Vector3::z(),
/// })
/// .unwrap();
/// let scene = Scene::new(LinkRadii::DEFAULT, vec![table]);
/// let q = Joints::try_new([0.0; 7]).unwrap();
/// let c = scene.clearance_of(&Robot::paper(), &q).unwrap().unwrap();
/// // At q = 0, S-A-E runs along x at z = 10 and E-W points down to W at z = -10. The
/// // closest pair is O-S and A-E, 20 mm apart less two 2 mm radii.
/// assert_eq!(c.pair, Pair::SelfCollision { a: Link::BaseShoulder, b: Link::AElbow });
/// assert!((c.distance - 16.0).abs() < 1e-9);
/// // Without self-collision: W is 20 mm above the table, less its 2 mm radius.
/// let c = scene.without_self_collision().clearance_of(&Robot::paper(), &q).unwrap().unwrap();
/// assert!((c.distance - 18.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Scene {
    radii: LinkRadii,
    obstacles: Vec<Obstacle>,
    self_pairs: Vec<(Link, Link)>,
}

/// The contact query's prediction, mm: far beyond any arm (1e6 mm is the longest link).
const PREDICTION: f64 = 1e12;

/// An axis-aligned box, or `None` for an unbounded shape.
type Bounds = Option<(Vector, Vector)>;

/// A lower bound of the distance between two shapes in these boxes: the gap between the
/// boxes, or −∞ where they overlap (the shapes may then overlap by any depth).
fn lower_bound(a: &Bounds, b: &Bounds) -> f64 {
    let (Some((amin, amax)), Some((bmin, bmax))) = (a, b) else {
        return f64::NEG_INFINITY;
    };
    let gap = (*bmin - *amax).max(*amin - *bmax).max(Vector::ZERO);
    if gap == Vector::ZERO {
        f64::NEG_INFINITY
    } else {
        gap.length()
    }
}

/// One link's core (a segment, or a point where its ends coincide) and its bounds.
pub(super) struct LinkCore {
    segment: Segment,
    point: Ball,
    degenerate: bool,
    radius: f64,
    bounds: Bounds,
}

impl LinkCore {
    pub(super) fn new(s: &Skeleton, radii: &LinkRadii, link: Link) -> Self {
        let (a, b) = s.segment(link);
        let (a, b) = (to_glam(&a), to_glam(&b));
        let r = radii.get(link);
        let m = Vector::splat(r);
        LinkCore {
            segment: Segment::new(a, b),
            point: Ball::new(0.0),
            degenerate: a == b,
            radius: r,
            bounds: Some((a.min(b) - m, a.max(b) + m)),
        }
    }

    /// The core a–b (a point where a = b) inflated by `radius`: a region a link stays in.
    pub(super) fn region(a: Vector, b: Vector, radius: f64) -> Self {
        let m = Vector::splat(radius);
        LinkCore {
            segment: Segment::new(a, b),
            point: Ball::new(0.0),
            degenerate: a == b,
            radius,
            bounds: Some((a.min(b) - m, a.max(b) + m)),
        }
    }

    /// The core shape and its pose.
    fn shape(&self) -> (&dyn ParryShape, Pose) {
        if self.degenerate {
            (&self.point, Pose::from_translation(self.segment.a))
        } else {
            (&self.segment, Pose::IDENTITY)
        }
    }
}

/// The signed distance between core 1 inflated by `r1` and core 2 inflated by `r2`, with
/// witness points on the inflated surfaces; `None` where it exceeds `cutoff`.
fn signed(
    (g1, p1): (&dyn ParryShape, Pose),
    r1: f64,
    (g2, p2): (&dyn ParryShape, Pose),
    r2: f64,
    cutoff: f64,
) -> Result<Option<(f64, Vector, Vector)>, Unsupported> {
    let r = r1 + r2;
    let max_dist = if cutoff.is_finite() {
        (cutoff + r).max(0.0)
    } else {
        f64::MAX
    };
    match query::closest_points(&p1, g1, &p2, g2, max_dist)? {
        ClosestPoints::Disjoint => Ok(None),
        ClosestPoints::WithinMargin(w1, w2) => {
            let d = w1.distance(w2);
            if d > 0.0 {
                let n = (w2 - w1) / d;
                Ok(Some((d - r, w1 + n * r1, w2 - n * r2)))
            } else {
                Ok(Some((-r, w1, w2)))
            }
        }
        ClosestPoints::Intersecting => {
            // Overlapping cores: the penetration depth from the contact query; a
            // prediction far beyond any arm keeps it from returning no contact. A
            // half-space goes first: parry 0.31's support-map/half-space contact uses the
            // relative pose un-inverted (tests/collision.rs caught it: depths too shallow).
            let c = if g2.as_shape::<HalfSpace>().is_some() {
                query::contact(&p2, g2, &p1, g1, PREDICTION)?
                    .map(|c| (c.dist, c.point2, c.normal2, c.point1, c.normal1))
            } else {
                query::contact(&p1, g1, &p2, g2, PREDICTION)?
                    .map(|c| (c.dist, c.point1, c.normal1, c.point2, c.normal2))
            };
            let (d, w1, n1, w2, n2) = c.ok_or(Unsupported)?;
            Ok(Some((d.min(0.0) - r, w1 + n1 * r1, w2 + n2 * r2)))
        }
    }
}

impl Scene {
    /// A scene with these radii and obstacles, checking every pair of non-adjacent links
    /// for self-collision.
    #[must_use]
    pub fn new(radii: LinkRadii, obstacles: Vec<Obstacle>) -> Self {
        let mut self_pairs = Vec::new();
        for (i, &a) in Link::ALL.iter().enumerate() {
            for &b in Link::ALL.iter().skip(i + 2) {
                self_pairs.push((a, b));
            }
        }
        Scene {
            radii,
            obstacles,
            self_pairs,
        }
    }

    /// The scene without these self-collision pairs (in either order). A pair that is never
    /// checked (the same link twice, or adjacent links) is an error.
    pub fn ignoring(mut self, pairs: &[(Link, Link)]) -> Result<Self, CollisionError> {
        for &(a, b) in pairs {
            if a.adjacent_or_same(b) {
                return Err(CollisionError::NotChecked { a, b });
            }
            let key = (a.min(b), a.max(b));
            self.self_pairs.retain(|p| *p != key);
        }
        Ok(self)
    }

    /// The scene without self-collision checks.
    #[must_use]
    pub fn without_self_collision(mut self) -> Self {
        self.self_pairs.clear();
        self
    }

    /// Whether every obstacle is static ([`super::Motion::Static`]): the scene is the same
    /// at every time.
    #[must_use]
    pub fn is_static(&self) -> bool {
        self.obstacles.iter().all(|o| o.motion().is_static())
    }

    /// The scene at time `t` (s): each moving obstacle placed there ([`Obstacle::at`],
    /// static), the rest as they are. A static scene is itself (borrowed: the same
    /// numbers, no work).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use redres::collision::{LinkRadii, Motion, Obstacle, Scene, Shape};
    /// let ball = Obstacle::new(Shape::Sphere { center: Vector3::new(0.0, 0.0, 50.0), radius: 5.0 })
    ///     .unwrap()
    ///     .with_motion(Motion::velocity(Vector3::new(0.0, 0.0, -2.0), Vector3::zeros(), 0.0).unwrap());
    /// let scene = Scene::new(LinkRadii::DEFAULT, vec![ball]);
    /// let later = scene.at(10.0).unwrap();
    /// assert!(!scene.is_static() && later.is_static());
    /// let Shape::Sphere { center, .. } = *later.obstacles()[0].shape() else { unreachable!() };
    /// assert_eq!(center.z, 30.0);
    /// ```
    pub fn at(&self, t: f64) -> Result<std::borrow::Cow<'_, Scene>, CollisionError> {
        if self.is_static() {
            return Ok(std::borrow::Cow::Borrowed(self));
        }
        let obstacles = self
            .obstacles
            .iter()
            .map(|o| o.at(t))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(std::borrow::Cow::Owned(Scene {
            radii: self.radii,
            obstacles,
            self_pairs: self.self_pairs.clone(),
        }))
    }

    /// The link radii.
    #[must_use]
    pub fn radii(&self) -> &LinkRadii {
        &self.radii
    }

    /// The obstacles, in their order ([`Pair::Obstacle`] indexes them).
    #[must_use]
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The self-collision pairs checked, the lower link first.
    #[must_use]
    pub fn self_pairs(&self) -> &[(Link, Link)] {
        &self.self_pairs
    }

    /// Every pair checked, in order: each link (in [`Link::ALL`] order) with each obstacle,
    /// then the self-collision pairs.
    #[must_use]
    pub fn pairs(&self) -> Vec<Pair> {
        let mut out = Vec::with_capacity(5 * self.obstacles.len() + self.self_pairs.len());
        for link in Link::ALL {
            for obstacle in 0..self.obstacles.len() {
                out.push(Pair::Obstacle { link, obstacle });
            }
        }
        out.extend(
            self.self_pairs
                .iter()
                .map(|&(a, b)| Pair::SelfCollision { a, b }),
        );
        out
    }

    /// The clearance of `robot` at the user's joints `q` ([`Skeleton::of`], then
    /// [`Scene::clearance`]).
    pub fn clearance_of(
        &self,
        robot: &Robot,
        q: &Joints,
    ) -> Result<Option<Clearance>, CollisionError> {
        self.clearance(&Skeleton::of(robot, q)?)
    }

    /// The least signed distance over every checked pair, with its pair and witness
    /// points; `None` when nothing is checked (no obstacle, no self-collision pair).
    ///
    /// Far pairs are culled: each pair's lower bound is the gap between the two shapes'
    /// axis-aligned boxes; pairs are measured in the order of their bounds, and the query
    /// stops at the first bound above the least distance found. The result is the one of
    /// measuring every pair (ties go to the first pair in [`Scene::pairs`] order).
    pub fn clearance(&self, s: &Skeleton) -> Result<Option<Clearance>, CollisionError> {
        let links = Link::ALL.map(|l| LinkCore::new(s, &self.radii, l));
        let pairs = self.pairs();
        let mut order: Vec<(f64, usize)> = pairs
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let lb = match *p {
                    Pair::Obstacle { link, obstacle } => lower_bound(
                        &links[link.index()].bounds,
                        &self.obstacles[obstacle].bounds,
                    ),
                    Pair::SelfCollision { a, b } => {
                        lower_bound(&links[a.index()].bounds, &links[b.index()].bounds)
                    }
                };
                (lb, k)
            })
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut best: Option<(Clearance, usize)> = None;
        for (lb, k) in order {
            let cutoff = best.map_or(f64::INFINITY, |(c, _)| c.distance);
            if lb > cutoff {
                break;
            }
            let Some((d, w1, w2)) = self.measure(&links, pairs[k], cutoff)? else {
                continue;
            };
            let better = match best {
                None => true,
                Some((c, kb)) => d < c.distance || (d == c.distance && k < kb),
            };
            if better {
                let c = Clearance {
                    distance: d,
                    pair: pairs[k],
                    witness: [to_nalgebra(w1), to_nalgebra(w2)],
                };
                best = Some((c, k));
            }
        }
        Ok(best.map(|(c, _)| c))
    }

    /// A checked pair closer than `threshold` (mm), with its distance and witness points,
    /// or `None` when every pair is at least `threshold` apart: the question a candidate
    /// grid asks. Pairs are measured in the order of their lower bounds (then of
    /// [`Scene::pairs`]), each only within `threshold`, so a pair whose boxes are
    /// `threshold` apart costs no distance query; the pair returned is the first found
    /// below it in that order (not necessarily the closest).
    pub fn first_below(
        &self,
        s: &Skeleton,
        threshold: f64,
    ) -> Result<Option<Clearance>, CollisionError> {
        let links = Link::ALL.map(|l| LinkCore::new(s, &self.radii, l));
        let pairs = self.pairs();
        let mut order: Vec<(f64, usize)> = pairs
            .iter()
            .enumerate()
            .map(|(k, p)| (self.bound(&links, *p), k))
            .filter(|(lb, _)| !(*lb >= threshold))
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for (_, k) in order {
            if let Some((d, w1, w2)) = self.measure(&links, pairs[k], threshold)? {
                if d < threshold {
                    return Ok(Some(Clearance {
                        distance: d,
                        pair: pairs[k],
                        witness: [to_nalgebra(w1), to_nalgebra(w2)],
                    }));
                }
            }
        }
        Ok(None)
    }

    /// The lower bound of one pair's distance (the gap between the boxes).
    pub(super) fn bound(&self, links: &[LinkCore; 5], p: Pair) -> f64 {
        match p {
            Pair::Obstacle { link, obstacle } => lower_bound(
                &links[link.index()].bounds,
                &self.obstacles[obstacle].bounds,
            ),
            Pair::SelfCollision { a, b } => {
                lower_bound(&links[a.index()].bounds, &links[b.index()].bounds)
            }
        }
    }

    /// The signed distance of one pair (checked or not), with its witness points.
    pub fn distance(&self, s: &Skeleton, pair: Pair) -> Result<Clearance, CollisionError> {
        if let Pair::Obstacle { obstacle, .. } = pair {
            if obstacle >= self.obstacles.len() {
                return Err(CollisionError::NoSuchObstacle {
                    index: obstacle,
                    count: self.obstacles.len(),
                });
            }
        }
        let links = Link::ALL.map(|l| LinkCore::new(s, &self.radii, l));
        match self.measure(&links, pair, f64::INFINITY)? {
            Some((d, w1, w2)) => Ok(Clearance {
                distance: d,
                pair,
                witness: [to_nalgebra(w1), to_nalgebra(w2)],
            }),
            None => Err(CollisionError::Unsupported { pair }),
        }
    }

    /// The signed distance of one pair, `None` beyond `cutoff`.
    pub(super) fn measure(
        &self,
        links: &[LinkCore; 5],
        pair: Pair,
        cutoff: f64,
    ) -> Result<Option<(f64, Vector, Vector)>, CollisionError> {
        let unsupported = |_| CollisionError::Unsupported { pair };
        match pair {
            Pair::Obstacle { link, obstacle } => {
                let l = &links[link.index()];
                let o = &self.obstacles[obstacle];
                signed(l.shape(), l.radius, (o.parry(), o.pose), o.margin, cutoff)
                    .map_err(unsupported)
            }
            Pair::SelfCollision { a, b } => {
                let (la, lb) = (&links[a.index()], &links[b.index()]);
                signed(la.shape(), la.radius, lb.shape(), lb.radius, cutoff).map_err(unsupported)
            }
        }
    }
}
