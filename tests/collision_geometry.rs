//! The test side's own distance code (not parry's): segment–segment and point–segment
//! distances, shared by tests/collision.rs, tests/collision_plan.rs, tests/case4.rs and
//! tests/collision_calibrated.rs.
//!
//! Each test binary that includes this file uses only some of its functions.
#![allow(dead_code)]

use nalgebra::Vector3;

type V = Vector3<f64>;

/// The closest points of segments p1–q1 and p2–q2 (Ericson, Real-Time Collision
/// Detection, 5.1.9), and their distance.
pub fn seg_seg(p1: V, q1: V, p2: V, q2: V) -> f64 {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let eps = 1e-24;
    let (s, t);
    if a <= eps && e <= eps {
        return (p1 - p2).norm();
    }
    if a <= eps {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= eps {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let s0 = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// The distance from point p to segment a–b.
pub fn point_seg(p: V, a: V, b: V) -> f64 {
    let ab = b - a;
    let l2 = ab.dot(&ab);
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// The test's own least clearance (mm) of a skeleton: every link capsule (radius `r[k]`)
/// against every ball (`c`, `rs`), and every pair of non-adjacent links.
pub fn own_clearance(p: &[V; 6], r: &[f64; 5], balls: &[(V, f64)]) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..5 {
        for &(c, rs) in balls {
            d = d.min(point_seg(c, p[i], p[i + 1]) - r[i] - rs);
        }
        for j in i + 2..5 {
            d = d.min(seg_seg(p[i], p[i + 1], p[j], p[j + 1]) - r[i] - r[j]);
        }
    }
    d
}
