//! The fallback of exact IK when Newton from the nominal seed fails: follow the self-motion
//! of the target pose on the true chain (pseudo-arclength continuation of the six pose
//! equations) from a solved φ nearby to the target φ.
//!
//! For a fixed pose the solutions of the six pose equations form a curve in joint space
//! (the self-motion); φ is a function on it, and the exact IK's solutions at φ* are the
//! curve's crossings of φ = φ*. Where φ is extremal on the curve (a fold: the 7 × 7
//! system is singular there, as at the elbow-straight configuration of the ideal arm),
//! the two solutions beyond it do not exist. The continuation walks the curve with steps
//! in joint space, so it passes through folds: it either meets a crossing of φ* that the
//! caller accepts (its branch), which full Newton then polishes to [`super::TOLERANCE`],
//! or it reports what it saw: [`ChainError::NoSolutionNear`] with the fold's φ (how far φ*
//! lies beyond it) and the crossings it rejected (another branch's signature).

use super::solve::{iterate, Seventh};
use super::{Chain, ChainError, ExactIk, Transform, TOLERANCE};
use crate::joints::wrap_to_pi;
use nalgebra::{SMatrix, SVector, Vector3};

type V7 = SVector<f64, 7>;
type M7 = SMatrix<f64, 7, 7>;

/// Most continuation steps.
const MAX_STEPS: usize = 400;
/// The first and the largest step (rad in joint space, the arc length of the curve).
const STEP: f64 = 0.02;
const MAX_STEP: f64 = 0.1;
/// The largest change of φ in one step, rad.
const MAX_PHI_STEP: f64 = 0.05;
/// The smallest step before giving up.
const MIN_STEP: f64 = 1e-7;
/// The corrector's tolerance (the scaled pose residual).
const CORRECTOR_TOL: f64 = 1e-11;

/// What the continuation saw when no accepted solution was found.
#[derive(Debug, Clone, Copy)]
pub(super) struct Trace {
    /// φ at the first fold met on the way to φ* (NaN if none).
    pub(super) fold_phi: f64,
    /// Crossings of φ* found and rejected by the caller (another branch).
    pub(super) rejected: usize,
    /// Continuation steps made.
    pub(super) steps: usize,
}

/// The pose rows of the residual and Jacobian at q, and ∇φ, φ* − φ (shared with
/// [`super::singular`], which walks the same curves).
#[derive(Clone)]
pub(super) struct Point {
    pub(super) q: [f64; 7],
    pub(super) r: V7,
    pub(super) jac: M7,
}

impl Point {
    pub(super) fn pose_norm(&self) -> f64 {
        self.r.fixed_rows::<6>(0).norm()
    }
    /// ∇φ (the seventh row of the Jacobian).
    pub(super) fn phi_gradient(&self) -> V7 {
        V7::from_fn(|i, _| self.jac[(6, i)])
    }
    fn dphi(&self, tau: &V7) -> f64 {
        (0..7).map(|c| self.jac[(6, c)] * tau[c]).sum()
    }
}

pub(super) fn at(
    chain: &Chain,
    q: [f64; 7],
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
) -> Result<Point, ChainError> {
    let e = chain.eval(&q, t, w, Seventh::Phi(phi), 0)?;
    Ok(Point {
        q,
        r: e.r,
        jac: e.jac,
    })
}

/// The unit tangent of the self-motion at p: the null vector of the six pose rows,
/// oriented along `along`.
pub(super) fn tangent(p: &Point, along: &V7) -> Option<V7> {
    let mut m = p.jac;
    for c in 0..7 {
        m[(6, c)] = along[c];
    }
    let mut e7 = V7::zeros();
    e7[6] = 1.0;
    let t = m.lu().solve(&e7)?;
    let n = t.norm();
    (n.is_finite() && n > 0.0).then(|| {
        let t = t / n;
        if t.dot(along) < 0.0 {
            -t
        } else {
            t
        }
    })
}

/// One Newton step of the correctors ([`correct`], `singular::correct_long`) from `p` on
/// the six pose equations and τ·(q − pred) = 0: the new point and the step.
pub(super) fn corrector_step(
    chain: &Chain,
    p: &Point,
    pred: [f64; 7],
    tau: &V7,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
) -> Option<(Point, V7)> {
    let mut m = p.jac;
    let mut r = p.r;
    for c in 0..7 {
        m[(6, c)] = tau[c];
    }
    r[6] = -(0..7).map(|c| tau[c] * (p.q[c] - pred[c])).sum::<f64>();
    let dq = m.lu().solve(&r)?;
    let q: [f64; 7] = std::array::from_fn(|i| p.q[i] + dq[i]);
    Some((at(chain, q, t, w, phi).ok()?, dq))
}

