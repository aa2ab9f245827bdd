//! The Newton iteration of [`super::solve`] from the nominal seed, made cheap (issue 21,
//! "polished one-branch IK ≤ 1 µs"; `benches/chain.rs`, "ik one branch, calibrated arm,
//! Newton from the seed converges", and BENCHMARKS.md, "Exact IK on calibrated arms:
//! structured Newton steps": the polished IK 0.81-0.92× main's time in two runs, this
//! step's FK 53-62 ns against 157-193 ns for [`Chain::frames`]):
//!
//! - the FK of each step is [`Chain::frames4`] (the products reassociated, 4-lane columns),
//!   the residual's `atan2` the fast one ([`crate::fastmath::atan2`]), the Jacobian built
//!   from those frames only when a step needs a new factorisation;
//! - the 7 × 7 system [J₆; ∇φ] dq = r is solved as 6 × 6: the φ row has two nonzeros (φ
//!   depends on q₁, q₂ only, W held at the target's), so it eliminates the one of q₁, q₂
//!   with the larger coefficient first (growth ≤ 2: the other coefficient is the smaller);
//! - a step reuses the last factorisation (a chord step) when that is predicted to
//!   converge at once: after a Newton step from q_f, J at q differs from J(q_f) by about
//!   the step, so the chord step's residual is ~ratio·|r(q)|, ratio = |r(q)| / |r(q_f)|
//!   (from 5e-3 at the seed: two Newton steps, then one chord step to 1e-14).
//!
//! - when a full step does not lower the residual near an aligned pair of axes (shoulder
//!   1-3, wrist 5-7), the same step in polar coordinates ([`super::polar`]);
//! - if that fails too, a watchdog (Chamberlain et al.'s non-monotone line search in its
//!   simplest form): the step is taken once if it raises |r|² by at most
//!   [`WATCH_GROWTH`], and kept if [`WATCH_STEPS`] more steps bring |r|² below its value
//!   before it, else the iteration goes back to the point before it. Where W is near
//!   axis 1, φ hardly changes along the self-motion, the nominal seed is up to ~0.3 rad
//!   off along it, and the straight Newton step to the solution passes a residual ~5×
//!   the seed's (bench cases 223, 238).
//!
//! Together these took the damped (LM) trial steps over the bench's 246 direct cases from
//! 292 in 11 cases to 10 in 1 (BENCHMARKS.md, "Exact IK on calibrated arms: polar steps
//! and a watchdog").
//!
//! The residual, the convergence test and the tolerance are those of [`super::solve`],
//! evaluated at the returned joints; apart from the watchdog's one step, a step is kept
//! only if it lowers the residual (as there). When a full step does not, or the iteration
//! is slow, the iteration continues with the damped one of
//! [`super::solve::iterate_from`] from the best point reached.

use super::kin::{log_so3_with, Frames4, PlainSinCos, SinCos7, V4};
use super::polar;
use super::solve::{iterate_from, Seventh, TOLERANCE};
use super::{Chain, ChainError, ExactIk, Transform};
use crate::fastmath::atan2;
use crate::joints::wrap_to_pi;
use nalgebra::{Matrix3, Vector3};

/// Steps of this iteration before the damped one takes over (3-4 in the common case).
const FAST_ITERATIONS: usize = 10;

/// The predicted residual norm of a chord step (module docs) below which it is taken: the
/// tolerance's order (1e-12 per component) with a margin.
const CHORD_PREDICTED: f64 = 2e-13;

/// When a full step does not lower the residual, the damped iteration starts at λ = this
/// times the largest diagonal entry of JᵀJ (Nielsen's start; from 1e-9 it took ~6 failed
/// trial steps, each an evaluation and a Cholesky solve, to reach a λ that damps).
const LAMBDA_HANDOVER: f64 = 1e-3;

/// The watchdog (module docs): a full step that raises |r|² by at most this factor is
/// taken once, if [`WATCH_STEPS`] more steps then bring it below its value before.
const WATCH_GROWTH: f64 = 100.0;

/// Steps after the watchdog's step to get below the residual before it.
const WATCH_STEPS: usize = 2;

/// The target of one solve.
struct Goal {
    /// The target rotation's columns.
    r: [V4; 3],
    p: V4,
    w: Vector3<f64>,
    phi: f64,
}

