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
    log_so3_with(r, f64::atan2)
}

/// [`log_so3`] with this `atan2` (the Newton step passes [`crate::fastmath::atan2`]).
#[inline(always)]
pub(super) fn log_so3_with(r: &Matrix3<f64>, atan2: impl Fn(f64, f64) -> f64) -> Vector3<f64> {
    let v = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    let angle = atan2(s, c);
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

/// Four f64 lanes: a column (x, y, z, 0) of a frame of [`Frames4`], added and scaled lane by
/// lane (one AVX register, or two SSE ones: the same bits either way).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(super) struct V4(pub(super) [f64; 4]);

impl V4 {
    pub(super) const ZERO: V4 = V4([0.0; 4]);

    #[inline(always)]
    pub(super) fn of(v: &Vector3<f64>) -> V4 {
        V4([v.x, v.y, v.z, 0.0])
    }

    #[inline(always)]
    pub(super) fn scale(self, s: f64) -> V4 {
        let a = self.0;
        V4([a[0] * s, a[1] * s, a[2] * s, a[3] * s])
    }

    #[inline(always)]
    pub(super) fn add(self, o: V4) -> V4 {
        let (a, b) = (self.0, o.0);
        V4([a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]])
    }

    #[inline(always)]
    pub(super) fn sub(self, o: V4) -> V4 {
        let (a, b) = (self.0, o.0);
        V4([a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
    }

    #[inline(always)]
    pub(super) fn v3(self) -> Vector3<f64> {
        Vector3::new(self.0[0], self.0[1], self.0[2])
    }
}

/// A frame as four [`V4`] columns: the rotation's three, then the translation.
pub(super) type Frame4 = [V4; 4];

/// A transform as a [`Frame4`].
pub(super) fn frame4(t: &Transform) -> Frame4 {
    let c = |j: usize| V4([t.r[(0, j)], t.r[(1, j)], t.r[(2, j)], 0.0]);
    [c(0), c(1), c(2), V4::of(&t.p)]
}

/// t·m on columns: each column of the product is t's rotation columns times m's entries.
#[inline(always)]
fn compose4(t: &Frame4, m: &Frame4) -> Frame4 {
    let col = |v: &V4| {
        t[0].scale(v.0[0])
            .add(t[1].scale(v.0[1]))
            .add(t[2].scale(v.0[2]))
    };
    [col(&m[0]), col(&m[1]), col(&m[2]), col(&m[3]).add(t[3])]
}

/// The joint origins and axes and the TCP at one q, as [`Frames4`] columns (the Newton
/// step's FK, [`Chain::frames4`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Frames4 {
    pub(super) origins: [V4; 7],
    pub(super) axes: [V4; 7],
    pub(super) tcp: Frame4,
}

impl Chain {
    /// The frames of [`Self::frames`] by another association of the same products, for
    /// the Newton step of the exact IK (equal to round-off, not to the bit): each joint's
    /// Mᵢ = O'ᵢ·RotZ(qᵢ) first — seven independent small products, off the critical path
    /// — then the chain T ← T·Mᵢ, one 3 × 4 product per joint on 4-lane columns. Joint i's
    /// axis and origin are column 2 and the translation of T·Mᵢ (RotZ keeps both). Against
    /// [`Self::frames`], which turns T after each origin (two dependent products a joint),
    /// the critical path is halved and the columns fill vector registers.
    #[inline(always)]
    pub(super) fn frames4(&self, q: &[f64; 7], sc: impl SinCos7) -> Frames4 {
        let (sn, cs) = sc.sin_cos7(q);
        let m: [Frame4; 7] = std::array::from_fn(|i| {
            let o = &self.zpad[i];
            let (s, c) = (sn[i], cs[i]);
            [
                o[0].scale(c).add(o[1].scale(s)),
                o[1].scale(c).sub(o[0].scale(s)),
                o[2],
                o[3],
            ]
        });
        let mut origins = [V4::ZERO; 7];
        let mut axes = [V4::ZERO; 7];
        let mut t = m[0];
        origins[0] = t[3];
        axes[0] = t[2];
        for i in 1..7 {
            t = compose4(&t, &m[i]);
            origins[i] = t[3];
            axes[i] = t[2];
        }
        Frames4 {
            origins,
            axes,
            tcp: compose4(&t, &self.zpad[7]),
        }
    }
}

/// How [`Chain::frames4`] computes its seven `sin_cos` (the same bits either way).
impl Chain {
    /// [`ChainFrames`] from the Newton step's [`Frames4`] (link 7's frame from the TCP's:
    /// T₇ = T_tcp·T_toolᶻ⁻¹, then ·Q₇ᵀ).
    pub(super) fn frames_of4(&self, f: &Frames4) -> ChainFrames {
        let c = |k: usize| f.tcp[k].v3();
        let tcp = Transform {
            r: Matrix3::from_columns(&[c(0), c(1), c(2)]),
            p: c(3),
        };
        let r7 = tcp.r * self.ztool.r.transpose();
        let flange = Transform {
            r: r7 * self.q7.transpose(),
            p: tcp.p - r7 * self.ztool.p,
        };
        ChainFrames {
            origins: f.origins.map(V4::v3),
            axes: f.axes.map(V4::v3),
            flange,
            tcp,
        }
    }
}

pub(super) trait SinCos7: Copy {
    /// The sines and cosines of `q`.
    fn sin_cos7(self, q: &[f64; 7]) -> ([f64; 7], [f64; 7]);
}

/// One [`crate::fastmath::sin_cos`] a joint.
#[derive(Clone, Copy)]
pub(super) struct PlainSinCos;

impl SinCos7 for PlainSinCos {
    #[inline(always)]
    fn sin_cos7(self, q: &[f64; 7]) -> ([f64; 7], [f64; 7]) {
        sin_cos7(q)
    }
}

/// Two [`crate::fastmath::sin_cos_x4`] (AVX2) for the seven joints: a token, built only
/// where the CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(super) struct AvxSinCos(());

#[cfg(target_arch = "x86_64")]
impl AvxSinCos {
    /// # Safety
    /// The CPU must support AVX2.
    pub(super) unsafe fn new() -> AvxSinCos {
        AvxSinCos(())
    }
}

#[cfg(target_arch = "x86_64")]
impl SinCos7 for AvxSinCos {
    #[inline(always)]
    fn sin_cos7(self, q: &[f64; 7]) -> ([f64; 7], [f64; 7]) {
        // SAFETY: the token exists only where the CPU has AVX2 (`AvxSinCos::new`).
        let ((s0, c0), (s1, c1)) = unsafe {
            (
                crate::fastmath::sin_cos_x4([q[0], q[1], q[2], q[3]]),
                crate::fastmath::sin_cos_x4([q[4], q[5], q[6], 0.0]),
            )
        };
        (
            [s0[0], s0[1], s0[2], s0[3], s1[0], s1[1], s1[2]],
            [c0[0], c0[1], c0[2], c0[3], c1[0], c1[1], c1[2]],
        )
    }
}
