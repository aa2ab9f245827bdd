//! Exact IK on the true chain: Newton's method on the six pose equations and φ(q) = φ*,
//! damped (Levenberg–Marquardt) when a full step does not reduce the residual.
//!
//! Unknowns: the seven user joints. Residual r ∈ ℝ⁷ = (log(R*·Rᵀ), (p* − p)/L, φ* − φ(q))
//! with L the chain's length scale ([`Chain::scale`]); its Jacobian is the geometric
//! Jacobian at the TCP (linear rows / L) and ∂φ/∂q from [`Chain::phi_at`] with W held at
//! the target's wrist centre (φ depends on q₁, q₂ only then). Converged when the rotation
//! and φ residuals are ≤ [`TOLERANCE`] rad and the position residual ≤ [`TOLERANCE`]·L mm;
//! otherwise [`ChainError::NotConverged`] with the iterations and the residual.
//!
//! [`solve`] runs the undamped iteration of `super::newton` first (the same residual and
//! test, cheaper steps) and continues with the damped one here when a full step fails.

use super::kin::{log_so3, ChainFrames};
use super::{Chain, ChainError, Transform};
use crate::joints::wrap_to_pi;
use crate::pose::Pose;
use nalgebra::{SMatrix, SVector, Vector3};

/// The convergence tolerance (rad; relative to [`Chain::scale`] for positions).
pub const TOLERANCE: f64 = 1e-12;

/// Most Newton / LM iterations before [`ChainError::NotConverged`].
pub const MAX_ITERATIONS: usize = 40;

type V7 = SVector<f64, 7>;
type M7 = SMatrix<f64, 7, 7>;

/// An exact IK solution on the true chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactIk {
    /// The user's joints (continued from the seed, not wrapped).
    pub joints: [f64; 7],
    /// Newton / LM iterations made (0: the seed was already exact).
    pub iterations: usize,
    /// Of the trial steps, those damped (Levenberg–Marquardt, λ > 0) because the full
    /// Newton step did not reduce the residual.
    pub damped_steps: usize,
    /// The final TCP position residual, mm.
    pub position_mm: f64,
    /// The final TCP orientation residual, rad.
    pub rotation_rad: f64,
    /// The final φ residual, rad.
    pub phi_rad: f64,
}

/// The seventh equation: φ(q) = φ*, or one joint held at a value.
#[derive(Debug, Clone, Copy)]
pub(super) enum Seventh {
    Phi(f64),
    Joint(usize, f64),
}

pub(super) struct Eval {
    pub(super) r: V7,
    pub(super) jac: M7,
    pos: f64,
    rot: f64,
    phi: f64,
}

impl Eval {
    const ZERO: Eval = Eval {
        r: V7::from_array_storage(nalgebra::ArrayStorage([[0.0; 7]; 1])),
        jac: M7::from_array_storage(nalgebra::ArrayStorage([[0.0; 7]; 7])),
        pos: 0.0,
        rot: 0.0,
        phi: 0.0,
    };
}

impl Chain {
    pub(super) fn eval(
        &self,
        q: &[f64; 7],
        target: &Transform,
        w: &Vector3<f64>,
        seventh: Seventh,
        it: usize,
    ) -> Result<Eval, ChainError> {
        let mut e = Eval::ZERO;
        self.eval_into(q, target, w, seventh, it, &mut e)?;
        Ok(e)
    }

    /// [`Self::eval`] written in place (the Newton loop keeps two of these and swaps
    /// indices instead of moving 450-byte values; the Jacobian is built straight into the
    /// 7 × 7 matrix, rows 3..6 scaled as they are written).
    pub(super) fn eval_into(
        &self,
        q: &[f64; 7],
        target: &Transform,
        w: &Vector3<f64>,
        seventh: Seventh,
        it: usize,
        e: &mut Eval,
    ) -> Result<(), ChainError> {
        let f = self.frames(q);
        let (g, phi) = match seventh {
            Seventh::Phi(phi) => (
                self.phi_at(&f, w)
                    .ok_or(ChainError::PhiUndefined { iteration: it })?,
                phi,
            ),
            Seventh::Joint(j, v) => {
                let mut d = [0.0; 2];
                if j < 2 {
                    d[j] = 1.0;
                }
                (super::phi::PhiGrad { phi: q[j], d }, v)
            }
        };
        let er = log_so3(&(target.r * f.tcp.r.transpose()));
        let ep = target.p - f.tcp.p;
        let eph = wrap_to_pi(phi - g.phi);
        let inv = 1.0 / self.scale;
        e.r = V7::from([er.x, er.y, er.z, ep.x * inv, ep.y * inv, ep.z * inv, eph]);
        // The columns of `jacobian_of(&f, &f.tcp.p)`, the linear rows times 1/L.
        let p = f.tcp.p;
        for c in 0..7 {
            let a = f.axes[c];
            let v = a.cross(&(p - f.origins[c]));
            for k in 0..3 {
                e.jac[(k, c)] = a[k];
                e.jac[(3 + k, c)] = v[k] * inv;
            }
            e.jac[(6, c)] = 0.0;
        }
        match seventh {
            Seventh::Joint(j, _) if j >= 2 => e.jac[(6, j)] = 1.0,
            _ => {
                e.jac[(6, 0)] = g.d[0];
                e.jac[(6, 1)] = g.d[1];
            }
        }
        e.pos = ep.norm();
        e.rot = er.norm();
        e.phi = eph.abs();
        Ok(())
    }
}