/// The residual at one q, with the frames it came from.
#[derive(Clone, Copy)]
struct Eval4 {
    f: Frames4,
    r: [f64; 7],
    /// ∂φ/∂q₁, ∂φ/∂q₂.
    g: [f64; 2],
    /// |r|².
    cost: f64,
    pos: f64,
    rot: f64,
    phi: f64,
}

impl Eval4 {
    const ZERO: Eval4 = Eval4 {
        f: Frames4 {
            origins: [V4::ZERO; 7],
            axes: [V4::ZERO; 7],
            tcp: [V4::ZERO; 4],
        },
        r: [0.0; 7],
        g: [0.0; 2],
        cost: 0.0,
        pos: 0.0,
        rot: 0.0,
        phi: 0.0,
    };
}

impl Chain {
    /// The residual of [`super::solve`] at `q`, written into `e` (in place: the loop keeps
    /// two and swaps indices, no 700-byte moves); false where φ is undefined.
    #[inline(always)]
    fn eval4(&self, q: &[f64; 7], goal: &Goal, sc: impl SinCos7, e: &mut Eval4) -> bool {
        e.f = self.frames4(q, sc);
        let f = &e.f;
        let o = [f.origins[0].v3(), f.origins[1].v3(), f.origins[2].v3()];
        let a = [f.axes[0].v3(), f.axes[1].v3(), f.axes[2].v3()];
        let Some(g) = self.phi_with(&o, &a, &goal.w, atan2) else {
            return false;
        };
        // R*·Rᵀ by columns: column j = Σₖ R*[:, k]·R[j, k].
        let t = &f.tcp;
        let col = |j: usize| {
            goal.r[0]
                .scale(t[0].0[j])
                .add(goal.r[1].scale(t[1].0[j]))
                .add(goal.r[2].scale(t[2].0[j]))
        };
        let (c0, c1, c2) = (col(0).0, col(1).0, col(2).0);
        let m = Matrix3::new(
            c0[0], c1[0], c2[0], c0[1], c1[1], c2[1], c0[2], c1[2], c2[2],
        );
        let er = log_so3_with(&m, atan2);
        let ep = goal.p.sub(t[3]).0;
        let eph = wrap_to_pi(goal.phi - g.phi);
        let inv = 1.0 / self.scale;
        e.r = [er.x, er.y, er.z, ep[0] * inv, ep[1] * inv, ep[2] * inv, eph];
        e.cost = e.r.iter().map(|x| x * x).sum();
        e.pos = (ep[0] * ep[0] + ep[1] * ep[1] + ep[2] * ep[2]).sqrt();
        e.rot = er.norm();
        e.phi = eph.abs();
        e.g = g.d;
        true
    }
}

/// The factorisation of the Newton system [J₆; g₁ g₂ 0 … 0] (J₆ the TCP Jacobian, linear
/// rows / L): the φ row eliminates column `c` (the larger of |g₁|, |g₂|), leaving a 6 × 6
/// system in the other joints (column `o` first, then joints 3-7), factored by Gaussian
/// elimination with partial pivoting.
struct Lu {
    /// The eliminated matrix's rows: U on and right of the diagonal (the rest unused).
    u: [[f64; 8]; 6],
    /// `l[k][i]`: the multiplier of row i at step k.
    l: [[f64; 8]; 6],
    piv: [usize; 6],
    inv_diag: [f64; 6],
    c: usize,
    o: usize,
    /// Column c of J₆.
    jc: [f64; 6],
    go: f64,
    gc_inv: f64,
}

/// Column k of J₆: [aₖ; aₖ × (p − oₖ)/L].
#[inline(always)]
fn jac_col(f: &Frames4, k: usize, inv: f64) -> [f64; 6] {
    let a = f.axes[k].0;
    let d = f.tcp[3].sub(f.origins[k]).0;
    [
        a[0],
        a[1],
        a[2],
        (a[1] * d[2] - a[2] * d[1]) * inv,
        (a[2] * d[0] - a[0] * d[2]) * inv,
        (a[0] * d[1] - a[1] * d[0]) * inv,
    ]
}

impl Lu {
    const ZERO: Lu = Lu {
        u: [[0.0; 8]; 6],
        l: [[0.0; 8]; 6],
        piv: [0; 6],
        inv_diag: [0.0; 6],
        c: 0,
        o: 1,
        jc: [0.0; 6],
        go: 0.0,
        gc_inv: 0.0,
    };

