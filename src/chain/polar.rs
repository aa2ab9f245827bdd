//! A step of the exact IK's Newton iteration taken in polar coordinates near an aligned
//! pair of axes (issue 21: the damped cases of the polished IK).
//!
//! Where axes i and i+2 of a joint triple (the shoulder 1-2-3, the wrist 5-6-7) are nearly
//! aligned, q_{i+1} is the radius and q_i the angle of polar coordinates: the rotation is
//! about linear in (ρ cos q_i, ρ sin q_i, q_i + σ·q_{i+2}), with ρ the signed angle from
//! aᵢ to σ·a_{i+2} about a_{i+1} and σ = ±1 the sense of the alignment, but not in q. The
//! nominal seed's split between q_i and q_{i+2} there can be off by ~1 rad (the pair's
//! rotation is fixed, the split is not), and the full Newton step in q then overshoots or
//! undershoots along the circle: in 11 of the 246 bench cases the damped iteration took
//! ~26 trial steps from there. The same linear step applied in the Cartesian coordinates
//! lands near the solution (one evaluation more in those cases).
//!
//! The linear step is unchanged (the chart's derivative is the identity at ρ ≠ 0), so the
//! iteration's fixed points and its convergence test are those of the additive step; the
//! sign of ρ is kept (the branch's sign of the triple, GK3 for the wrist), so a step that
//! would cross the alignment turns the angle instead.

use super::kin::{Frames4, V4};
use crate::joints::wrap_to_pi;

/// |ρ| (rad) below which a triple counts as nearly aligned: the damped cases of the bench
/// had |ρ| ≤ 0.45; far from alignment the two steps agree to second order anyway.
const NEAR: f64 = 0.6;

fn dot(a: &V4, b: &V4) -> f64 {
    a.0[0] * b.0[0] + a.0[1] * b.0[1] + a.0[2] * b.0[2]
}

fn cross(a: &V4, b: &V4) -> V4 {
    let (a, b) = (a.0, b.0);
    V4([
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
        0.0,
    ])
}

/// `q + dq` with the joints of the triple starting at `i` (0: shoulder, 4: wrist) moved in
/// polar coordinates (module docs) if axes i and i+2 are nearly aligned at `f` (the frames
/// at `q`); false (and `qn` untouched there) otherwise.
fn retract_triple(f: &Frames4, q: &[f64; 7], dq: &[f64; 7], i: usize, qn: &mut [f64; 7]) -> bool {
    let (ai, an, ak) = (&f.axes[i], &f.axes[i + 1], &f.axes[i + 2]);
    let c = dot(ai, ak);
    let sigma = if c >= 0.0 { 1.0 } else { -1.0 };
    let rho = (dot(&cross(ai, ak), an) * sigma).atan2(c * sigma);
    if !(rho.abs() < NEAR) || rho == 0.0 {
        return false;
    }
    let (th, dth, drho) = (q[i], dq[i], dq[i + 1]);
    let (s, co) = th.sin_cos();
    let x = rho * co + (co * drho - rho * s * dth);
    let y = rho * s + (s * drho + rho * co * dth);
    // Keep ρ's sign: ρ < 0 is the point (|ρ|, θ + π).
    let (r, raw) = if rho > 0.0 {
        (x.hypot(y), y.atan2(x))
    } else {
        (-x.hypot(y), (-y).atan2(-x))
    };
    let th_new = th + wrap_to_pi(raw - th);
    qn[i] = th_new;
    qn[i + 1] = q[i + 1] + (r - rho);
    // q_i + σ·q_{i+2} moves by dq_i + σ·dq_{i+2}.
    qn[i + 2] = q[i + 2] + dq[i + 2] + sigma * (th + dth - th_new);
    true
}

