//! Batched IK across φ: one pose, one branch, a block of redundancy angles at once.
//!
//! The candidate grid solves the same pose for every φ of a grid, so the work is laid out
//! structure-of-arrays: [`LANES`] values of φ go through the closed form of
//! [`IkProblem::solve_with_manipulability`] side by side, each step a short loop over the
//! lanes with no data-dependent jump (selects instead), which the compiler turns into
//! vector instructions and which keeps several independent atan2 chains in flight even
//! where it does not. The sines and cosines of the φ are computed once per grid
//! ([`PhiBatch`]) and shared by every pose.
//!
//! The operations of each lane are those of the scalar path, in the same order (no fused
//! multiply-add: Rust does not contract), so a batched solution is **bit-identical** to the
//! scalar one — `tests` below check it on random poses, every φ of a grid and all 8
//! branches, plus the edge cases. The rare lanes where the scalar path takes a different
//! route — the wrist aligned (s6 ≈ 0), φ at a bound of the feasible set (the triangle
//! clamped), an atan2 argument that is zero or not finite — are flagged and solved again by
//! the scalar path itself.
//!
//! ```
//! use redres::{Arm, Pose, Branch, ik::{IkProblem, PhiBatch}};
//! let arm = Arm::paper();
//! let pose = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
//! let prob = IkProblem::new(&arm, &pose).unwrap();
//! let phis = PhiBatch::new(&[-2.0, -0.5, 0.0, 0.5, 1.0, 3.0, f64::NAN]);
//! let branch = Branch::ALL[3];
//! prob.solve_batch(&phis, branch, |k, got| {
//!     let scalar = prob.solve_with_manipulability(phis.phis()[k], branch).ok();
//!     assert_eq!(got, scalar); // the same bits, or no solution on both paths
//! });
//! ```

use super::{Branch, IkProblem, IkSolution, Sign, SplitColumn, WRIST_ALIGNED_TOL};
use crate::fastmath::{atan2_core, atan2_is_edge, sin_cos};
use crate::isa::Isa;
use crate::jacobian::{omega_planar, WristSq};
use crate::joints::Joints;
use std::f64::consts::PI;

/// Candidates solved side by side: one AVX-512 vector, two AVX ones (four SSE2 ones) of f64. 8 measured
/// faster than 4 (more independent chains in flight) and than 16 (register spills).
pub const LANES: usize = 8;

type Lanes = [f64; LANES];

/// Redundancy angles with their sines and cosines, computed once and shared by every pose
/// (the candidate grid's φ are the same for all samples). Padded internally to a multiple
/// of [`LANES`].
#[derive(Debug, Clone, PartialEq)]
pub struct PhiBatch {
    len: usize,
    phi: Vec<Lanes>,
    sin: Vec<Lanes>,
    cos: Vec<Lanes>,
}

impl PhiBatch {
    /// The batch of `phis` (rad, any number of them, including none). A φ that is not
    /// finite has no solution, as on the scalar path.
    ///
    /// ```
    /// use redres::ik::PhiBatch;
    /// assert_eq!(PhiBatch::new(&[0.1, 0.2]).len(), 2);
    /// ```
    #[must_use]
    pub fn new(phis: &[f64]) -> Self {
        let blocks = phis.len().div_ceil(LANES);
        let mut phi = vec![[0.0; LANES]; blocks];
        for (k, &p) in phis.iter().enumerate() {
            phi[k / LANES][k % LANES] = p;
        }
        // Padding lanes repeat the last φ (they are solved, never reported).
        if let Some(&last) = phis.last() {
            for k in phis.len()..blocks * LANES {
                phi[k / LANES][k % LANES] = last;
            }
        }
        let mut sin = vec![[0.0; LANES]; blocks];
        let mut cos = vec![[0.0; LANES]; blocks];
        for b in 0..blocks {
            for l in 0..LANES {
                (sin[b][l], cos[b][l]) = sin_cos(phi[b][l]);
            }
        }
        PhiBatch {
            len: phis.len(),
            phi,
            sin,
            cos,
        }
    }

    /// Number of angles.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The angles, in the order given.
    #[must_use]
    pub fn phis(&self) -> &[f64] {
        self.phi.as_flattened().get(..self.len).unwrap_or(&[])
    }
}

