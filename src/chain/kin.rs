//! FK and the geometric Jacobian of the true chain.

use super::{Chain, Transform};
use crate::fastmath::sin_cos;
use crate::jacobian::Jacobian;
use crate::pose::Pose;
use nalgebra::{Matrix3, Vector3};

/// The joint axes (as lines) and the end frames of the chain at one q, in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainFrames {
    /// A point of each joint axis: the joint's origin, mm.
    pub origins: [Vector3<f64>; 7],
    /// Each joint's unit axis.
    pub axes: [Vector3<f64>; 7],
    /// Link 7's frame.
    pub flange: Transform,
    /// The TCP.
    pub tcp: Transform,
}

/// The sines and cosines of the seven joints, computed in one loop before the frames: the
/// polynomials are independent of each other, so they pipeline (inlined into the serial
/// chain of products they sat on its critical path; `benches/chain.rs`, "fk true chain").
#[inline(always)]
fn sin_cos7(q: &[f64; 7]) -> ([f64; 7], [f64; 7]) {
    let mut s = [0.0; 7];
    let mut c = [0.0; 7];
    for i in 0..7 {
        (s[i], c[i]) = sin_cos(q[i]);
    }
    (s, c)
}

/// `t·o` with the products and sums of nalgebra's `Matrix3 * Matrix3`, `Matrix3 * Vector3`
/// (each entry summed left to right, then `+ t.p`): the same bits as [`Transform::then`],
/// written out on the fixed entries (no generic loops).
#[inline(always)]
fn then_fixed(t: &Transform, o: &Transform) -> Transform {
    let a = &t.r;
    let b = &o.r;
    let r = Matrix3::from_fn(|i, j| {
        a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)] + a[(i, 2)] * b[(2, j)]
    });
    let p = Vector3::from_fn(|i, _| {
        a[(i, 0)] * o.p[0] + a[(i, 1)] * o.p[1] + a[(i, 2)] * o.p[2] + t.p[i]
    });
    Transform { r, p }
}

/// `t·RotZ(q)` from sin and cos: only the first two columns change.
#[inline(always)]
fn turn_z(t: &mut Transform, s: f64, c: f64) {
    for k in 0..3 {
        let (x, y) = (t.r[(k, 0)], t.r[(k, 1)]);
        t.r[(k, 0)] = x * c + y * s;
        t.r[(k, 1)] = y * c - x * s;
    }
}

impl Chain {
    /// The axes and end frames at the user's joints `q` (rad).
    #[must_use]
    pub fn frames(&self, q: &[f64; 7]) -> ChainFrames {
        let (sn, cs) = sin_cos7(q);
        let mut origins = [Vector3::zeros(); 7];
        let mut axes = [Vector3::zeros(); 7];
        let mut t = Transform::IDENTITY;
        for i in 0..7 {
            t = then_fixed(&t, &self.zframed[i]);
            origins[i] = t.p;
            axes[i] = Vector3::new(t.r[(0, 2)], t.r[(1, 2)], t.r[(2, 2)]);
            turn_z(&mut t, sn[i], cs[i]);
        }
        let tcp = then_fixed(&t, &self.ztool);
        let flange = Transform {
            r: t.r * self.q7.transpose(),
            p: t.p,
        };
        ChainFrames {
            origins,
            axes,
            flange,
            tcp,
        }
    }

    /// The TCP in the world at the user's joints `q`.
    #[must_use]
    pub fn fk(&self, q: &[f64; 7]) -> Pose {
        self.tcp_transform(q).to_pose()
    }

    /// The TCP transform at `q` (no axes kept).
    #[must_use]
    pub fn tcp_transform(&self, q: &[f64; 7]) -> Transform {
        let (sn, cs) = sin_cos7(q);
        let mut t = Transform::IDENTITY;
        for i in 0..7 {
            t = then_fixed(&t, &self.zframed[i]);
            turn_z(&mut t, sn[i], cs[i]);
        }
        then_fixed(&t, &self.ztool)
    }

    /// The geometric Jacobian at the TCP in the world, column i = [aᵢ; aᵢ × (p_tcp − oᵢ)]
    /// (rows: angular velocity, then linear velocity of the TCP, mm).
    #[must_use]
    pub fn jacobian(&self, q: &[f64; 7]) -> Jacobian {
        let f = self.frames(q);
        jacobian_of(&f, &f.tcp.p)
    }

    /// The geometric Jacobian at W (rows: angular velocity, linear velocity of W).
    #[must_use]
    pub fn jacobian_wrist(&self, q: &[f64; 7]) -> Jacobian {
        let f = self.frames(q);
        jacobian_of(&f, &f.tcp.apply(&self.wrist_in_tool))
    }
}

/// The Jacobian of the frames at the point `p`.
pub(super) fn jacobian_of(f: &ChainFrames, p: &Vector3<f64>) -> Jacobian {
    let mut j = Jacobian::zeros();
    for i in 0..7 {
        let a = f.axes[i];
        let v = a.cross(&(p - f.origins[i]));
        for k in 0..3 {
            j[(k, i)] = a[k];
            j[(3 + k, i)] = v[k];
        }
    }
    j
}

/// The rotation vector of R (axis·angle, |angle| ≤ π), accurate near 0 and near π.
pub(super) fn log_so3(r: &Matrix3<f64>) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let angle = s.atan2(c);
    if s < 1e-300 {
        return v;
    }
    if c > -0.9 {
        // sin θ/θ well conditioned.
        return v * (angle / s);
    }
    // Near π: the axis from the symmetric part, its sign from v.
    let b = (r + r.transpose()) * 0.5 - Matrix3::identity() * c;
    let col = (0..3)
        .max_by(|&i, &k| b[(i, i)].total_cmp(&b[(k, k)]))
        .unwrap_or(0);
    let mut axis = b.column(col).into_owned();
    let n = axis.norm();
    if n > 0.0 {
        axis /= n;
    }
    if axis.dot(&v) < 0.0 {
        axis = -axis;
    }
    axis * angle
}