    /// The factorisation at `e`, in place; false if singular.
    #[inline(always)]
    fn factor(&mut self, e: &Eval4, inv: f64) -> bool {
        let [g0, g1] = e.g;
        let (c, o) = if g1.abs() >= g0.abs() { (1, 0) } else { (0, 1) };
        let (gc, go) = (e.g[c], e.g[o]);
        if !(gc != 0.0) {
            return false;
        }
        let gc_inv = 1.0 / gc;
        let ratio = go * gc_inv;
        let cols: [[f64; 6]; 7] = std::array::from_fn(|k| jac_col(&e.f, k, inv));
        let jc = cols[c];
        let mut m = [[0.0f64; 8]; 6];
        for (i, row) in m.iter_mut().enumerate() {
            row[0] = cols[o][i] - jc[i] * ratio;
            for j in 0..5 {
                row[1 + j] = cols[2 + j][i];
            }
        }
        let mut l = [[0.0f64; 8]; 6];
        let mut piv = [0usize; 6];
        let mut inv_diag = [0.0f64; 6];
        for k in 0..6 {
            let mut p = k;
            for i in k + 1..6 {
                if m[i][k].abs() > m[p][k].abs() {
                    p = i;
                }
            }
            if !(m[p][k] != 0.0) {
                return false;
            }
            m.swap(k, p);
            piv[k] = p;
            let d = 1.0 / m[k][k];
            inv_diag[k] = d;
            let pivot = m[k];
            for i in k + 1..6 {
                let f = m[i][k] * d;
                l[k][i] = f;
                // Whole rows of 8 (a fixed length vectorises); columns ≤ k are not read
                // again.
                for (x, y) in m[i].iter_mut().zip(pivot.iter()) {
                    *x -= f * y;
                }
            }
        }
        *self = Lu {
            u: m,
            l,
            piv,
            inv_diag,
            c,
            o,
            jc,
            go,
            gc_inv,
        };
        true
    }

    /// dq with [J₆; g] dq = r.
    #[inline(always)]
    fn solve(&self, r: &[f64; 7]) -> [f64; 7] {
        let s = r[6] * self.gc_inv;
        let mut b: [f64; 6] = std::array::from_fn(|i| r[i] - self.jc[i] * s);
        for k in 0..6 {
            b.swap(k, self.piv[k]);
            let bk = b[k];
            for i in k + 1..6 {
                b[i] -= self.l[k][i] * bk;
            }
        }
        let mut y = [0.0f64; 6];
        for k in (0..6).rev() {
            let mut acc = b[k];
            for j in k + 1..6 {
                acc -= self.u[k][j] * y[j];
            }
            y[k] = acc * self.inv_diag[k];
        }
        let mut dq = [0.0f64; 7];
        dq[self.o] = y[0];
        dq[2..].copy_from_slice(&y[1..]);
        dq[self.c] = (r[6] - self.go * y[0]) * self.gc_inv;
        dq
    }
}

fn converged(e: &Eval4, scale: f64) -> bool {
    e.rot <= TOLERANCE && e.phi <= TOLERANCE && e.pos <= TOLERANCE * scale
}

/// The two evaluations of the loop, current and trial.
fn split(ev: &mut [Eval4; 2], cur: usize) -> (&Eval4, &mut Eval4) {
    let [a, b] = ev;
    if cur == 0 {
        (a, b)
    } else {
        (b, a)
    }
}

fn goal_of(t: &Transform, w: &Vector3<f64>, phi: f64) -> Goal {
    let c = |j: usize| V4([t.r[(0, j)], t.r[(1, j)], t.r[(2, j)], 0.0]);
    Goal {
        r: [c(0), c(1), c(2)],
        p: V4::of(&t.p),
        w: *w,
        phi,
    }
}