/// The branch as the kernel uses it: the elbow side GK1·GK2 (±1) and whether GK1 and GK3
/// are −1.
#[derive(Clone, Copy)]
struct BranchSigns {
    side: f64,
    neg1: bool,
    neg3: bool,
}

/// One block of solutions in structure-of-arrays form.
struct Block {
    q: [Lanes; 7],
    omega: Lanes,
    /// cos φ within the feasible set (the scalar path's first test).
    feasible: [bool; LANES],
    /// The scalar path takes another route here: solve the lane again with it.
    slow: [bool; LANES],
}

/// `wrap_to_pi` for |a| ≤ 3π (one turn at most), by selects; `slow` is set outside that
/// range (and for NaN), where the scalar `wrap_to_pi` would reduce further.
#[inline(always)]
fn wrap1(a: f64, slow: &mut bool) -> f64 {
    *slow |= !(a > -3.0 * PI && a <= 3.0 * PI);
    if a > -PI && a <= PI {
        a
    } else if a > PI {
        a - 2.0 * PI
    } else {
        a + 2.0 * PI
    }
}

/// `fastmath::atan2` without its libm fallback; `slow` is set where it would fall back.
#[inline(always)]
fn atan2_lane(y: f64, x: f64, slow: &mut bool) -> f64 {
    *slow |= atan2_is_edge(y, x);
    atan2_core(y, x)
}

impl IkProblem {
    /// For every φ of `phis`, in order, the joints of `branch` and the manipulability ω
    /// there: `each(k, Some((solution, ω)))`, or `each(k, None)` where the scalar
    /// [`IkProblem::solve_with_manipulability`] fails (φ outside the feasible set or not
    /// finite, or A on W). Bit-identical to that function (see the module docs).
    pub fn solve_batch(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        each: impl FnMut(usize, Option<(IkSolution, f64)>),
    ) {
        self.solve_batch_on::<true>(Isa::best(), phis, branch, |_| false, each);
    }

    /// [`Self::solve_batch`]'s ω without the joints where the kernel can give it:
    /// `each(k, Some((None, ω)))` on the kernel's lanes, whose joints (not computed) all lie
    /// in [−π, π]; `each(k, Some((Some(solution), ω)))` where the scalar path solved the lane
    /// (its joints as computed); `each(k, None)` where there is no solution. ω, and which
    /// lanes have a solution, are those of [`Self::solve_batch`], bit for bit: the same
    /// operations, and the same lanes handed to the scalar path (only the five atan2 of the
    /// joints are left out, their edge tests kept). For the candidate grid of an arm without
    /// joint limits, which keeps ω and the cells, never the joints: it cut the grid's IK by
    /// about a third (BENCHMARKS.md, "Case 3's wall time, third pass").
    pub(crate) fn solve_batch_omega(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        self.solve_batch_omega_on(Isa::best(), phis, branch, each);
    }

