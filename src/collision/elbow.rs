//! The candidate grid's question along one row from the row's own geometry: the elbow
//! side moves on circles, the rest stands still.
//!
//! Along a row (one pose, one branch, every φ of the grid) θ1 is fixed, so O, S, W and the
//! TCP stand still (to round-off), and the links O–S and W–TCP with them. Only A and E
//! move, in the plane through the joint-1 axis and W (the IK's plane P, [`crate::ik`]):
//! A = S + cos φ·P + sin φ·Q on the circle of radius |SA| about S (P = |SA|·SW/|SW|,
//! Q = k × P, k the normal of the plane), and E on the circle of radius |EW| about W, where
//! the triangle A–E–W closes, on the row's side of A–W. Both are a few flops from φ: no IK,
//! no FK ([`ElbowSweep::start_row`] computes them for the whole row, and checks them
//! against the skeleton of one candidate).
//!
//! Then, per row:
//! - a pair whose regions cannot come within the threshold for any φ is left out
//!   ([`near_pairs`]: S–A stays in the ball of radius |SA| about S, E–W in the ball of
//!   radius |EW| about W, A–E in the capsule of radius max(|SA|, |EW|) about S–W);
//! - the others are measured from the closed-form points (capsule–capsule and
//!   capsule–sphere: [`segment_distance`]; other obstacles by parry), and a measurement
//!   holds, clear or below, while the pair's links have moved less than its slack: each
//!   point of a segment moves by at most the larger move of its ends, and the moves are
//!   summed along the row (prefix sums), so the next candidate that needs a measurement is
//!   found by bisection, not by visiting the ones in between;
//! - a distance within the margin of the threshold (the closed-form points are within
//!   ~10⁻⁹ mm of the FK's, [`MARGIN`]) is decided by [`Scene::first_below`] on the
//!   candidate's own skeleton (the caller's FK), as before.
//!
//! So each cell is [`crate::resolver::candidates::Cell::Collision`] exactly where
//! [`Scene::first_below`] on its skeleton finds a pair (tested below against it on random
//! rows, obstacles and robots). The pair recorded is one below the minimum, with its
//! distance from the closed-form points plus the margin (or, decided by an earlier
//! measurement, that distance plus how far the links can have moved since): an upper
//! bound of its distance, below the minimum.
//!
//! Measured on the bench's Case 3 grid (BENCHMARKS.md, 2026-12-25): see the dated section.

use super::obstacle::{to_glam, Core};
use super::scene::LinkCore;
use super::{CollisionError, Link, Pair, Scene, Skeleton};
use parry3d_f64::math::Vector;

/// The round-off margin a closed-form distance must clear the threshold by, mm (plus
/// 10⁻¹⁰ of the arm's length). The closed-form points and the FK's differ by ~10⁻¹³ mm
/// (up to ~10⁻⁹ where the triangle is nearly flat: such candidates go to the FK,
/// [`FLAT`]); the segment distance of nearly parallel segments is within L·√ε ≈ 5·10⁻⁷ mm
/// of the exact one at worst (L = 30 mm), parry's too: 10⁻⁵ mm covers both.
const MARGIN: f64 = 1e-5;

/// A triangle A–E–W flatter than this (sin² of its angle at A) is left to the FK: the
/// elbow's position is ill-conditioned there (its error grows as 1/sin).
const FLAT: f64 = 1e-6;

