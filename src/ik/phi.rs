//! The feasible set of the redundancy angle φ for a wrist-centre position (docs/CONVENTIONS.md, "Redundancy angle φ").
//!
//! The triangle A-E-W closes iff |d3 − d4| ≤ |AW| ≤ d3 + d4, with
//! |AW|² = d2² + |SW|² − 2·d2·|SW|·cos φ. As |AW| grows with |φ|, the set is
//! {φ : φ_lo ≤ |φ| ≤ φ_hi}: one interval around 0 when φ_lo = 0, else two symmetric ones.

use crate::arm::Geometry;
use crate::error::kinematics::{KinematicsError, Result};
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt;

/// Slack on the boundaries of the feasible set, applied to cos φ: φ counts as feasible when
/// cos φ is within this of the bound cos φ_hi (or cos φ_lo). The closed form then clamps its
/// arccos argument; the resulting position error is below 1e-10 mm. (Near a bound at φ = 0
/// this admits |φ| up to ~1.4e-6 rad, where the triangle is still closed to 1e-11 mm.)
pub const COS_TOLERANCE: f64 = 1e-12;

/// Relative slack on the reach test |SW| ≤ d2 + d3 + d4 (so that the outer boundary, where
/// only φ = 0 remains, is reachable despite round-off).
const REACH_TOLERANCE: f64 = 1e-12;

/// {φ : lo ≤ |φ| ≤ hi} with 0 ≤ lo ≤ hi ≤ π.
///
/// Equivalently c_far ≤ cos φ ≤ c_near, with c_far = cos hi and c_near = cos lo before
/// clamping to [−1, 1]; membership is tested in that form (see [`COS_TOLERANCE`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FeasiblePhi {
    lo: f64,
    hi: f64,
    #[serde(skip)]
    bounds: CosBounds,
}

/// The feasible set as bounds on cos φ (cheap to test, no arccos).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CosBounds {
    /// cos φ ≥ c_far ⇔ |AW| ≤ d3 + d4.
    pub c_far: f64,
    /// cos φ ≤ c_near ⇔ |AW| ≥ |d3 − d4|.
    pub c_near: f64,
}

impl CosBounds {
    /// For |SW| = `sw` > 0 (finite); fails when no φ is feasible.
    pub(crate) fn new(g: &Geometry, sw: f64) -> Result<Self> {
        let (d2, d3, d4) = (g.d2(), g.d3(), g.d4());
        let (min, max) = reach(g);
        if !sw.is_finite() || sw > max * (1.0 + REACH_TOLERANCE) || sw < min || sw <= 0.0 {
            return Err(KinematicsError::Unreachable { sw, min, max });
        }
        let denom = 2.0 * d2 * sw;
        let c_far = (d2 * d2 + sw * sw - (d3 + d4) * (d3 + d4)) / denom;
        let c_near = (d2 * d2 + sw * sw - (d3 - d4) * (d3 - d4)) / denom;
        if c_far > 1.0 + COS_TOLERANCE || c_near < -1.0 - COS_TOLERANCE {
            return Err(KinematicsError::Unreachable { sw, min, max });
        }
        Ok(CosBounds { c_far, c_near })
    }

    /// Whether a φ with this cosine is feasible.
    #[inline]
    pub(crate) fn admits(&self, cos_phi: f64) -> bool {
        cos_phi >= self.c_far - COS_TOLERANCE && cos_phi <= self.c_near + COS_TOLERANCE
    }

    pub(crate) fn to_feasible(self) -> FeasiblePhi {
        FeasiblePhi {
            lo: self.c_near.clamp(-1.0, 1.0).acos(),
            hi: self.c_far.clamp(-1.0, 1.0).acos(),
            bounds: self,
        }
    }
}

impl FeasiblePhi {
    /// The feasible set for a shoulder-wrist distance |SW| = `sw` (mm).
    ///
    /// ```
    /// use redres::{Geometry, ik::FeasiblePhi};
    /// let f = FeasiblePhi::for_distance(&Geometry::PAPER, 1000f64.sqrt()).unwrap();
    /// assert!((f.hi() - 2.6252).abs() < 1e-4 && f.lo() == 0.0);
    /// ```
    pub fn for_distance(g: &Geometry, sw: f64) -> Result<Self> {
        Ok(CosBounds::new(g, sw)?.to_feasible())
    }

    /// Smallest feasible |φ|.
    #[must_use]
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// Largest feasible |φ|.
    #[must_use]
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// Whether φ (any finite real, taken mod 2π) is feasible, with [`COS_TOLERANCE`] slack.
    /// This is exactly the test the IK applies.
    #[must_use]
    pub fn contains(&self, phi: f64) -> bool {
        phi.is_finite() && self.bounds.admits(phi.cos())
    }

    /// The set as closed intervals `[lo, hi]` within [−π, π], in increasing order.
    ///
    /// One interval `[−hi, hi]` when lo = 0, else `[−hi, −lo]` and `[lo, hi]` (which meet
    /// through ±π when hi = π).
    #[must_use]
    pub fn intervals(&self) -> Vec<[f64; 2]> {
        if self.lo <= 0.0 {
            vec![[-self.hi, self.hi]]
        } else {
            vec![[-self.hi, -self.lo], [self.lo, self.hi]]
        }
    }

    /// Distance from φ to the nearest point of the set (0 inside).
    #[must_use]
    pub fn distance(&self, phi: f64) -> f64 {
        let a = crate::wrap_to_pi(phi).abs();
        if a < self.lo {
            self.lo - a
        } else if a > self.hi {
            a - self.hi
        } else {
            0.0
        }
    }

    /// Whether the whole circle is feasible.
    #[must_use]
    pub fn is_full_circle(&self) -> bool {
        self.lo <= 0.0 && self.hi >= PI
    }
}

impl fmt::Display for FeasiblePhi {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self
            .intervals()
            .iter()
            .map(|[a, b]| format!("[{a:.6}, {b:.6}]"))
            .collect();
        write!(f, "{}", parts.join(" ∪ "))
    }
}

/// Reachable range of |SW|: `[max(0, d2 − d3 − d4, |d3 − d4| − d2), d2 + d3 + d4]`.
#[must_use]
pub fn reach(g: &Geometry) -> (f64, f64) {
    let (d2, d3, d4) = (g.d2(), g.d3(), g.d4());
    let min = 0f64.max(d2 - d3 - d4).max((d3 - d4).abs() - d2);
    (min, d2 + d3 + d4)
}