/// Newton on the six pose equations and τ·(q − pred) = 0 from `pred`.
pub(super) fn correct(
    chain: &Chain,
    pred: [f64; 7],
    tau: &V7,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
) -> Option<Point> {
    let mut p = at(chain, pred, t, w, phi).ok()?;
    for _ in 0..8 {
        let before = p.pose_norm();
        let (n, dq) = corrector_step(chain, &p, pred, tau, t, w, phi)?;
        p = n;
        if p.pose_norm() <= CORRECTOR_TOL && dq.norm() < 1e-9 {
            return Some(p);
        }
        if p.pose_norm() > 2.0 * before && before < 1e-3 {
            return None;
        }
    }
    (p.pose_norm() <= CORRECTOR_TOL).then_some(p)
}

/// One step of a self-motion walk: from `p` along `tau` by `*h`.
pub(super) struct Step {
    /// The next point on the curve.
    pub(super) n: Point,
    /// Its unit tangent, oriented along the previous one.
    pub(super) tau: V7,
    /// φ* − φ, wrapped, at `p` and at `n`.
    pub(super) d0: f64,
    pub(super) d1: f64,
}

/// One predictor–corrector step of a self-motion walk (the three walks' common part):
/// predict from `p` along `tau` by `*h`, correct back onto the curve ([`correct`]; a
/// failure halves h), and halve h while φ moves by more than `max_phi_step` in the step
/// (down to [`MIN_STEP`]). `None`, the walk's end: h below [`MIN_STEP`], or no tangent at
/// the new point.
pub(super) fn step(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
    (p, tau): (&Point, &V7),
    h: &mut f64,
    max_phi_step: f64,
) -> Option<Step> {
    loop {
        let pred: [f64; 7] = std::array::from_fn(|i| p.q[i] + *h * tau[i]);
        let Some(n) = correct(chain, pred, tau, t, w, phi) else {
            *h *= 0.5;
            if *h < MIN_STEP {
                return None;
            }
            continue;
        };
        let (d0, d1) = (wrap_to_pi(p.r[6]), wrap_to_pi(n.r[6]));
        // φ may turn fast along the curve (W near axis 1): keep its steps small.
        if wrap_to_pi(d1 - d0).abs() > max_phi_step && *h > MIN_STEP {
            *h *= 0.5;
            continue;
        }
        let tau = tangent(&n, tau)?;
        return Some(Step { n, tau, d0, d1 });
    }
}

/// Follow the self-motion of the target from `start` (a solution of the pose, any φ) to φ
/// = `phi`; the first crossing that full Newton solves and `accept` takes is returned.
pub(super) fn trace(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
    start: &[f64; 7],
    accept: &mut dyn FnMut(&[f64; 7]) -> bool,
) -> Result<Result<ExactIk, Trace>, ChainError> {
    let mut seen = Trace {
        fold_phi: f64::NAN,
        rejected: 0,
        steps: 0,
    };
    let mut p = at(chain, *start, t, w, phi)?;
    if p.pose_norm() > 1e-9 {
        return Ok(Err(seen));
    }
    let grad = V7::from_fn(|i, _| p.jac[(6, i)]);
    let Some(mut tau) = tangent(&p, &grad) else {
        return Ok(Err(seen));
    };
    // Towards φ*.
    if p.dphi(&tau) * p.r[6] < 0.0 {
        tau = -tau;
    }
    let mut h = STEP;
    let mut folded = false;
    while seen.steps < MAX_STEPS {
        let Some(Step {
            n,
            tau: tau_n,
            d0,
            d1,
        }) = step(chain, t, w, phi, (&p, &tau), &mut h, MAX_PHI_STEP)
        else {
            break;
        };
        seen.steps += 1;
        // A crossing of φ* (not the wrap of ±π).
        if d0 * d1 <= 0.0 && (d0 - d1).abs() < 2.0 * MAX_PHI_STEP {
            let from = if d0.abs() < d1.abs() { &p.q } else { &n.q };
            if let Ok(ex) = iterate(chain, t, w, Seventh::Phi(phi), from, TOLERANCE) {
                if accept(&ex.joints) {
                    return Ok(Ok(ex));
                }
                seen.rejected += 1;
            }
        }
        let (s0, s1) = (p.dphi(&tau), n.dphi(&tau_n));
        if s0 * s1 < 0.0 && !folded {
            folded = true;
            seen.fold_phi = phi - d1;
        }
        // Past a fold or a rejected crossing and moving away from φ* again: nothing more
        // near here.
        let away = s1 * d1 < 0.0;
        if away && ((folded && d1.abs() > 0.05) || (seen.rejected > 0 && d1.abs() > 0.3)) {
            break;
        }
        p = n;
        tau = tau_n;
        h = (h * 1.5).min(MAX_STEP);
    }
    Ok(Err(seen))
}

