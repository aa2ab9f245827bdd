//! 2-D vectors of plane P (h along u = (p_x, p_y, 0)/r, v along z₀): the one cross and dot
//! product used by the IK, the recovery of φ, the closed-form ω and the singular-φ
//! prediction.

/// A vector of plane P.
pub(crate) type V2 = [f64; 2];

/// The 2-D cross product a × b = a_h·b_v − a_v·b_h.
#[inline]
pub(crate) fn cross(a: V2, b: V2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The dot product a · b.
#[inline]
pub(crate) fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