/// The iteration (module docs) from `seed` for the TCP at `t`, W at `w` and φ = `phi`.
#[inline(always)]
pub(super) fn newton_on(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
    seed: &[f64; 7],
    sc: impl SinCos7,
) -> Result<ExactIk, ChainError> {
    let goal = goal_of(t, w, phi);
    let inv = 1.0 / chain.scale;
    let mut q = *seed;
    let mut ev = [Eval4::ZERO; 2];
    let mut cur = 0;
    if !chain.eval4(&q, &goal, sc, &mut ev[0]) {
        return Err(ChainError::PhiUndefined { iteration: 0 });
    }
    let mut lu = Lu::ZERO;
    // Whether `lu` was factored at the previous point, and the residual ratio of the step
    // from there.
    let mut fresh = false;
    let mut ratio = 1.0f64;
    let mut it = 0;
    // The watchdog's saved point: q before the step that raised the residual, its |r|²,
    // and the steps left to get below that.
    let mut watch: Option<([f64; 7], f64, usize)> = None;
    // None: converged; Some(λ): hand over to the damped iteration starting at λ (relative).
    let handover = loop {
        let (e, en) = split(&mut ev, cur);
        if converged(e, chain.scale) {
            break None;
        }
        if it >= FAST_ITERATIONS {
            if let Some((qs, _, _)) = watch {
                q = qs;
            }
            break Some(0.0);
        }
        it += 1;
        // The chord step's residual is about ratio·|r| (module docs): reuse the
        // factorisation only when that is below the tolerance.
        let chord = fresh && ratio * e.cost.sqrt() <= CHORD_PREDICTED;
        if !chord && !lu.factor(e, inv) {
            break Some(LAMBDA_HANDOVER);
        }
        let dq = lu.solve(&e.r);
        if !dq.iter().all(|x| x.is_finite()) {
            break Some(LAMBDA_HANDOVER);
        }
        let mut qn: [f64; 7] = std::array::from_fn(|i| q[i] + dq[i]);
        let better = |en: &Eval4| en.cost < e.cost || converged(en, chain.scale);
        let mut valid = chain.eval4(&qn, &goal, sc, en);
        let mut ok = valid && better(en);
        if !ok && !chord {
            // Near an aligned pair of axes: the same step in polar coordinates
            // (`super::polar`).
            if let Some(qp) = polar::retract(&e.f, &q, &dq) {
                qn = qp;
                valid = chain.eval4(&qn, &goal, sc, en);
                ok = valid && better(en);
            }
        }
        // The watchdog (module docs): one step may raise the residual.
        let mut relaxed = false;
        if !ok && !chord && valid && watch.is_none() && en.cost < WATCH_GROWTH * e.cost {
            watch = Some((q, e.cost, WATCH_STEPS));
            ok = true;
            relaxed = true;
        }
        if ok {
            if !relaxed {
                if let Some((qs, c0, left)) = &mut watch {
                    if en.cost < *c0 {
                        watch = None;
                    } else if *left == 0 {
                        // Not below the point before the watchdog's step: back there.
                        q = *qs;
                        break Some(LAMBDA_HANDOVER);
                    } else {
                        *left -= 1;
                    }
                }
            }
            ratio = (en.cost / e.cost).sqrt();
            fresh = !chord;
            q = qn;
            cur = 1 - cur;
        } else if chord {
            // A chord step that fails: factor afresh at q.
            fresh = false;
        } else {
            if let Some((qs, _, _)) = watch {
                q = qs;
            }
            break Some(LAMBDA_HANDOVER);
        }
    };
    if let Some(lambda) = handover {
        return iterate_from(chain, t, w, Seventh::Phi(phi), &q, TOLERANCE, it, lambda);
    }
    let e = &ev[cur];
    Ok(ExactIk {
        joints: q,
        iterations: it,
        damped_steps: 0,
        position_mm: e.pos,
        rotation_rad: e.rot,
        phi_rad: e.phi,
    })
}

/// The pieces of [`newton_on`] for `benches/chain.rs`: `what` = 0: the FK (the TCP's
/// x), 1: the residual at `q` (its |r|²), 2: the residual, one factorisation and solve
/// (dq's first entry).
#[doc(hidden)]
#[must_use]
pub fn bench_step(
    chain: &Chain,
    target: &crate::pose::Pose,
    phi: f64,
    q: &[f64; 7],
    what: u8,
) -> f64 {
    #[inline(always)]
    fn run(
        chain: &Chain,
        target: &crate::pose::Pose,
        phi: f64,
        q: &[f64; 7],
        what: u8,
        sc: impl SinCos7,
    ) -> f64 {
        if what == 0 {
            return chain.frames4(q, sc).tcp[3].0[0];
        }
        let t = Transform::of(target);
        let w = t.apply(&chain.wrist_in_tool);
        let goal = goal_of(&t, &w, phi);
        let mut e = Eval4::ZERO;
        if !chain.eval4(q, &goal, sc, &mut e) {
            return f64::NAN;
        }
        if what == 1 {
            return e.cost;
        }
        let mut lu = Lu::ZERO;
        if !lu.factor(&e, 1.0 / chain.scale) {
            return f64::NAN;
        }
        lu.solve(&e.r)[0]
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn avx2(
        chain: &Chain,
        target: &crate::pose::Pose,
        phi: f64,
        q: &[f64; 7],
        what: u8,
    ) -> f64 {
        // SAFETY: the caller checked AVX2.
        run(chain, target, phi, q, what, unsafe {
            super::kin::AvxSinCos::new()
        })
    }
    #[cfg(target_arch = "x86_64")]
    if crate::isa::Isa::Avx2.available() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { avx2(chain, target, phi, q, what) };
    }
    run(chain, target, phi, q, what, PlainSinCos)
}