/// The distance between the segments p1–q1 and p2–q2 (each may be a point), mm: the
/// closest points of Ericson's Real-Time Collision Detection, §5.1.9.
///
/// Hand-written (issue 22 allows a capsule–capsule kernel where a benchmark shows it
/// wins): parry's `closest_points` through its shape dispatch is what the row check
/// measured before; this one inlines into the row loop (the dated BENCHMARKS.md section).
#[inline]
pub(super) fn segment_distance(p1: Vector, q1: Vector, p2: Vector, q2: Vector) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let (s, t) = if a <= 0.0 && e <= 0.0 {
        (0.0, 0.0)
    } else if a <= 0.0 {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= 0.0 {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = (b * s + f) / e;
            if t < 0.0 {
                ((-c / a).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((b - c) / a).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).length()
}

/// The pairs (indices into `pairs`) that some candidate of the row with skeleton `s` can
/// bring below `bar`, into `out`: O, S, W and the TCP fixed, A within `lens[0]` (|SA|) of
/// S and E within `lens[2]` (|EW|) of W (module docs).
pub(super) fn near_pairs(
    scene: &Scene,
    pairs: &[Pair],
    lens: [f64; 3],
    s: &Skeleton,
    bar: f64,
    out: &mut Vec<usize>,
) -> Result<(), CollisionError> {
    out.clear();
    let p = s.points().map(|v| to_glam(&v));
    let r = scene.radii();
    let (sa, ew) = (lens[0], lens[2]);
    let regions = [
        LinkCore::region(p[0], p[1], r.get(Link::BaseShoulder)),
        LinkCore::region(p[1], p[1], r.get(Link::ShoulderA) + sa),
        LinkCore::region(p[1], p[4], r.get(Link::AElbow) + sa.max(ew)),
        LinkCore::region(p[4], p[4], r.get(Link::ElbowWrist) + ew),
        LinkCore::region(p[4], p[5], r.get(Link::WristTcp)),
    ];
    for (k, pair) in pairs.iter().enumerate() {
        let near = !(scene.bound(&regions, *pair) >= bar)
            && scene
                .measure(&regions, *pair, bar)?
                .is_some_and(|(d, _, _)| !(d >= bar));
        if near {
            out.push(k);
        }
    }
    Ok(())
}

/// How one pair is measured from the row's points.
#[derive(Debug, Clone, Copy)]
enum Kernel {
    /// Two links: their segments.
    Links(usize, usize),
    /// A link and a ball or capsule obstacle (its core segment p–q, a point where p = q,
    /// and its radius): the segment distance, less both radii.
    Capsule(usize, Vector, Vector, f64),
    /// A link and another obstacle: parry on the link's segment.
    Parry,
}

/// A measurement that holds: the pair, where it was taken, its distance, and the first
/// candidate it no longer covers.
#[derive(Debug, Clone, Copy)]
struct Held {
    pair: usize,
    at: usize,
    distance: f64,
    until: usize,
}

/// A and E in the row's plane (S at the origin, W at (|SW|, 0); `lens` = |SA|, |AE|,
/// |EW|, |SW|) at the candidate with cos φ and sin φ, E on `side` of A–W, and whether they
/// are good: the triangle A–E–W closes and is not nearly flat ([`FLAT`]), every number
/// finite. Branch-free, so that [`ElbowSweep::start_row`]'s loop over a row runs on
/// vectors.
#[inline(always)]
fn closed_form(cos: f64, sin: f64, side: f64, lens: [f64; 4]) -> (bool, [f64; 4]) {
    let [sa, ae, ew, len] = lens;
    let (d3, d4) = (ae * ae, ew * ew);
    let (ax, ay) = (sa * cos, sa * sin);
    // A→W, and its normal in the plane (k × (A→W)).
    let (wx, wy) = (len - ax, -ay);
    let m2 = wx * wx + wy * wy;
    let k_tri = 0.5 * (d3 + m2 - d4);
    let disc = d3 * m2 - k_tri * k_tri;
    let inv = 1.0 / m2;
    let along = k_tri * inv;
    let across = side * disc.max(0.0).sqrt() * inv;
    let ex = ax + wx * along - wy * across;
    let ey = ay + wy * along + wx * across;
    let good = m2 > 0.0 && disc >= FLAT * d3 * m2 && (ax + ay + ex + ey).is_finite();
    (good, [ax, ay, ex, ey])
}

/// One row's check from its closed-form points (module docs). Nominal robots only: a
/// robot with a true chain has no such points ([`crate::collision::Reach::of`] is `None`).
pub(crate) struct ElbowSweep<'a> {
    scene: &'a Scene,
    pairs: Vec<Pair>,
    /// Per pair: its links and how it is measured.
    links: Vec<(usize, Option<usize>)>,
    kernels: Vec<Kernel>,
    radii: [f64; 5],
    /// |SA|, |AE|, |EW|, mm.
    lens: [f64; 3],
    /// cos φ and sin φ of the grid.
    cos: Vec<f64>,
    sin: Vec<f64>,
    margin: f64,
    // The row.
    threshold: f64,
    /// O, S, W, TCP.
    fixed: [Vector; 4],
    /// The row's plane: the unit vectors u along S→W and v = k × u (k its normal).
    plane: [Vector; 2],
    /// A and E of each candidate in the plane's coordinates about S (A = S + a_u·u +
    /// a_v·v), side by side (the loop of [`Self::start_row`] runs on vectors).
    au: Vec<f64>,
    av: Vec<f64>,
    eu: Vec<f64>,
    ev: Vec<f64>,
    /// Whether the closed-form points of a candidate are good (else its FK decides).
    ok: Vec<bool>,
    /// How far A and E move from the candidate before to each (0 across a bad one).
    steps: [Vec<f64>; 2],
    /// Per moving link (S–A, A–E, E–W), the prefix sums of how far it can move from
    /// candidate to candidate (0 at the first).
    cum: [Vec<f64>; 3],
    /// Per candidate, the first candidate after it whose points are not good (or M).
    end: Vec<usize>,
    active: Vec<usize>,
    /// Per pair, the first candidate its last clear measurement does not cover.
    until: Vec<usize>,
    /// The least of `until` over the active pairs: before it every pair holds clear.
    next: usize,
    below: Option<Held>,
}

impl<'a> ElbowSweep<'a> {
    /// The sweep of `scene` over the grid `phis` for an arm with links |SA|, |AE|, |EW| =
    /// `lens` (mm) and the longest chain `scale` (mm, for the margin).
    pub(crate) fn new(scene: &'a Scene, phis: &[f64], lens: [f64; 3], scale: f64) -> Self {
        let pairs = scene.pairs();
        let links = pairs
            .iter()
            .map(|p| match *p {
                Pair::Obstacle { link, .. } => (link.index(), None),
                Pair::SelfCollision { a, b } => (a.index(), Some(b.index())),
            })
            .collect();
        let kernels = pairs
            .iter()
            .map(|p| match *p {
                Pair::SelfCollision { a, b } => Kernel::Links(a.index(), b.index()),
                Pair::Obstacle { link, obstacle } => {
                    let o = &scene.obstacles()[obstacle];
                    match o.core {
                        Core::Ball(_) => {
                            let c = o.pose.translation;
                            Kernel::Capsule(link.index(), c, c, o.margin)
                        }
                        Core::Segment(s) => Kernel::Capsule(link.index(), s.a, s.b, o.margin),
                        _ => Kernel::Parry,
                    }
                }
            })
            .collect();
        let m = phis.len();
        ElbowSweep {
            scene,
            links,
            kernels,
            radii: scene.radii().to_array(),
            lens,
            cos: phis.iter().map(|p| p.cos()).collect(),
            sin: phis.iter().map(|p| p.sin()).collect(),
            margin: MARGIN + 1e-10 * scale,
            threshold: 0.0,
            fixed: [Vector::ZERO; 4],
            plane: [Vector::ZERO; 2],
            au: vec![0.0; m],
            av: vec![0.0; m],
            eu: vec![0.0; m],
            ev: vec![0.0; m],
            ok: vec![false; m],
            steps: std::array::from_fn(|_| vec![0.0; m]),
            cum: std::array::from_fn(|_| vec![0.0; m]),
            end: vec![m; m],
            active: Vec::with_capacity(pairs.len()),
            until: vec![0; pairs.len()],
            next: 0,
            below: None,
            pairs,
        }
    }

    /// Start a row: `s` the skeleton of candidate `first`, `axis` the joint-1 axis (world,
    /// unit), `threshold` the minimum clearance. The closed-form points of every candidate
    /// from `first` on, checked against `s` at `first`; `false` (use another check) where
    /// they do not match it to 10⁻⁷ mm plus 10⁻¹² of the arm's length (a geometry these
    /// points do not describe).
    pub(crate) fn start_row(
        &mut self,
        s: &Skeleton,
        first: usize,
        axis: Vector,
        threshold: f64,
    ) -> Result<bool, CollisionError> {
        let p = s.points().map(|v| to_glam(&v));
        let (o, sh, w, tcp) = (p[0], p[1], p[4], p[5]);
        self.fixed = [o, sh, w, tcp];
        self.threshold = threshold;
        self.below = None;
        self.until.fill(0);
        near_pairs(
            self.scene,
            &self.pairs,
            self.lens,
            s,
            threshold + self.margin,
            &mut self.active,
        )?;
        self.next = 0;
        let [sa, ae, ew] = self.lens;
        let sw = w - sh;
        let k = (w - o).cross(axis).normalize_or_zero();
        let len = sw.length();
        if !(len > 0.0) || k == Vector::ZERO || first >= self.ok.len() {
            return Ok(false);
        }
        // In the plane: S at the origin, W at (|SW|, 0), A on the circle of radius |SA|,
        // E where the triangle A–E–W closes on the row's side.
        let u = sw / len;
        let v = k.cross(u);
        self.plane = [u, v];
        let tol = 1e-7 + 1e-12 * (sa + ae + ew + len);
        let to_world = |x: f64, y: f64| sh + u * x + v * y;
        let (a0, e0) = (p[2], p[3]);
        let side = [1.0, -1.0].into_iter().find(|&side| {
            let (ok, [ax, ay, ex, ey]) =
                closed_form(self.cos[first], self.sin[first], side, [sa, ae, ew, len]);
            ok && (to_world(ax, ay) - a0).length() <= tol && (to_world(ex, ey) - e0).length() <= tol
        });
        let Some(side) = side else {
            return Ok(false);
        };
        let m = self.ok.len();
        let r = first..m;
        let (cos, sin) = (&self.cos[r.clone()], &self.sin[r.clone()]);
        let (au, av) = (&mut self.au[r.clone()], &mut self.av[r.clone()]);
        let (eu, ev) = (&mut self.eu[r.clone()], &mut self.ev[r.clone()]);
        let ok = &mut self.ok[r.clone()];
        for i in 0..cos.len() {
            let (good, [ax, ay, ex, ey]) = closed_form(cos[i], sin[i], side, [sa, ae, ew, len]);
            (au[i], av[i], eu[i], ev[i], ok[i]) = (ax, ay, ex, ey, good);
        }
        // The moves from candidate to candidate (lengths in the plane are the world's),
        // then their sums; a run ends at a bad candidate. (Every slice cut to the row's
        // length n: the loops run without bounds checks.)
        let n = m - first;
        let ok = &self.ok[first..][..n];
        let (au, av) = (&self.au[first..][..n], &self.av[first..][..n]);
        let (eu, ev) = (&self.eu[first..][..n], &self.ev[first..][..n]);
        let [da, de] = &mut self.steps;
        let (da, de) = (&mut da[first..][..n], &mut de[first..][..n]);
        da[0] = 0.0;
        de[0] = 0.0;
        for i in 1..n {
            let both = ok[i] && ok[i - 1];
            let (ax, ay) = (au[i] - au[i - 1], av[i] - av[i - 1]);
            let (ex, ey) = (eu[i] - eu[i - 1], ev[i] - ev[i - 1]);
            da[i] = if both {
                (ax * ax + ay * ay).sqrt()
            } else {
                0.0
            };
            de[i] = if both {
                (ex * ex + ey * ey).sqrt()
            } else {
                0.0
            };
        }
        let end = &mut self.end[first..][..n];
        let mut next = m;
        for i in (0..n).rev() {
            end[i] = next;
            if !ok[i] {
                next = first + i;
            }
        }
        let [c0, c1, c2] = &mut self.cum;
        let (c0, c1, c2) = (
            &mut c0[first..][..n],
            &mut c1[first..][..n],
            &mut c2[first..][..n],
        );
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for i in 0..n {
            s0 += da[i];
            s1 += da[i].max(de[i]);
            s2 += de[i];
            (c0[i], c1[i], c2[i]) = (s0, s1, s2);
        }
        Ok(true)
    }

    /// How far pair `p`'s links can have moved from candidate `j` to `k` (same run).
    #[inline]
    fn moved(&self, p: usize, j: usize, k: usize) -> f64 {
        let (a, b) = self.links[p];
        let link = |l: usize| {
            if (1..=3).contains(&l) {
                self.cum[l - 1][k] - self.cum[l - 1][j]
            } else {
                0.0
            }
        };
        link(a) + b.map_or(0.0, link)
    }

    /// The first candidate after `j` where pair `p` can have moved by `slack` (at most the
    /// end of `j`'s run).
    fn holds_until(&self, p: usize, j: usize, slack: f64) -> usize {
        let end = self.end[j];
        let (mut lo, mut hi) = (j + 1, end);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.moved(p, j, mid) >= slack {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        lo
    }

    /// The segment of link `l` at candidate `k`.
    #[inline]
    fn segment(&self, l: usize, k: usize) -> (Vector, Vector) {
        let [o, s, w, tcp] = self.fixed;
        let [u, v] = self.plane;
        let a = || s + u * self.au[k] + v * self.av[k];
        let e = || s + u * self.eu[k] + v * self.ev[k];
        match l {
            0 => (o, s),
            1 => (s, a()),
            2 => (a(), e()),
            3 => (e(), w),
            _ => (w, tcp),
        }
    }

    /// Pair `p`'s signed distance at candidate `k` from the closed-form points.
    fn distance(&self, p: usize, k: usize) -> Result<f64, CollisionError> {
        Ok(match self.kernels[p] {
            Kernel::Links(a, b) => {
                let ((p1, q1), (p2, q2)) = (self.segment(a, k), self.segment(b, k));
                segment_distance(p1, q1, p2, q2) - self.radii[a] - self.radii[b]
            }
            Kernel::Capsule(l, c1, c2, radius) => {
                let (p1, q1) = self.segment(l, k);
                segment_distance(p1, q1, c1, c2) - self.radii[l] - radius
            }
            Kernel::Parry => {
                let links: [LinkCore; 5] = std::array::from_fn(|l| {
                    let (a, b) = self.segment(l, k);
                    LinkCore::region(a, b, self.radii[l])
                });
                self.scene
                    .measure(&links, self.pairs[p], f64::INFINITY)?
                    .map_or(f64::NAN, |(d, _, _)| d)
            }
        })
    }

    /// The row's check from candidate `first` on ([`Self::start_row`]'s): each cell of
    /// `cells` that is `admissible` and has a pair below the threshold becomes
    /// `collision`, and `mark(k, pair, bound)` gets its pair (an index into
    /// [`Scene::pairs`]) and bound (`skeleton(k)`: candidate k's skeleton, where the FK
    /// decides). Whether some admissible cell is clear.
    ///
    /// The grid's question at each candidate in increasing order (the same answers as
    /// [`Scene::first_below`] on the candidate's skeleton), its two common answers written in
    /// place: returned one by one through its `Result`, the answers cost more than the
    /// check (store-forwarding stalls on the copies, `perf annotate`, BENCHMARKS.md
    /// 2026-12-25 "Row check, second pass").
    pub(crate) fn check_row<C: Copy + PartialEq>(
        &mut self,
        first: usize,
        (cells, admissible, collision): (&mut [C], C, C),
        mut mark: impl FnMut(usize, usize, f64),
        mut skeleton: impl FnMut(usize) -> Result<Skeleton, CollisionError>,
    ) -> Result<bool, CollisionError> {
        let mut free = false;
        let m = cells.len().min(self.ok.len());
        for k in first..m {
            if cells[k] != admissible {
                continue;
            }
            if self.ok[k] {
                match self.below {
                    Some(h) if k < h.until && k > h.at => {
                        let u = h.distance + self.moved(h.pair, h.at, k) + self.margin;
                        cells[k] = collision;
                        mark(k, h.pair, u);
                        continue;
                    }
                    None if k < self.next => {
                        free = true;
                        continue;
                    }
                    _ => {}
                }
            }
            match self.measure_at(k, || skeleton(k))? {
                Some((p, d)) => {
                    cells[k] = collision;
                    mark(k, p, d);
                }
                None => free = true,
            }
        }
        Ok(free)
    }

    /// The question at candidate `k` where a pair must be measured (or the FK decides): a
    /// pair (an index into [`Scene::pairs`]) below the threshold and an upper bound of its
    /// distance, below the threshold, or `None` when every pair is at least the threshold
    /// apart.
    fn measure_at(
        &mut self,
        k: usize,
        skeleton: impl FnOnce() -> Result<Skeleton, CollisionError>,
    ) -> Result<Option<(usize, f64)>, CollisionError> {
        if !self.ok.get(k).copied().unwrap_or(false) {
            return self.exact(&skeleton()?);
        }
        if let Some(h) = self.below {
            if k < h.until && k > h.at {
                let u = h.distance + self.moved(h.pair, h.at, k) + self.margin;
                return Ok(Some((h.pair, u)));
            }
            self.below = None;
        }
        let (hi, lo) = (self.threshold + self.margin, self.threshold - self.margin);
        let mut unsure = false;
        for i in 0..self.active.len() {
            let p = self.active[i];
            if self.until[p] > k {
                continue;
            }
            let d = self.distance(p, k)?;
            if d >= hi {
                self.until[p] = self.holds_until(p, k, d - hi);
            } else if d < lo {
                if matches!(self.kernels[p], Kernel::Parry) && d < 0.0 {
                    // The cores overlap: parry's penetration depth (GJK/EPA) is not
                    // continuous in the points (the test below caught a box's at the
                    // same candidate, 10⁻¹⁴ mm apart, differing by 0.57 mm): no bound
                    // from it; the candidate's own skeleton decides.
                    return self.exact(&skeleton()?);
                }
                self.below = Some(Held {
                    pair: p,
                    at: k,
                    distance: d,
                    until: self.holds_until(p, k, lo - d),
                });
                return Ok(Some((p, d + self.margin)));
            } else {
                unsure = true;
            }
        }
        // Every pair measured or held: the first candidate some pair must be measured at.
        self.next = self
            .active
            .iter()
            .map(|&p| self.until[p])
            .min()
            .unwrap_or(usize::MAX);
        if unsure {
            return self.exact(&skeleton()?);
        }
        Ok(None)
    }

    /// [`Scene::first_below`] on a candidate's own skeleton: its pair (an index into
    /// [`Scene::pairs`]) and distance.
    fn exact(&self, s: &Skeleton) -> Result<Option<(usize, f64)>, CollisionError> {
        let Some(c) = self.scene.first_below(s, self.threshold)? else {
            return Ok(None);
        };
        let p = self.pairs.iter().position(|p| *p == c.pair);
        Ok(Some((
            p.ok_or(CollisionError::Unsupported { pair: c.pair })?,
            c.distance,
        )))
    }
}

/// The segment distance against parry's, and the sweep against [`Scene::first_below`]
/// over rows of random poses with random obstacles near the arm.
#[cfg(test)]
mod tests {
    use super::{segment_distance, ElbowSweep};
    use crate::collision::obstacle::to_glam;
    use crate::collision::tests::{random_row, robots, RandomRow};
    use crate::collision::{CollisionError, Pair, Reach, Skeleton};
    use crate::joints::Joints;
    use parry3d_f64::math::{Pose as PPose, Vector};
    use parry3d_f64::query;
    use parry3d_f64::shape::Segment;
    use rand::{Rng, SeedableRng};
    use std::f64::consts::PI;

    impl ElbowSweep<'_> {
        /// The grid's question at candidate `k` of the row (in increasing order, each at most
        /// once): a pair below the threshold and an upper bound of its distance, below the
        /// threshold, or `None` when every pair is at least the threshold apart — the same
        /// `None`s as [`Scene::first_below`] on the candidate's skeleton (`skeleton`, computed
        /// only where the closed-form points do not decide).
        pub(crate) fn first_below(
            &mut self,
            k: usize,
            skeleton: impl FnOnce() -> Result<Skeleton, CollisionError>,
        ) -> Result<Option<(Pair, f64)>, CollisionError> {
            // The two answers most candidates get, inlined into the caller's loop: a held
            // measurement below, or every pair held clear (`next`: before it, every pair's
            // `until` is ahead, and the points are good, every hold ending at a run's end).
            if self.ok.get(k) == Some(&true) {
                match self.below {
                    Some(h) if k < h.until && k > h.at => {
                        let u = h.distance + self.moved(h.pair, h.at, k) + self.margin;
                        return Ok(Some((self.pairs[h.pair], u)));
                    }
                    None if k < self.next => return Ok(None),
                    _ => {}
                }
            }
            Ok(self
                .measure_at(k, skeleton)?
                .map(|(p, d)| (self.pairs[p], d)))
        }
    }

    #[test]
    fn segment_distance_agrees_with_parry_also_nearly_parallel_and_degenerate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut worst = 0.0f64;
        for i in 0..20000 {
            let mut v = || {
                Vector::new(
                    rng.gen_range(-30.0..30.0),
                    rng.gen_range(-30.0..30.0),
                    rng.gen_range(-30.0..30.0),
                )
            };
            let (p1, q1) = (v(), v());
            let (mut p2, mut q2) = (v(), v());
            match i % 4 {
                // Nearly parallel, nearly touching.
                1 => {
                    let off = Vector::new(1e-9, 2e-9, -1e-9) * (i as f64).sin();
                    p2 = p1 + off + Vector::splat(1e-3);
                    q2 = q1 + off * 3.0 + Vector::splat(1e-3);
                }
                // A point.
                2 => q2 = p2,
                // Collinear, overlapping.
                3 => {
                    p2 = p1 + (q1 - p1) * 0.3;
                    q2 = p1 + (q1 - p1) * 1.7;
                }
                _ => {}
            }
            let ours = segment_distance(p1, q1, p2, q2);
            let theirs = if p2 == q2 {
                let ball = parry3d_f64::shape::Ball::new(0.0);
                query::distance(
                    &PPose::IDENTITY,
                    &Segment::new(p1, q1),
                    &PPose::from_translation(p2),
                    &ball,
                )
                .unwrap()
                .distance
            } else {
                query::distance(
                    &PPose::IDENTITY,
                    &Segment::new(p1, q1),
                    &PPose::IDENTITY,
                    &Segment::new(p2, q2),
                )
                .unwrap()
                .distance
            };
            worst = worst.max((ours - theirs).abs());
        }
        // Far inside the sweep's margin (10⁻⁵ mm).
        assert!(worst < 1e-6, "worst difference {worst}");
    }

    #[test]
    fn the_elbow_sweep_gives_first_below_s_answers() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut rows, mut started, mut candidates, mut measured, mut below) = (0, 0, 0, 0, 0);
        let m = 720;
        let phis: Vec<f64> = (0..m)
            .map(|k| -PI + (k as f64 + 0.5) * (2.0 * PI / m as f64))
            .collect();
        for robot in robots() {
            let reach = Reach::of(&robot).unwrap();
            let axis = robot.base().rotation().column(2).into_owned();
            for _ in 0..40 {
                let Some(RandomRow {
                    prob,
                    scene,
                    threshold,
                    branch,
                }) = random_row(&mut rng, &robot)
                else {
                    continue;
                };
                let mut sweep = ElbowSweep::new(&scene, &phis, reach.lens(), reach.scale());
                let joints: Vec<Option<[f64; 7]>> = phis
                    .iter()
                    .map(|&phi| prob.solve(phi, branch).ok().map(|s| s.joints.to_array()))
                    .collect();
                let sk =
                    |q: &[f64; 7]| Skeleton::of(&robot, &robot.to_user(&Joints::new_unchecked(*q)));
                let Some(first) = joints.iter().position(Option::is_some) else {
                    continue;
                };
                rows += 1;
                let s0 = sk(&joints[first].unwrap()).unwrap();
                if !sweep
                    .start_row(&s0, first, to_glam(&axis), threshold)
                    .unwrap()
                {
                    continue;
                }
                started += 1;
                // The row loop too, on cells (1 admissible, 2 collision, 0 other; every
                // seventh candidate left out as if another check had excluded it).
                let mut row = ElbowSweep::new(&scene, &phis, reach.lens(), reach.scale());
                assert!(row
                    .start_row(&s0, first, to_glam(&axis), threshold)
                    .unwrap());
                let mut cells: Vec<u8> = (0..m)
                    .map(|k| u8::from(joints[k].is_some() && k % 7 != 3))
                    .collect();
                let mut marks = vec![None; m];
                let free = row
                    .check_row(
                        first,
                        (&mut cells[..], 1u8, 2u8),
                        |k, p, u| marks[k] = Some((p, u)),
                        |k| sk(&joints[k].unwrap()),
                    )
                    .unwrap();
                let mut any_free = false;
                for (k, q) in joints.iter().enumerate().skip(first) {
                    let Some(q) = q else { continue };
                    let want = scene.first_below(&sk(q).unwrap(), threshold).unwrap();
                    if k % 7 != 3 {
                        assert_eq!(cells[k] == 2, want.is_some(), "row loop, phi {}", phis[k]);
                        assert_eq!(marks[k].is_some(), want.is_some());
                        if let Some((p, u)) = marks[k] {
                            let pair = scene.pairs()[p];
                            let d = scene.distance(&sk(q).unwrap(), pair).unwrap().distance;
                            assert!(d <= u && u < threshold, "row loop {pair}: {d} > {u}");
                        }
                        any_free |= want.is_none();
                    } else {
                        assert_eq!(cells[k], 0);
                    }
                    let mut called = false;
                    let got = sweep
                        .first_below(k, || {
                            called = true;
                            sk(q)
                        })
                        .unwrap();
                    let bits = |c: Option<(Pair, f64)>| c.map(|(p, d)| (p, d.to_bits()));
                    if called {
                        assert_eq!(bits(got), bits(want.map(|c| (c.pair, c.distance))));
                    } else {
                        assert_eq!(got.is_some(), want.is_some(), "phi {}", phis[k]);
                        if let Some((pair, u)) = got {
                            // A true upper bound, below the threshold.
                            let d = scene.distance(&sk(q).unwrap(), pair).unwrap().distance;
                            assert!(d <= u && u < threshold, "{pair}: {d} > {u}");
                        }
                    }
                    candidates += 1;
                    measured += usize::from(called);
                    below += usize::from(want.is_some());
                }
                assert_eq!(free, any_free);
            }
        }
        println!("{rows} rows ({started} by the elbow), {candidates} candidates, {measured} by the FK, {below} below");
        assert!(10 * started >= 9 * rows, "{started} of {rows} rows");
        assert!(
            below > 1000 && candidates - below > 1000,
            "{below} of {candidates}"
        );
        // Not vacuous: most candidates are decided by the closed-form points (the random
        // boxes and cylinders overlapping the links send theirs to the FK).
        assert!(
            2 * measured < candidates,
            "{measured} of {candidates} by the FK"
        );
    }
}