/// `q + dq` with the shoulder and the wrist triples moved in polar coordinates where they
/// are nearly aligned (module docs); `None` if neither is.
pub(super) fn retract(f: &Frames4, q: &[f64; 7], dq: &[f64; 7]) -> Option<[f64; 7]> {
    let mut qn: [f64; 7] = std::array::from_fn(|k| q[k] + dq[k]);
    let shoulder = retract_triple(f, q, dq, 0, &mut qn);
    let wrist = retract_triple(f, q, dq, 4, &mut qn);
    (shoulder || wrist).then_some(qn)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::kin::PlainSinCos;
    use crate::chain::{Chain, ChainJoint, Transform};

    /// A 7-joint chain whose axes 1-3 and 5-7 align at q₂ = 0 and q₆ = 0 (up to the small
    /// tilts), as on the arm.
    fn chain() -> Chain {
        let joints: [ChainJoint; 7] = std::array::from_fn(|i| {
            let f = i as f64 + 1.0;
            let rpy = [
                0.004 * (f * 2.1).sin()
                    + if i % 2 == 1 {
                        std::f64::consts::FRAC_PI_2
                    } else if i > 0 {
                        -std::f64::consts::FRAC_PI_2
                    } else {
                        0.0
                    },
                0.003 * (f * 0.9).cos(),
                0.002 * (f * 1.7).sin(),
            ];
            let xyz = [
                0.5 * (f * 0.7).sin(),
                0.4 * (f * 1.3).cos(),
                100.0 + 10.0 * f,
            ];
            ChainJoint::new(i, xyz, rpy, [0.0, 0.0, 1.0]).unwrap()
        });
        Chain::new(joints, Transform::from_xyz_rpy([0.0, 0.0, 50.0], [0.0; 3])).unwrap()
    }

    /// Near alignment the retracted step agrees with q + dq to first order (the difference
    /// shrinks as |dq|²), keeps the sign of ρ, and leaves the other joints' q + dq; far
    /// from alignment there is none.
    #[test]
    fn retraction_is_the_additive_step_to_first_order_and_keeps_the_sign() {
        let c = chain();
        let mut x = 0.29f64;
        let mut next = || {
            x = (x * 9301.0 + 0.4927).fract();
            x * 2.0 - 1.0
        };
        let mut near = 0;
        for _ in 0..400 {
            let mut q: [f64; 7] = std::array::from_fn(|_| next() * 3.0);
            q[5] = 0.4 * next();
            let dir: [f64; 7] = std::array::from_fn(|_| next());
            let f = c.frames4(&q, PlainSinCos);
            let rho = |f: &Frames4| {
                let (a, n, b) = (&f.axes[4], &f.axes[5], &f.axes[6]);
                let s = dot(a, b).signum();
                (dot(&cross(a, b), n) * s).atan2(dot(a, b) * s)
            };
            let r0 = rho(&f);
            let mut diffs = [0.0f64; 2];
            for (k, h) in [1e-3, 1e-4].into_iter().enumerate() {
                let dq = dir.map(|d| d * h * r0.abs());
                let Some(qn) = retract(&f, &q, &dq) else {
                    assert!(r0.abs() >= NEAR - 1e-9, "{r0}");
                    continue;
                };
                assert_eq!(qn[3], q[3] + dq[3]);
                let fn_ = c.frames4(&qn, PlainSinCos);
                assert_eq!(rho(&fn_).signum(), r0.signum());
                diffs[k] = (0..7)
                    .map(|i| (qn[i] - q[i] - dq[i]).abs())
                    .fold(0.0, f64::max);
            }
            if diffs[0] > 1e-12 {
                near += 1;
                // Second order: a tenth of the step, about a hundredth of the difference.
                assert!(diffs[1] <= 0.03 * diffs[0], "{diffs:?}");
            }
            // A large step across the alignment turns the angle instead of ρ's sign.
            let mut dq = [0.0; 7];
            dq[5] = -2.0 * r0;
            if let Some(qn) = retract(&f, &q, &dq) {
                let fn_ = c.frames4(&qn, PlainSinCos);
                assert!(rho(&fn_) * r0 >= 0.0, "{} {r0}", rho(&fn_));
            }
        }
        assert!(near > 100, "{near}");
    }
}