/// Exact IK by following the self-motion of `target` on `chain` from `start` (joints that
/// put the TCP at `target`, to 1e-9 scaled, at any φ: usually a solution at a φ near
/// `phi`) to φ = `phi` (module docs). The first solution at `phi` that `accept` takes (the
/// caller's branch check) is returned, converged to [`TOLERANCE`]. Otherwise
/// [`ChainError::NoSolutionNear`] when the curve folds before `phi` or its crossings of
/// `phi` were all rejected (evidence that there is no such solution on this stretch of
/// the curve, not a proof), or [`ChainError::TraceFailed`].
pub fn solve_traced(
    chain: &Chain,
    target: &crate::pose::Pose,
    phi: f64,
    start: &[f64; 7],
    accept: &mut dyn FnMut(&[f64; 7]) -> bool,
) -> Result<ExactIk, ChainError> {
    super::solve::check_inputs(phi, start)?;
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    match trace(chain, &t, &w, phi, start, accept)? {
        Ok(ex) => Ok(ex),
        Err(seen) if seen.fold_phi.is_finite() || seen.rejected > 0 => {
            Err(ChainError::NoSolutionNear {
                phi,
                fold_phi: seen.fold_phi,
                beyond_rad: wrap_to_pi(phi - seen.fold_phi).abs(),
                rejected: seen.rejected,
                steps: seen.steps,
            })
        }
        Err(seen) => Err(ChainError::TraceFailed { steps: seen.steps }),
    }
}

/// The six pose equations solved with joint `joint` (0-based) held at its value in `seed`
/// (to 1e-10): a start for [`solve_traced`] at whatever φ that gives.
pub fn solve_pose_holding(
    chain: &Chain,
    target: &crate::pose::Pose,
    joint: usize,
    seed: &[f64; 7],
) -> Result<ExactIk, ChainError> {
    super::solve::check_inputs(0.0, seed)?;
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    let j = joint.min(6);
    iterate(chain, &t, &w, Seventh::Joint(j, seed[j]), seed, 1e-10)
}

/// Most continuation steps around one closed self-motion curve in
/// [`solve_on_self_motion`].
pub const LOOP_STEPS: usize = 3000;

/// A fold of φ within this of φ* (rad) shortens the steps of [`walk_loop`] to
/// [`FOLD_MIN_STEP`], so that crossings of φ* on both sides of the fold are not stepped over.
const FOLD_NEAR: f64 = 0.05;
/// The shortest step at a fold near φ*.
const FOLD_MIN_STEP: f64 = 1e-6;

/// What [`walk_loop`] saw.
struct Walk {
    /// Joint vectors visited (every step).
    visited: Vec<[f64; 7]>,
    /// Crossings of φ* polished and rejected.
    rejected: usize,
    /// Steps made.
    steps: usize,
    /// Whether the walk came back to its start.
    closed: bool,
}

/// Joint-space distance modulo 2π per joint (the largest).
fn wrapped_distance(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    (0..7)
        .map(|i| wrap_to_pi(a[i] - b[i]).abs())
        .fold(0.0, f64::max)
}

