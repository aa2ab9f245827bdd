//! The discrete branches (GK1, GK2, GK3) of the inverse kinematics (docs/CONVENTIONS.md,
//! "Branches"). In JSON a branch is `[g1, g2, g3]` (each 1 or −1) and a sign is 1 or −1.

use serde::{de, Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A sign ±1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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
///
/// Serialises as `[g1, g2, g3]`:
///
/// ```
/// use redres::Branch;
/// let b = Branch::ALL[2];
/// assert_eq!(serde_json::to_string(&b).unwrap(), "[1,-1,1]");
/// assert_eq!(serde_json::from_str::<Branch>("[1,-1,1]").unwrap(), b);
/// assert!(serde_json::from_str::<Branch>("[1,0,1]").is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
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

impl Serialize for Sign {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_i8(self.as_i8())
    }
}

impl<'de> Deserialize<'de> for Sign {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = i64::deserialize(d)?;
        Sign::from_i64(v)
            .ok_or_else(|| de::Error::invalid_value(de::Unexpected::Signed(v), &"1 or -1"))
    }
}

impl Serialize for Branch {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_ints().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Branch {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = Branch;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("[g1, g2, g3] with each 1 or -1")
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, seq: A) -> Result<Branch, A::Error> {
                branch_from_seq(seq, &self)
            }
        }
        d.deserialize_seq(V)
    }
}

/// An element of a branch list: an integer, or anything else (reported as the whole list
/// being malformed, with the caller's `expected` message).
struct MaybeInt(Option<i64>);

impl<'de> Deserialize<'de> for MaybeInt {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> de::Visitor<'de> for V {
            type Value = MaybeInt;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an integer")
            }
            fn visit_i64<E>(self, v: i64) -> Result<MaybeInt, E> {
                Ok(MaybeInt(Some(v)))
            }
            fn visit_u64<E>(self, v: u64) -> Result<MaybeInt, E> {
                Ok(MaybeInt(i64::try_from(v).ok()))
            }
            fn visit_f64<E>(self, _: f64) -> Result<MaybeInt, E> {
                Ok(MaybeInt(None))
            }
            fn visit_bool<E>(self, _: bool) -> Result<MaybeInt, E> {
                Ok(MaybeInt(None))
            }
            fn visit_str<E>(self, _: &str) -> Result<MaybeInt, E> {
                Ok(MaybeInt(None))
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut a: A) -> Result<MaybeInt, A::Error> {
                while a.next_element::<de::IgnoredAny>()?.is_some() {}
                Ok(MaybeInt(None))
            }
            fn visit_map<A: de::MapAccess<'de>>(self, mut a: A) -> Result<MaybeInt, A::Error> {
                while a.next_entry::<de::IgnoredAny, de::IgnoredAny>()?.is_some() {}
                Ok(MaybeInt(None))
            }
        }
        d.deserialize_any(V)
    }
}

/// A branch from a sequence of three ±1; anything else is an error that says `expected`.
pub(crate) fn branch_from_seq<'de, A: de::SeqAccess<'de>>(
    mut seq: A,
    expected: &dyn de::Expected,
) -> Result<Branch, A::Error> {
    let mut v = Vec::with_capacity(3);
    while let Some(MaybeInt(x)) = seq.next_element()? {
        v.push(x);
    }
    let bad = || de::Error::invalid_value(de::Unexpected::Other("that list"), expected);
    if v.len() != 3 {
        return Err(de::Error::invalid_length(v.len(), expected));
    }
    let ints: Option<Vec<i64>> = v.into_iter().collect();
    let ints = ints.ok_or_else(bad)?;
    Branch::from_ints([ints[0], ints[1], ints[2]]).ok_or_else(bad)
}