/// [`newton_on`] compiled with AVX2 (no FMA: the same bits as the portable copy).
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn newton_avx2(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
    seed: &[f64; 7],
) -> Result<ExactIk, ChainError> {
    // SAFETY: the caller guarantees AVX2 (this function's contract), all a token needs.
    newton_on(chain, t, w, phi, seed, unsafe {
        super::kin::AvxSinCos::new()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::ChainJoint;

    fn chain() -> Chain {
        let joints: [ChainJoint; 7] = std::array::from_fn(|i| {
            let f = i as f64 + 1.0;
            let xyz = [
                2.0 * (f * 0.7).sin(),
                1.5 * (f * 1.3).cos(),
                150.0 + 10.0 * f,
            ];
            let rpy = [
                0.01 * (f * 2.1).sin()
                    + if i % 2 == 1 {
                        std::f64::consts::FRAC_PI_2 + 0.003
                    } else {
                        0.0
                    },
                -0.008 * (f * 0.9).cos(),
                0.009 * (f * 1.7).sin(),
            ];
            ChainJoint::new(i, xyz, rpy, [0.0, 0.0, 1.0]).unwrap()
        });
        let tool = Transform::from_xyz_rpy([3.0, -2.0, 60.0], [0.1, 0.2, -0.3]);
        Chain::new(joints, tool).unwrap()
    }

    /// The structured 6 × 6 solve (φ row eliminated first) gives nalgebra's LU solution of
    /// the 7 × 7 system built independently (`Chain::eval`: `frames`, libm atan2), and
    /// the residual equals that of `Chain::eval` to round-off.
    #[test]
    fn structured_solve_is_the_lu_solution_of_the_full_system() {
        let c = chain();
        let mut x = 0.37f64;
        let mut next = || {
            x = (x * 9301.0 + 0.4927).fract();
            x * 2.0 - 1.0
        };
        let mut checked = 0;
        for _ in 0..500 {
            let q0: [f64; 7] = std::array::from_fn(|_| next() * 3.0);
            let target = Transform::of(&c.fk(&q0));
            let w = target.apply(&c.wrist_in_tool);
            let phi = c.phi(&q0).unwrap_or(0.3) + 0.01 * next();
            let q: [f64; 7] = std::array::from_fn(|i| q0[i] + 0.01 * next());
            let Ok(e) = c.eval(&q, &target, &w, Seventh::Phi(phi), 0) else {
                continue;
            };
            let Some(want) = e.jac.lu().solve(&e.r) else {
                continue;
            };
            let goal = goal_of(&target, &w, phi);
            let mut f = Eval4::ZERO;
            assert!(c.eval4(&q, &goal, PlainSinCos, &mut f));
            for i in 0..7 {
                assert!(
                    (f.r[i] - e.r[i]).abs() <= 1e-12,
                    "{i}: {} {}",
                    f.r[i],
                    e.r[i]
                );
            }
            let mut lu = Lu::ZERO;
            assert!(lu.factor(&f, 1.0 / c.scale));
            let got = lu.solve(&f.r);
            // Both solve systems equal to round-off; the difference is the condition
            // number times that.
            let cond = e.jac.norm() * e.jac.try_inverse().map_or(f64::INFINITY, |m| m.norm());
            if cond > 1e4 {
                continue;
            }
            let scale = want.norm().max(1e-300);
            let diff = (0..7)
                .map(|i| (got[i] - want[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(
                diff <= 1e-11 * cond * scale,
                "{diff:e} vs {scale:e}, cond {cond:e}"
            );
            checked += 1;
        }
        assert!(checked > 300, "{checked}");
    }

    /// The AVX2 and the portable copies of the iteration give the same bits.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_portable_iterations_agree_to_the_bit() {
        if !crate::isa::Isa::Avx2.available() {
            return;
        }
        let c = chain();
        let mut x = 0.61f64;
        let mut next = || {
            x = (x * 9301.0 + 0.4927).fract();
            x * 2.0 - 1.0
        };
        for _ in 0..300 {
            let q0: [f64; 7] = std::array::from_fn(|_| next() * 3.0);
            let target = Transform::of(&c.fk(&q0));
            let w = target.apply(&c.wrist_in_tool);
            let Some(phi) = c.phi(&q0) else { continue };
            let seed: [f64; 7] = std::array::from_fn(|i| q0[i] + 0.005 * next());
            let plain = newton_on(&c, &target, &w, phi, &seed, PlainSinCos);
            // SAFETY: the CPU has AVX2 (checked above).
            let avx = unsafe { newton_avx2(&c, &target, &w, phi, &seed) };
            match (plain, avx) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.joints.map(f64::to_bits), b.joints.map(f64::to_bits));
                    assert_eq!(a.iterations, b.iterations);
                }
                (Err(_), Err(_)) => {}
                (a, b) => panic!("{a:?} vs {b:?}"),
            }
        }
    }

    /// Near the wrist's alignment (|q₆| = 0.03) with the seed's split between q₅ and q₇
    /// off by 0.8 rad along the circle (their sum kept), the full step in polar
    /// coordinates (`super::polar`) lands far closer than the additive one: a check of
    /// the chart, σ included (with the wrong sense of the alignment it is no better).
    #[test]
    fn polar_step_beats_the_additive_one_near_the_wrist_alignment() {
        let ideal =
            crate::robot::Robot::new(crate::Geometry::new(150.0, 280.0, 240.0, 120.0).unwrap())
                .with_tool(crate::Pose::from_xyz_rpy([0.0, 5.0, 60.0, 0.0, 0.2, 0.0]).unwrap());
        let corr: [[f64; 6]; 7] = std::array::from_fn(|i| {
            let f = i as f64 + 1.0;
            let v = |k: f64| (f * k).sin();
            [
                v(0.7),
                v(1.1),
                v(1.9),
                0.005 * v(2.3),
                0.005 * v(2.9),
                0.005 * v(3.7),
            ]
        });
        let c = ideal
            .with_corrections(&corr)
            .unwrap()
            .chain()
            .unwrap()
            .clone();
        let mut x = 0.43f64;
        let mut next = || {
            x = (x * 9301.0 + 0.4927).fract();
            x * 2.0 - 1.0
        };
        let (mut tried, mut better) = (0, 0);
        for k in 0..200 {
            let mut sol: [f64; 7] = std::array::from_fn(|_| next() * 2.5);
            sol[1] = 0.6 + 0.8 * next().abs();
            sol[3] = 0.5 + next().abs();
            sol[5] = if k % 2 == 0 { 0.03 } else { -0.03 };
            let target = Transform::of(&c.fk(&sol));
            let w = target.apply(&c.wrist_in_tool);
            let Some(phi) = c.phi(&sol) else { continue };
            let f = c.frames4(&sol, PlainSinCos);
            let a = (f.axes[4].0, f.axes[6].0);
            let sigma = (a.0[0] * a.1[0] + a.0[1] * a.1[1] + a.0[2] * a.1[2]).signum();
            let mut seed = sol;
            seed[4] += 0.8;
            seed[6] -= sigma * 0.8;
            let goal = goal_of(&target, &w, phi);
            let mut e = Eval4::ZERO;
            let mut lu = Lu::ZERO;
            if !c.eval4(&seed, &goal, PlainSinCos, &mut e) || !lu.factor(&e, 1.0 / c.scale) {
                continue;
            }
            let dq = lu.solve(&e.r);
            let add: [f64; 7] = std::array::from_fn(|i| seed[i] + dq[i]);
            let Some(pol) = polar::retract(&e.f, &seed, &dq) else {
                continue;
            };
            let (mut ea, mut ep) = (Eval4::ZERO, Eval4::ZERO);
            if !c.eval4(&add, &goal, PlainSinCos, &mut ea)
                || !c.eval4(&pol, &goal, PlainSinCos, &mut ep)
            {
                continue;
            }
            tried += 1;
            better += usize::from(16.0 * ep.cost < ea.cost && 100.0 * ep.cost < e.cost);
        }
        assert!(
            tried > 150 && better * 10 >= tried * 9,
            "{better} / {tried}"
        );
    }
}