/// Walk the whole closed self-motion curve through `start` (a solution of the pose) once
/// around, polishing every crossing of φ* with full Newton; the first one `accept` takes
/// is returned.
fn walk_loop(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
    start: &[f64; 7],
    accept: &mut dyn FnMut(&[f64; 7]) -> bool,
) -> Result<Result<ExactIk, Walk>, ChainError> {
    let mut seen = Walk {
        visited: vec![*start],
        rejected: 0,
        steps: 0,
        closed: false,
    };
    let mut p = at(chain, *start, t, w, phi)?;
    if p.pose_norm() > 1e-9 {
        return Ok(Err(seen));
    }
    let grad = V7::from_fn(|i, _| p.jac[(6, i)]);
    let Some(mut tau) = tangent(&p, &grad) else {
        return Ok(Err(seen));
    };
    let mut h = STEP;
    let mut arc = 0.0;
    while seen.steps < LOOP_STEPS {
        let Some(Step {
            n,
            tau: tau_n,
            d0,
            d1,
        }) = step(chain, t, w, phi, (&p, &tau), &mut h, MAX_PHI_STEP)
        else {
            break;
        };
        // A fold of φ inside the step near φ*: both crossings of φ* may lie between p and
        // n (same sign of φ* − φ at both ends). Shorten the step until one end lies
        // between them or the fold is resolved.
        if p.dphi(&tau) * n.dphi(&tau_n) < 0.0
            && d0 * d1 > 0.0
            && d0.abs().min(d1.abs()) < FOLD_NEAR
            && h > FOLD_MIN_STEP
        {
            h *= 0.5;
            continue;
        }
        seen.steps += 1;
        arc += h;
        if d0 * d1 <= 0.0 && (d0 - d1).abs() < 2.0 * MAX_PHI_STEP {
            // Newton from the nearer end, then from the other: near a fold two crossings
            // (one per elbow side) lie close together and one start may reach the wrong one.
            let ends = if d0.abs() < d1.abs() {
                [&p.q, &n.q]
            } else {
                [&n.q, &p.q]
            };
            let mut rejected = false;
            for from in ends {
                if let Ok(ex) = iterate(chain, t, w, Seventh::Phi(phi), from, TOLERANCE) {
                    if accept(&ex.joints) {
                        return Ok(Ok(ex));
                    }
                    rejected = true;
                }
            }
            seen.rejected += usize::from(rejected);
        }
        seen.visited.push(n.q);
        // Back at the start (modulo 2π per joint) after going some way: the loop is closed.
        if arc > 4.0 * MAX_STEP && wrapped_distance(&n.q, start) < 1.5 * h.max(STEP) {
            seen.closed = true;
            break;
        }
        p = n;
        tau = tau_n;
        h = (h * 1.5).min(MAX_STEP);
    }
    Ok(Err(seen))
}

/// Exact IK by walking whole self-motion curves of `target` (the global fallback of the
/// exact IK): each start (joints that put the TCP at `target` to 1e-9 scaled, at any φ;
/// starts on a curve already walked are skipped) is followed once around its closed curve,
/// and every crossing of φ = `phi` is polished to [`TOLERANCE`]; the first that `accept`
/// (the caller's branch check) takes is returned. Otherwise
/// [`ChainError::NoSolutionOnSelfMotion`] with the curves walked, how many of them closed,
/// and the crossings rejected: when every curve closed and the starts covered every
/// curve of the pose, the branch has no solution at `phi`.
pub fn solve_on_self_motion(
    chain: &Chain,
    target: &crate::pose::Pose,
    phi: f64,
    starts: &[[f64; 7]],
    accept: &mut dyn FnMut(&[f64; 7]) -> bool,
) -> Result<ExactIk, ChainError> {
    super::solve::check_inputs(phi, starts.first().unwrap_or(&[0.0; 7]))?;
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    let mut walked: Vec<[f64; 7]> = Vec::new();
    let (mut curves, mut closed, mut rejected, mut steps) = (0usize, 0usize, 0usize, 0usize);
    for s in starts {
        // On a curve already walked: nothing new (steps are ≤ MAX_STEP per joint).
        if walked.iter().any(|v| wrapped_distance(v, s) < MAX_STEP) {
            continue;
        }
        match walk_loop(chain, &t, &w, phi, s, accept)? {
            Ok(ex) => return Ok(ex),
            Err(seen) => {
                if seen.steps == 0 {
                    continue;
                }
                curves += 1;
                closed += usize::from(seen.closed);
                rejected += seen.rejected;
                steps += seen.steps;
                walked.extend(seen.visited);
            }
        }
    }
    Err(ChainError::NoSolutionOnSelfMotion {
        phi,
        curves,
        closed,
        rejected,
        steps,
    })
}