    /// [`Self::solve_batch_joints`] block by block, for the blocks `blocks` of `phis` (φ
    /// `b·LANES..`, at most [`LANES`]; blocks past the end are left out): `each(b, &q)`
    /// with `q[j][l]` joint j of φ `b·LANES + l`, NaN where there is no solution (lanes past
    /// the last φ are not meaningful), the same bits. Where `skip(b)`, the whole block is
    /// NaN unsolved. The DP's rows take the kernel's vectors as they are, each into its
    /// place in the row buffers: no call per φ, no row of joints stored and transposed
    /// after (BENCHMARKS.md, "Case 3's wall time, third pass").
    pub(crate) fn joints_blocks(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        blocks: std::ops::Range<usize>,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, &[Lanes; 7]),
    ) {
        self.joints_blocks_isa(Isa::best(), phis, branch, blocks, skip, each);
    }

    /// [`Self::joints_blocks`] with the copy of the loop compiled for `isa`.
    pub(crate) fn joints_blocks_isa(
        &self,
        isa: Isa,
        phis: &PhiBatch,
        branch: Branch,
        blocks: std::ops::Range<usize>,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, &[Lanes; 7]),
    ) {
        match isa {
            // SAFETY: the CPU has AVX-512F (`available` checked it).
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if isa.available() => unsafe {
                self.joints_blocks_avx512(phis, branch, blocks, skip, each)
            },
            // SAFETY: the CPU has AVX2 (`available` checked it).
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if isa.available() => unsafe {
                self.joints_blocks_avx2(phis, branch, blocks, skip, each)
            },
            _ => self.joints_blocks_lanes(phis, branch, blocks, skip, each),
        }
    }

    /// [`Self::joints_blocks_lanes`] compiled for AVX-512F.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn joints_blocks_avx512(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        blocks: std::ops::Range<usize>,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, &[Lanes; 7]),
    ) {
        self.joints_blocks_lanes(phis, branch, blocks, skip, each);
    }

    /// [`Self::joints_blocks_lanes`] compiled for AVX2.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn joints_blocks_avx2(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        blocks: std::ops::Range<usize>,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, &[Lanes; 7]),
    ) {
        self.joints_blocks_lanes(phis, branch, blocks, skip, each);
    }

    /// The body of [`Self::joints_blocks`]: the loop of [`Self::solve_batch_lanes`]
    /// (joints only) over some blocks, the lanes without a solution set to NaN and those of
    /// the scalar path solved by it, in the block.
    #[inline(always)]
    fn joints_blocks_lanes(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        blocks: std::ops::Range<usize>,
        skip: impl Fn(usize) -> bool,
        mut each: impl FnMut(usize, &[Lanes; 7]),
    ) {
        let signs = BranchSigns {
            side: branch.elbow_side().as_f64(),
            neg1: branch.gk1 == Sign::Neg,
            neg3: branch.gk3 == Sign::Neg,
        };
        let mut blk = Block {
            q: [[0.0; LANES]; 7],
            omega: [0.0; LANES],
            feasible: [false; LANES],
            slow: [false; LANES],
        };
        let end = blocks.end.min(phis.phi.len());
        for b in blocks.start..end {
            if skip(b) {
                each(b, &[[f64::NAN; LANES]; 7]);
                continue;
            }
            let phi = &phis.phi[b];
            self.block::<false, true>(phi, &phis.sin[b], &phis.cos[b], signs, &mut blk);
            for l in 0..LANES.min(phis.len - b * LANES) {
                let q = if !blk.feasible[l] {
                    [f64::NAN; 7]
                } else if blk.slow[l] {
                    let solved = self.solve_with_manipulability(phi[l], branch).ok();
                    solved.map_or([f64::NAN; 7], |(s, _)| s.joints.to_array())
                } else {
                    continue;
                };
                for (j, qj) in q.into_iter().enumerate() {
                    blk.q[j][l] = qj;
                }
            }
            each(b, &blk.q);
        }
    }

    /// [`Self::solve_batch_omega`] with the copy of the loop compiled for `isa`.
    pub(crate) fn solve_batch_omega_on(
        &self,
        isa: Isa,
        phis: &PhiBatch,
        branch: Branch,
        each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        self.solve_batch_isa::<true, false>(isa, phis, branch, |_| false, each);
    }

    /// [`Self::solve_batch`]'s joints only, `each(k, Some(joints))` or `each(k, None)`:
    /// the same kernel without its ω step (the joints' operations are untouched, so the
    /// same bits; the compact grid's recomputation, which does not need ω). Where
    /// `skip(b)` holds, the caller knows that no φ of block `b` (φ `b·LANES..`, at most
    /// [`LANES`]) has a solution: they are reported `None` without solving.
    pub(crate) fn solve_batch_joints(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        mut each: impl FnMut(usize, Option<[f64; 7]>),
    ) {
        self.solve_batch_on::<false>(Isa::best(), phis, branch, skip, |k, s| {
            each(k, s.map(|(s, _)| s.joints.to_array()));
        });
    }

    /// [`Self::solve_batch`] with the copy of the loop compiled for `isa` (the portable one
    /// if the CPU lacks it). Every copy computes the same IEEE operations (no fused
    /// multiply-add: Rust does not contract a·b + c), so the same bits; the tests run each.
    /// With `OMEGA` false the kernel skips ω and reports it as NaN (the joints alone).
    pub(crate) fn solve_batch_on<const OMEGA: bool>(
        &self,
        isa: Isa,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        mut each: impl FnMut(usize, Option<(IkSolution, f64)>),
    ) {
        // With the joints computed every solution carries them (`sol` is never `None`).
        self.solve_batch_isa::<OMEGA, true>(isa, phis, branch, skip, |k, s| {
            each(k, s.and_then(|(sol, w)| sol.map(|sol| (sol, w))));
        });
    }

    /// The dispatch of [`Self::solve_batch_on`] and [`Self::solve_batch_omega_on`]: with
    /// `JOINTS` false the kernel's lanes report no joints (`None`; the scalar path's lanes
    /// still do).
    fn solve_batch_isa<const OMEGA: bool, const JOINTS: bool>(
        &self,
        isa: Isa,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        match isa {
            // SAFETY: the CPU has AVX-512F (`available` checked it).
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 if isa.available() => unsafe {
                self.solve_batch_avx512::<OMEGA, JOINTS>(phis, branch, skip, each)
            },
            // SAFETY: the CPU has AVX2 (`available` checked it).
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 if isa.available() => unsafe {
                self.solve_batch_avx2::<OMEGA, JOINTS>(phis, branch, skip, each)
            },
            _ => self.solve_batch_lanes::<OMEGA, JOINTS>(phis, branch, skip, each),
        }
    }

    /// [`Self::solve_batch_lanes`] compiled for AVX-512F: the [`LANES`] = 8 lanes in one
    /// 512-bit vector instead of two AVX2 ones, 1.5× faster on the candidate grid
    /// (BENCHMARKS.md).
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn solve_batch_avx512<const OMEGA: bool, const JOINTS: bool>(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        self.solve_batch_lanes::<OMEGA, JOINTS>(phis, branch, skip, each);
    }

    /// [`Self::solve_batch_lanes`] compiled for AVX2 (4-wide vectors instead of SSE2's
    /// 2-wide, which is all the default x86-64 target allows): 1.7× faster on the candidate
    /// grid (BENCHMARKS.md).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_batch_avx2<const OMEGA: bool, const JOINTS: bool>(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        self.solve_batch_lanes::<OMEGA, JOINTS>(phis, branch, skip, each);
    }

    /// The body of [`Self::solve_batch`] for the instruction set of the caller.
    #[inline(always)]
    pub(crate) fn solve_batch_lanes<const OMEGA: bool, const JOINTS: bool>(
        &self,
        phis: &PhiBatch,
        branch: Branch,
        skip: impl Fn(usize) -> bool,
        mut each: impl FnMut(usize, Option<(Option<IkSolution>, f64)>),
    ) {
        let signs = BranchSigns {
            side: branch.elbow_side().as_f64(),
            neg1: branch.gk1 == Sign::Neg,
            neg3: branch.gk3 == Sign::Neg,
        };
        let mut out = Block {
            q: [[0.0; LANES]; 7],
            omega: [0.0; LANES],
            feasible: [false; LANES],
            slow: [false; LANES],
        };
        for (b, ((phi, sin), cos)) in phis.phi.iter().zip(&phis.sin).zip(&phis.cos).enumerate() {
            let base = b * LANES;
            if skip(b) {
                for l in 0..LANES.min(phis.len - base) {
                    each(base + l, None);
                }
                continue;
            }
            self.block::<OMEGA, JOINTS>(phi, sin, cos, signs, &mut out);
            for l in 0..LANES.min(phis.len - base) {
                let got = if !out.feasible[l] {
                    None
                } else if out.slow[l] {
                    self.solve_with_manipulability(phi[l], branch)
                        .ok()
                        .map(|(sol, w)| (Some(sol), w))
                } else {
                    let sol = JOINTS.then(|| IkSolution {
                        joints: Joints::new_unchecked(std::array::from_fn(|j| out.q[j][l])),
                        wrist_aligned: false,
                    });
                    Some((sol, if OMEGA { out.omega[l] } else { f64::NAN }))
                };
                each(base + l, got);
            }
        }
    }

    /// The kernel: one block of [`LANES`] candidates, every step as in `planar`, `elbow`,
    /// `wrist`, `finish`/`assemble` and `solve_with_manipulability` (non-aligned path).
    #[inline(always)]
    fn block<const OMEGA: bool, const JOINTS: bool>(
        &self,
        phi: &Lanes,
        sin: &Lanes,
        cos: &Lanes,
        signs: BranchSigns,
        out: &mut Block,
    ) {
        let BranchSigns { side, neg1, neg3 } = signs;
        let g = &self.geometry;
        let (d3, d4) = (g.d3(), g.d4());
        let kk = self.d2_over_sw;
        let [h, v] = self.sw;
        let inv_d4 = self.inv_d4;
        let [n, o, acol] = &self.cols;
        let theta2_base = [self.phi_sm, PI - self.phi_sm];
        for l in 0..LANES {
            let (ph, s, c) = (phi[l], sin[l], cos[l]);
            let mut slow = !(ph > -PI && ph <= PI);
            out.feasible[l] = self.bounds.admits(c);
            // planar
            let a = [kk * (c * h - s * v), kk * (s * h + c * v)];
            let aw = [h - a[0], v - a[1]];
            let m2 = aw[0] * aw[0] + aw[1] * aw[1];
            slow |= !(m2 > 0.0);
            let k_tri = 0.5 * (d3 * d3 + m2 - d4 * d4);
            let disc = d3 * d3 * m2 - k_tri * k_tri;
            slow |= disc < 0.0;
            let inv_m2 = 1.0 / m2;
            let along = k_tri * inv_m2;
            let across = disc.sqrt() * inv_m2;
            // elbow
            let sa = side * across;
            let ae = [along * aw[0] - sa * aw[1], sa * aw[0] + along * aw[1]];
            let ew = [aw[0] - ae[0], aw[1] - ae[1]];
            let qn = (ew[0] * ew[0] + ew[1] * ew[1]) * inv_d4 * inv_d4;
            let inv_ew = inv_d4 * (1.5 - 0.5 * qn);
            // Without the joints (`JOINTS` false) only the atan2's edge tests are kept, so
            // that the same lanes go to the scalar path; the wraps left out cannot set `slow`
            // (their arguments are finite and within ±3π: an atan2 plus at most π).
            let angle = |y: f64, x: f64, slow: &mut bool| {
                if JOINTS {
                    atan2_lane(y, x, slow)
                } else {
                    *slow |= atan2_is_edge(y, x);
                    0.0
                }
            };
            let theta3 = angle(
                a[0] * ae[1] - a[1] * ae[0],
                a[0] * ae[0] + a[1] * ae[1],
                &mut slow,
            );
            let theta4 = angle(
                ae[0] * ew[0] + ae[1] * ew[1],
                -(ae[0] * ew[1] - ae[1] * ew[0]),
                &mut slow,
            );
            let (c234, s234) = (-ew[1] * inv_ew, ew[0] * inv_ew);
            let [ax, ay, az] = [
                c234 * acol.u + s234 * acol.z,
                c234 * acol.z - s234 * acol.u,
                acol.k,
            ];
            // wrist
            let x4 = |col: &SplitColumn| c234 * col.u + s234 * col.z;
            let y4 = |col: &SplitColumn| c234 * col.z - s234 * col.u;
            let s6_sq = ax * ax + az * az;
            slow |= s6_sq <= WRIST_ALIGNED_TOL * WRIST_ALIGNED_TOL;
            let n47 = [x4(n), y4(n), n.k];
            let o47 = [x4(o), y4(o), o.k];
            let t6 = angle(s6_sq.sqrt(), ay, &mut slow);
            let t5 = angle(az, ax, &mut slow);
            let inv_n6 = 1.5 - 0.5 * (s6_sq + ay * ay);
            let c6 = ay * inv_n6;
            let m0 = [ax * c6, -s6_sq * inv_n6, az * c6];
            let m2v = [az, 0.0, -ax];
            let dot3 = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
            let s7 = dot3(m2v, n47) - dot3(m0, o47);
            let c7 = dot3(m0, n47) + dot3(m2v, o47);
            let t7 = angle(s7, c7, &mut slow);
            if JOINTS {
                // GK3 = −1: (θ5 + π, −θ6, θ7 + π).
                let (t5, t6, t7) = if neg3 {
                    (wrap1(t5 + PI, &mut slow), -t6, wrap1(t7 + PI, &mut slow))
                } else {
                    (t5, t6, t7)
                };
                // GK1 = −1: the mirror of plane P.
                let q = if neg1 {
                    [
                        self.theta1[1],
                        wrap1(theta2_base[1] - ph, &mut slow),
                        -theta3,
                        wrap1(-theta4 - PI, &mut slow),
                        wrap1(t5 + PI, &mut slow),
                        t6,
                        t7,
                    ]
                } else {
                    [
                        self.theta1[0],
                        wrap1(ph + theta2_base[0], &mut slow),
                        theta3,
                        theta4,
                        t5,
                        t6,
                        t7,
                    ]
                };
                for j in 0..7 {
                    out.q[j][l] = q[j];
                }
            }
            // ω, non-aligned wrist.
            if OMEGA {
                let n6 = s6_sq + ay * ay;
                let w = WristSq {
                    s5: az * az / s6_sq,
                    c5: ax * ax / s6_sq,
                    s6: s6_sq / n6,
                    c6: ay * ay / n6,
                };
                out.omega[l] = omega_planar(h, a, ae, ew, w);
            }
            out.slow[l] = slow;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::Arm;
    use crate::fk::fk;
    use crate::ik::recover;
    use crate::pose::Pose;
    use crate::resolver::candidates::phi_grid;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Batch against scalar on every φ of `phis` and every branch: identical bits or no
    /// solution on both paths. Returns the (solved, unsolved) counts.
    fn compare(prob: &IkProblem, phis: &[f64]) -> (usize, usize) {
        let batch = PhiBatch::new(phis);
        let (mut solved, mut none) = (0, 0);
        // Every copy of the loop this CPU runs (AVX-512, AVX2, portable).
        let isas = Isa::available_all();
        for (branch, isa) in Branch::ALL
            .into_iter()
            .flat_map(|b| isas.iter().map(move |&i| (b, i)))
        {
            let mut seen = 0;
            let check = |k: usize, got: Option<(IkSolution, f64)>| {
                assert_eq!(k, seen);
                seen += 1;
                let want = prob.solve_with_manipulability(phis[k], branch).ok();
                match (got, want) {
                    (Some((a, wa)), Some((b, wb))) => {
                        let (qa, qb) = (a.joints.to_array(), b.joints.to_array());
                        for j in 0..7 {
                            assert_eq!(
                                qa[j].to_bits(),
                                qb[j].to_bits(),
                                "joint {j} at φ = {} on {branch}: {} vs {}",
                                phis[k],
                                qa[j],
                                qb[j]
                            );
                        }
                        assert_eq!(wa.to_bits(), wb.to_bits(), "ω at φ = {}", phis[k]);
                        assert_eq!(a.wrist_aligned, b.wrist_aligned);
                        solved += 1;
                    }
                    (None, None) => none += 1,
                    (g, w) => panic!("φ = {} on {branch}: batch {g:?}, scalar {w:?}", phis[k]),
                }
            };
            prob.solve_batch_on::<true>(isa, &batch, branch, |_| false, check);
            assert_eq!(seen, phis.len());
            // The joints-only copy (no ω): the same joints, the same lanes without one.
            let mut seen = 0;
            prob.solve_batch_on::<false>(
                isa,
                &batch,
                branch,
                |_| false,
                |k, got| {
                    assert_eq!(k, seen);
                    seen += 1;
                    let want = prob.solve_with_manipulability(phis[k], branch).ok();
                    let bits = |s: Option<(IkSolution, f64)>| {
                        s.map(|(s, _)| s.joints.to_array().map(f64::to_bits))
                    };
                    assert_eq!(bits(got), bits(want), "φ = {} on {branch}", phis[k]);
                },
            );
            assert_eq!(seen, phis.len());
            // Block by block: the scalar joints, NaN where there is no solution; skipped
            // blocks NaN; blocks past the end left out.
            let nb = batch.phi.len();
            let mut seen = 0;
            prob.joints_blocks_isa(
                isa,
                &batch,
                branch,
                0..nb + 3,
                |_| false,
                |b, q| {
                    assert_eq!(b, seen);
                    seen += 1;
                    for l in 0..LANES.min(phis.len() - b * LANES) {
                        let phi = phis[b * LANES + l];
                        let want = prob.solve_with_manipulability(phi, branch).ok();
                        let want = want.map_or([f64::NAN; 7], |(s, _)| s.joints.to_array());
                        for j in 0..7 {
                            assert_eq!(q[j][l].to_bits(), want[j].to_bits(), "φ = {phi}");
                        }
                    }
                },
            );
            assert_eq!(seen, nb);
            prob.joints_blocks_isa(
                isa,
                &batch,
                branch,
                1..nb,
                |_| true,
                |b, q| {
                    assert!(b >= 1 && q.as_flattened().iter().all(|x| x.is_nan()));
                },
            );
            // The ω-only copy: the same ω and the same lanes with a solution; its kernel
            // lanes (no joints) have the scalar joints within [−π, π], its scalar lanes
            // the scalar joints.
            let mut seen = 0;
            prob.solve_batch_omega_on(isa, &batch, branch, |k, got| {
                assert_eq!(k, seen);
                seen += 1;
                let want = prob.solve_with_manipulability(phis[k], branch).ok();
                match (got, want) {
                    (Some((sol, wa)), Some((b, wb))) => {
                        assert_eq!(wa.to_bits(), wb.to_bits(), "ω at φ = {}", phis[k]);
                        let qb = b.joints.to_array();
                        match sol {
                            Some(a) => assert_eq!(
                                a.joints.to_array().map(f64::to_bits),
                                qb.map(f64::to_bits)
                            ),
                            None => assert!(
                                qb.iter().all(|q| (-PI..=PI).contains(q)) && !b.wrist_aligned,
                                "φ = {} on {branch}: {qb:?}",
                                phis[k]
                            ),
                        }
                    }
                    (None, None) => {}
                    (g, w) => panic!("φ = {} on {branch}: ω-only {g:?}, scalar {w:?}", phis[k]),
                }
            });
            assert_eq!(seen, phis.len());
        }
        (solved, none)
    }

    #[test]
    fn bit_identical_to_scalar_on_random_poses_and_a_grid() {
        let arm = Arm::paper();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        // 1440 is the resolver's default grid; 37 leaves a partial last block.
        let grids = [phi_grid(1440), phi_grid(37)];
        let (mut solved, mut none, mut poses) = (0, 0, 0);
        while poses < 200 {
            let q: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
            let pose = fk(&arm, &Joints::try_new(q).unwrap());
            let Ok(prob) = IkProblem::new(&arm, &pose) else {
                continue;
            };
            poses += 1;
            for g in &grids {
                let (s, n) = compare(&prob, g);
                solved += s;
                none += n;
            }
        }
        // Both outcomes must have been exercised for the test to mean anything.
        assert!(
            solved > 1_000_000 && none > 10_000,
            "{solved} solved, {none} not"
        );
    }

    #[test]
    fn bit_identical_at_the_edges() {
        let arm = Arm::paper();
        // Aligned wrist: a pose recovered from θ6 = 0 (the scalar path's special case).
        let q = Joints::try_new([0.3, 0.4, 0.5, 0.6, 0.7, 0.0, 0.2]).unwrap();
        let r = recover(&arm, &q).unwrap();
        let prob = IkProblem::new(&arm, &fk(&arm, &q)).unwrap();
        let batch = PhiBatch::new(&[r.phi]);
        let mut aligned = 0;
        for branch in Branch::ALL {
            prob.solve_batch(&batch, branch, |_, got| {
                if got.is_some_and(|(s, _)| s.wrist_aligned) {
                    aligned += 1;
                }
            });
        }
        assert!(aligned > 0, "the aligned-wrist route was not taken");
        compare(&prob, &[r.phi, r.phi + 1e-12, -r.phi, 0.0, PI, -PI]);

        // Boundary of the feasible set: |SW| = 20 mm (φ_lo > 0, φ_hi = π) and |SW| = 45 mm
        // (φ_lo = 0, φ_hi < π); at, just inside and just outside each bound, and
        // infeasible φ beyond them.
        for (x, rpy) in [(20.0, [0.1, -0.4, 0.9]), (45.0, [-0.7, 0.2, 2.1])] {
            let pose = Pose::from_xyz_rpy([x, 0.0, 10.0, rpy[0], rpy[1], rpy[2]]).unwrap();
            let prob = IkProblem::new(&arm, &pose).unwrap();
            let f = prob.feasible();
            assert!(f.lo() > 0.0 || f.hi() < PI, "{f}");
            let mut phis = vec![0.0, 0.5 * f.lo(), 0.5 * (f.hi() + PI), PI];
            for b in [f.lo(), f.hi()] {
                for d in [-1e-6, -1e-9, -1e-13, 0.0, 1e-13, 1e-9, 1e-6] {
                    phis.push(b + d);
                    phis.push(-(b + d));
                }
            }
            let (solved, none) = compare(&prob, &phis);
            assert!(solved > 0 && none > 0, "{f}: {solved} solved, {none} not");
            // Angles outside (−π, π] take the scalar path's own reduction.
            // and angles that are not finite have no solution on either.
            let (_, none) = compare(&prob, &[7.0, -9.5, 1e5, 4.0 * PI, f64::NAN, f64::INFINITY]);
            assert!(none >= 16);
        }
        assert!(PhiBatch::new(&[]).is_empty());
    }
}
