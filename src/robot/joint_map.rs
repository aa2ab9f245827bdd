//! The user's joint space: θ_model = direction·θ_user + offset, and the choice of a
//! 2π-representative within a joint's limits.

use crate::arm::JointLimit;
use crate::ik::Sign;
use std::f64::consts::TAU;

/// One joint's convention: θ_model = direction·θ_user + offset (rad).
///
/// The offset is finite by construction ([`super::Robot::with_joint_offsets`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JointMap {
    pub(crate) direction: Sign,
    pub(crate) offset: f64,
}

impl JointMap {
    /// The paper's convention: direction +1, offset 0.
    pub const IDENTITY: JointMap = JointMap {
        direction: Sign::Pos,
        offset: 0.0,
    };

    /// +1 or −1.
    #[must_use]
    pub fn direction(&self) -> Sign {
        self.direction
    }

    /// Offset, rad.
    #[must_use]
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// θ_model = direction·θ_user + offset; the identity map returns `user` bit for bit.
    #[inline]
    #[must_use]
    pub fn to_model(&self, user: f64) -> f64 {
        let d = match self.direction {
            Sign::Pos => user,
            Sign::Neg => -user,
        };
        if self.offset == 0.0 {
            d
        } else {
            d + self.offset
        }
    }

    /// θ_user = direction·(θ_model − offset); the identity map returns `model` bit for bit.
    #[inline]
    #[must_use]
    pub fn to_user(&self, model: f64) -> f64 {
        let m = if self.offset == 0.0 {
            model
        } else {
            model - self.offset
        };
        match self.direction {
            Sign::Pos => m,
            Sign::Neg => -m,
        }
    }
}

/// The 2π-representative `q + 2πk` of `q` nearest `seed` that lies within `limit`
/// (`None`: a continuous joint, every representative allowed), or `None` if no
/// representative lies within the limit.
///
/// Ties (`q + 2πk` and `q + 2π(k+1)` equally far from `seed`) go to the upper one, so
/// with seed 0 and no limit an angle in (−π, π] is returned unchanged, bit for bit.
///
/// ```
/// use redres::{robot::representative_near, JointLimit};
/// use std::f64::consts::PI;
/// // Continuous joint: the representative nearest the seed.
/// let q = representative_near(-3.0, 3.0, None).unwrap();
/// assert!((q - (2.0 * PI - 3.0)).abs() < 1e-15);
/// // Limited to [0, 4]: −1 has the representative 2π − 1 ≈ 5.28, outside; −2.5 has 3.78.
/// let l = JointLimit::new_any(1, 0.0, 4.0).unwrap();
/// assert!(representative_near(-1.0, 0.0, Some(l)).is_none());
/// assert!((representative_near(-2.5, 0.0, Some(l)).unwrap() - (2.0 * PI - 2.5)).abs() < 1e-15);
/// ```
#[must_use]
pub fn representative_near(q: f64, seed: f64, limit: Option<JointLimit>) -> Option<f64> {
    if !(q.is_finite() && seed.is_finite()) {
        return None;
    }
    let nearest = ((seed - q) / TAU + 0.5).floor();
    let at = |k: f64| if k == 0.0 { q } else { q + TAU * k };
    let Some(l) = limit else {
        return Some(at(nearest));
    };
    let (lo, hi) = (l.min(), l.max());
    let k_lo = ((lo - q) / TAU).ceil();
    let k_hi = ((hi - q) / TAU).floor();
    let k = nearest.clamp(k_lo.min(k_hi), k_hi.max(k_lo));
    // The k from the divisions can be one off at the ends in floating point: try the
    // neighbours, nearest the seed first, and keep the first inside [lo, hi].
    let mut best: Option<f64> = None;
    for cand in [k, k - 1.0, k + 1.0] {
        let v = at(cand);
        if v >= lo && v <= hi {
            let better = match best {
                None => true,
                Some(b) => (v - seed).abs() < (b - seed).abs(),
            };
            if better {
                best = Some(v);
            }
        }
    }
    best
}

/// The 2π-representative of `q` nearest `prev` (no limit applied): the angle reached from
/// `prev` by a move of at most π. Ties go to the upper representative.
#[must_use]
pub fn continue_from(q: f64, prev: f64) -> f64 {
    let k = ((prev - q) / TAU + 0.5).floor();
    if k == 0.0 {
        q
    } else {
        q + TAU * k
    }
}