/// Exact IK on `chain`: the user's joints that put the TCP at `target` (world) with φ =
/// `phi` on the true chain, by Newton / LM from `seed` (the nominal closed form's joints).
/// The branch is the seed's as long as the iteration stays near it; the caller checks it.
pub fn solve(
    chain: &Chain,
    target: &Pose,
    phi: f64,
    seed: &[f64; 7],
) -> Result<ExactIk, ChainError> {
    solve_into::<false>(chain, target, phi, seed, &mut None)
}

/// [`solve`] with the frames at the returned joints (equal to [`Chain::frames`] there to
/// round-off) when the undamped iteration converged, `None` after the damped one: the
/// exact IK's branch check takes them instead of computing them again.
pub(crate) fn solve_framed(
    chain: &Chain,
    target: &Pose,
    phi: f64,
    seed: &[f64; 7],
) -> Result<(ExactIk, Option<ChainFrames>), ChainError> {
    let mut frames = None;
    let ex = solve_into::<true>(chain, target, phi, seed, &mut frames)?;
    Ok((ex, frames))
}

fn solve_into<const FRAMES: bool>(
    chain: &Chain,
    target: &Pose,
    phi: f64,
    seed: &[f64; 7],
    frames: &mut Option<ChainFrames>,
) -> Result<ExactIk, ChainError> {
    check_inputs(phi, seed)?;
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    #[cfg(target_arch = "x86_64")]
    if crate::isa::Isa::Avx2.available() {
        // SAFETY: the CPU has AVX2 (checked just above).
        return unsafe { super::newton::newton_avx2::<FRAMES>(chain, &t, &w, phi, seed, frames) };
    }
    let sc = super::kin::PlainSinCos;
    super::newton::newton_on::<FRAMES>(chain, &t, &w, phi, seed, sc, frames)
}

/// [`solve`] in two stages, for seeds near the fold of φ (the elbow nearly straight, where
/// φ parametrises the self-motion badly): first the pose with joint 4 held at the seed's
/// value (the elbow's side kept), then the pose and φ from there.
pub fn solve_staged(
    chain: &Chain,
    target: &Pose,
    phi: f64,
    seed: &[f64; 7],
) -> Result<ExactIk, ChainError> {
    check_inputs(phi, seed)?;
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    let first = iterate(chain, &t, &w, Seventh::Joint(3, seed[3]), seed, 1e-9)?;
    let mut second = iterate(chain, &t, &w, Seventh::Phi(phi), &first.joints, TOLERANCE)?;
    second.iterations += first.iterations;
    second.damped_steps += first.damped_steps;
    Ok(second)
}

pub(super) fn check_inputs(phi: f64, seed: &[f64; 7]) -> Result<(), ChainError> {
    if !phi.is_finite() {
        return Err(ChainError::NonFiniteInput { what: "phi" });
    }
    if seed.iter().any(|x| !x.is_finite()) {
        return Err(ChainError::NonFiniteInput { what: "seed" });
    }
    Ok(())
}

fn converged(e: &Eval, scale: f64, tol: f64) -> bool {
    e.rot <= tol && e.phi <= tol && e.pos <= tol * scale
}

/// The current and the trial evaluation of [`iterate`], one of two slots each.
fn split(ev: &mut [Eval; 2], cur: usize) -> (&Eval, &mut Eval) {
    let [a, b] = ev;
    if cur == 0 {
        (a, b)
    } else {
        (b, a)
    }
}

pub(super) fn iterate(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    seventh: Seventh,
    seed: &[f64; 7],
    tol: f64,
) -> Result<ExactIk, ChainError> {
    iterate_from(chain, t, w, seventh, seed, tol, 0, 0.0)
}

