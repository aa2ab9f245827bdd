//! The discrete branches (GK1, GK2, GK3) of the inverse kinematics (SPEC.md §4).

use serde::{Deserialize, Serialize};
use std::fmt;

/// A sign ±1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Sign {
    /// +1
    Pos,
    /// −1
    Neg,
}

impl Sign {
    /// +1.0 or −1.0.
    #[must_use]
    pub fn as_f64(self) -> f64 {
        match self {
            Sign::Pos => 1.0,
            Sign::Neg => -1.0,
        }
    }
    /// +1 or −1.
    #[must_use]
    pub fn as_i8(self) -> i8 {
        match self {
            Sign::Pos => 1,
            Sign::Neg => -1,
        }
    }
    /// The sign of `x`, with 0 (and −0) counted as positive.
    #[must_use]
    pub fn of(x: f64) -> Sign {
        if x < 0.0 {
            Sign::Neg
        } else {
            Sign::Pos
        }
    }
    /// From ±1; anything else is `None`.
    #[must_use]
    pub fn from_i64(v: i64) -> Option<Sign> {
        match v {
            1 => Some(Sign::Pos),
            -1 => Some(Sign::Neg),
            _ => None,
        }
    }
    /// The product of two signs.
    #[must_use]
    pub fn times(self, other: Sign) -> Sign {
        if self == other {
            Sign::Pos
        } else {
            Sign::Neg
        }
    }
    /// The opposite sign.
    #[must_use]
    pub fn flip(self) -> Sign {
        self.times(Sign::Neg)
    }
}

/// One of the 8 discrete IK branches.
///
/// - `gk1`: θ1 = atan2(p_y, p_x) + (1 − GK1)·π/2; the axis of joint 2 is z₂ = GK1·k.
/// - `gk2`: sign of ψ, the signed angle from AW to AE about z₂ (which side E lies).
/// - `gk3`: sign of θ6 (wrist flip).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Branch {
    /// GK1.
    pub gk1: Sign,
    /// GK2.
    pub gk2: Sign,
    /// GK3.
    pub gk3: Sign,
}

impl Branch {
    /// All 8 branches, in the order (+,+,+), (+,+,−), (+,−,+), (+,−,−), (−,+,+), … .
    pub const ALL: [Branch; 8] = {
        use Sign::{Neg as N, Pos as P};
        [
            Branch::new(P, P, P),
            Branch::new(P, P, N),
            Branch::new(P, N, P),
            Branch::new(P, N, N),
            Branch::new(N, P, P),
            Branch::new(N, P, N),
            Branch::new(N, N, P),
            Branch::new(N, N, N),
        ]
    };

    /// A branch from its three signs.
    #[must_use]
    pub const fn new(gk1: Sign, gk2: Sign, gk3: Sign) -> Branch {
        Branch { gk1, gk2, gk3 }
    }

    /// From three integers, each ±1.
    ///
    /// ```
    /// use redres::Branch;
    /// assert!(Branch::from_ints([1, -1, 1]).is_some());
    /// assert!(Branch::from_ints([1, 0, 1]).is_none());
    /// ```
    #[must_use]
    pub fn from_ints(v: [i64; 3]) -> Option<Branch> {
        Some(Branch::new(
            Sign::from_i64(v[0])?,
            Sign::from_i64(v[1])?,
            Sign::from_i64(v[2])?,
        ))
    }

    /// `[gk1, gk2, gk3]` as ±1.
    #[must_use]
    pub fn to_ints(self) -> [i8; 3] {
        [self.gk1.as_i8(), self.gk2.as_i8(), self.gk3.as_i8()]
    }

    /// Position of this branch in [`Branch::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        let b = |s: Sign| usize::from(s == Sign::Neg);
        4 * b(self.gk1) + 2 * b(self.gk2) + b(self.gk3)
    }

    /// GK1·GK2: the side of E, which (with φ) fixes A, E and hence ω.
    #[must_use]
    pub fn elbow_side(self) -> Sign {
        self.gk1.times(self.gk2)
    }
}

impl fmt::Display for Branch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [a, b, c] = self.to_ints();
        write!(f, "({a:+},{b:+},{c:+})")
    }
}
