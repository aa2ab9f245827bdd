//! Near-ideal chains: the deviation of each pair of axes from its ideal relation, and the
//! bound within which a chain is imported as its true chain with a fitted nominal arm.
//!
//! # The bound
//!
//! A chain is near-ideal when every pair deviates by at most [`NEAR_ANGLE`] rad and
//! [`NEAR_DISTANCE`] mm. The exact IK on the true chain ([`crate::chain::solve`]) was
//! measured (tests/chain.rs) on random chains with every joint origin moved by up to 2 mm
//! and 0.01 rad — pair deviations up to about twice that — converging on 99.96 % of
//! (pose, φ, branch) away from the singular sets (10 mm from the fold of φ and from axis 1,
//! |sin θ6| ≥ 0.05); the bound stays inside that tested regime. CAD exports rounded to 4-6
//! decimals deviate by 1e-7 to 1e-4 rad and hundredths of a mm; an axis tilted 0.12 rad or a
//! wrist axis missing W by a tenth of the reach is far outside and refused.

use super::topology::Line;
use nalgebra::Vector3;

/// Largest angular deviation of a pair of axes in a near-ideal chain, rad.
pub const NEAR_ANGLE: f64 = 0.01;
/// Largest distance deviation of a pair of axes in a near-ideal chain, mm.
pub const NEAR_DISTANCE: f64 = 1.0;

/// How far one pair of axes is from its ideal relation.
#[derive(Debug, Clone, PartialEq)]
pub struct PairDeviation {
    /// First axis (1-based).
    pub first: usize,
    /// Second axis (1-based).
    pub second: usize,
    /// The ideal relation ("perpendicular, meeting", "parallel", ...).
    pub relation: &'static str,
    /// Angle from the ideal relation, rad.
    pub angle: f64,
    /// Distance from the ideal relation, mm.
    pub distance: f64,
}

fn lines_distance(a: &Line, b: &Line) -> f64 {
    let n = a.u.cross(&b.u);
    let w = a.p - b.p;
    if n.norm() > 1e-12 {
        (w.dot(&n) / n.norm()).abs()
    } else {
        (w - a.u * w.dot(&a.u)).norm()
    }
}

fn perp(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.dot(v).abs().atan2(u.cross(v).norm())
}

fn par(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v).abs())
}

fn point_line(x: &Vector3<f64>, l: &Line) -> f64 {
    let w = x - l.p;
    (w - l.u * w.dot(&l.u)).norm()
}

/// The deviation of every pair of axes at zero (lines in the base link's frame) from the
/// model's relations: 1⟂2 meeting, 2∥3, 3∥4 (and no offset along them: 5 meets 4 in the
/// plane through S), 4⟂5 meeting, 5⟂6 meeting, 6⟂7 meeting, 5 and 7 through one point of 6.
#[must_use]
pub fn deviations(l: &[Line]) -> Vec<PairDeviation> {
    let dev = |first, second, relation, angle, distance| PairDeviation {
        first,
        second,
        relation,
        angle,
        distance,
    };
    let mut out = vec![dev(
        1,
        2,
        "perpendicular, meeting",
        perp(&l[0].u, &l[1].u),
        lines_distance(&l[0], &l[1]),
    )];
    out.push(dev(2, 3, "parallel", par(&l[1].u, &l[2].u), 0.0));
    out.push(dev(3, 4, "parallel", par(&l[2].u, &l[3].u), 0.0));
    // The offset along axes 2-4: the foot of 4-5's common perpendicular off the plane
    // through the foot of 1-2's, normal to axis 2.
    let foot = |a: &Line, b: &Line| {
        let w = a.p - b.p;
        let c = a.u.dot(&b.u);
        let den = 1.0 - c * c;
        (den > 1e-12).then(|| a.p + a.u * ((c * b.u.dot(&w) - a.u.dot(&w)) / den))
    };
    let off = match (foot(&l[0], &l[1]), foot(&l[3], &l[4])) {
        (Some(s), Some(e)) => (e - s).dot(&l[1].u).abs(),
        _ => f64::INFINITY,
    };
    out.push(dev(2, 4, "no offset along them", 0.0, off));
    for (i, k) in [(4, 5), (5, 6), (6, 7)] {
        out.push(dev(
            i,
            k,
            "perpendicular, meeting",
            perp(&l[i - 1].u, &l[k - 1].u),
            lines_distance(&l[i - 1], &l[k - 1]),
        ));
    }
    let miss = match (foot(&l[4], &l[5]), foot(&l[6], &l[5])) {
        (Some(a), Some(b)) => (a - b).norm().max(point_line(&a, &l[6])),
        _ => f64::INFINITY,
    };
    out.push(dev(5, 7, "meeting axis 6 at one point", 0.0, miss));
    out
}

/// The pair farthest beyond the near-ideal bound (the largest of angle / [`NEAR_ANGLE`]
/// and distance / [`NEAR_DISTANCE`]), or `None` when every pair is within it.
#[must_use]
pub fn worst_beyond_bound(d: &[PairDeviation]) -> Option<&PairDeviation> {
    let excess = |p: &PairDeviation| (p.angle / NEAR_ANGLE).max(p.distance / NEAR_DISTANCE);
    d.iter()
        .filter(|p| !(p.angle <= NEAR_ANGLE && p.distance <= NEAR_DISTANCE))
        .max_by(|a, b| excess(a).total_cmp(&excess(b)))
}

/// Whether every deviation is within the near-ideal bound.
#[must_use]
pub fn within_bound(d: &[PairDeviation]) -> bool {
    d.iter()
        .all(|p| p.angle <= NEAR_ANGLE && p.distance <= NEAR_DISTANCE)
}

/// The deviation of every pair of axes of a true chain at its zero configuration
/// (the deviations of its axis lines, as a URDF import measures them): how a robot file's `[robot.chain]` or
/// `[robot.calibration]` is checked against the near-ideal bound.
#[must_use]
pub fn chain_deviations(chain: &crate::chain::Chain) -> Vec<PairDeviation> {
    let f = chain.frames(&[0.0; 7]);
    let lines: Vec<Line> = (0..7)
        .map(|i| Line {
            p: f.origins[i],
            u: f.axes[i],
        })
        .collect();
    deviations(&lines)
}