/// [`iterate`] counting on from `done` iterations already made (at most
/// [`MAX_ITERATIONS`] in all), its first step damped with λ = `lambda_rel` times the
/// largest diagonal entry of JᵀJ if `lambda_rel` > 0 (a full step from `seed` is known
/// to fail).
#[allow(clippy::too_many_arguments)]
pub(super) fn iterate_from(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    seventh: Seventh,
    seed: &[f64; 7],
    tol: f64,
    done: usize,
    lambda_rel: f64,
) -> Result<ExactIk, ChainError> {
    let mut q = *seed;
    let mut ev = [Eval::ZERO, Eval::ZERO];
    let mut cur = 0;
    chain.eval_into(&q, t, w, seventh, done, &mut ev[0])?;
    let mut lambda = if lambda_rel > 0.0 {
        let d = (0..7)
            .map(|c| ev[0].jac.column(c).norm_squared())
            .fold(0.0f64, f64::max);
        lambda_rel * d
    } else {
        0.0f64
    };
    let mut it = done;
    let mut damped = 0;
    while !converged(&ev[cur], chain.scale, tol) {
        if it >= MAX_ITERATIONS {
            return Err(not_converged(it, &ev[cur]));
        }
        it += 1;
        let (e, en) = split(&mut ev, cur);
        let cost = e.r.norm_squared();
        let mut accepted = false;
        for _ in 0..12 {
            let step = if lambda == 0.0 {
                solve7(&e.jac, &e.r)
            } else {
                damped += 1;
                let jt = e.jac.transpose();
                (jt * e.jac + M7::identity() * lambda)
                    .cholesky()
                    .map(|c| c.solve(&(jt * e.r)))
            };
            let Some(dq) = step.filter(|d| d.iter().all(|x| x.is_finite())) else {
                lambda = (lambda * 10.0).max(1e-12);
                continue;
            };
            let qn: [f64; 7] = std::array::from_fn(|i| q[i] + dq[i]);
            match chain.eval_into(&qn, t, w, seventh, it, en) {
                Ok(()) if en.r.norm_squared() < cost || converged(en, chain.scale, tol) => {
                    q = qn;
                    lambda *= 0.1;
                    if lambda < 1e-12 {
                        lambda = 0.0;
                    }
                    accepted = true;
                    break;
                }
                _ => lambda = (lambda * 10.0).max(1e-9),
            }
        }
        if !accepted {
            return Err(not_converged(it, &ev[cur]));
        }
        cur = 1 - cur;
    }
    let e = &ev[cur];
    Ok(ExactIk {
        joints: q,
        iterations: it,
        damped_steps: damped,
        position_mm: e.pos,
        rotation_rad: e.rot,
        phi_rad: e.phi,
    })
}

fn not_converged(iterations: usize, e: &Eval) -> ChainError {
    ChainError::NotConverged {
        iterations,
        position_mm: e.pos,
        rotation_rad: e.rot,
        phi_rad: e.phi,
        tolerance: TOLERANCE,
    }
}

/// x with a·x = b by Gaussian elimination with partial pivoting on a fixed 7 × 7 array
/// (`None` if a pivot is zero or the result not finite): the algorithm of nalgebra's
/// `lu().solve`, without its generic storage. The Newton step of [`solve`] spends its time
/// here and in the FK; `benches/chain.rs` ("7x7 solve") measures the two side by side.
#[must_use]
pub fn solve7(a: &SMatrix<f64, 7, 7>, b: &SVector<f64, 7>) -> Option<SVector<f64, 7>> {
    let mut m = [[0.0f64; 8]; 7];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().take(7).enumerate() {
            *v = a[(i, j)];
        }
        row[7] = b[i];
    }
    for k in 0..7 {
        let mut p = k;
        for i in k + 1..7 {
            if m[i][k].abs() > m[p][k].abs() {
                p = i;
            }
        }
        if !(m[p][k] != 0.0) {
            return None;
        }
        m.swap(k, p);
        let inv = 1.0 / m[k][k];
        let pivot = m[k];
        for row in m.iter_mut().skip(k + 1) {
            let f = row[k] * inv;
            if f != 0.0 {
                // The whole row of 8, not columns k+1..8: a fixed length vectorises
                // (`benches/chain.rs`, "7x7 solve"). Columns ≤ k are never read again
                // (pivots read column k + 1 onwards, back substitution the columns right
                // of the diagonal), and each entry right of k gets the same operations.
                for (x, y) in row.iter_mut().zip(pivot.iter()) {
                    *x -= f * y;
                }
            }
        }
    }
    let mut x = SVector::<f64, 7>::zeros();
    for k in (0..7).rev() {
        let mut s = m[k][7];
        for j in k + 1..7 {
            s -= m[k][j] * x[j];
        }
        x[k] = s / m[k][k];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}
