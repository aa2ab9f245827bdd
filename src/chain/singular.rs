//! A singular φ of a pose refined on the true chain (issue 21; docs/CONVENTIONS.md,
//! "Singular φ on the true chain").
//!
//! The closed form ([`crate::singularity::predict`]) gives the nominal arm's singular φ₀.
//! On the true chain the singular configuration moves, by up to about the square root of
//! the deviation where the nominal one is a crossing of two self-motion branches, so no
//! margin proportional to the deviation covers it. [`refine_singular`] finds it instead:
//!
//! 1. from a solution of the pose on the true chain near φ₀ (the caller's start: the exact
//!    IK at φ₀ or nearby on the branch), the self-motion of the pose is walked by arc
//!    length in joint space (tangent predictor, Newton corrector on the six pose equations
//!    in the plane normal to the tangent: the continuation of [`super::trace`]) in both
//!    directions, until φ leaves φ₀ ± [`SingularWindow::phi`] or the arc reaches
//!    [`SingularWindow::arc`], with steps of at most [`MAX_STEP`] rad (and φ changing by at
//!    most [`MAX_PHI_STEP`] per step);
//! 2. σ_min of the true chain's 6 × 7 Jacobian at W (as [`crate::robot::Robot::dexterity`]
//!    measures it) is sampled at every step;
//! 3. the smallest sample and its two neighbours bracket a minimum along the curve, which
//!    a golden-section search on the arc coordinate refines (each point corrected onto the
//!    curve, warm-started from the nearest point already on it) to [`ARC_TOLERANCE`].
//!
//! The result is a local minimum of σ_min along the curve, with σ_min no larger than at
//! any sample walked (so no larger than at the start). On an ideal chain the nominal
//! singular configuration lies on the curve and σ_min is zero there, with a corner (σ_min
//! ≈ c·|s − s*|): golden section needs no derivative and finds the corner, which
//! parabolic steps (Brent) would not speed up. A minimum at an end of the walk (σ_min
//! still falling at the window's edge, or the walk stopped) is not bracketed:
//! [`ChainError::NoSingularMinimum`].
//!
//! Golden section is written out (30 lines) rather than taken from an optimisation crate:
//! it is the only 1-D minimiser needed, and its evaluations carry state (the points
//! already on the curve, for the warm start) that a generic minimiser would not keep.

use super::trace::{at, correct, corrector_step, step, tangent, Point, Step};
use super::{Chain, ChainError, Transform};
use crate::jacobian::sigma_min_of;
use crate::joints::wrap_to_pi;
use crate::pose::Pose;
use nalgebra::{SVector, Vector3};

type V7 = SVector<f64, 7>;

/// The largest step along the curve, rad in joint space: small enough that the dip of
/// σ_min at a separated crossing (about the square root of the deviation wide) is sampled.
pub const MAX_STEP: f64 = 0.01;
/// The largest change of φ in one step, rad.
pub const MAX_PHI_STEP: f64 = 0.01;
/// The first step (the walk stops when a step must be shorter than the walks' common
/// 1e-7 rad of arc, `trace::step`).
const FIRST_STEP: f64 = 0.005;
/// Most samples per direction.
const MAX_SAMPLES: usize = 600;
/// The golden-section search stops when its bracket is this short (rad of arc).
pub const ARC_TOLERANCE: f64 = 1e-11;
/// Most golden-section evaluations.
const MAX_GOLDEN: usize = 100;
/// The corrector's tolerance on the scaled pose residual (as [`super::trace`]'s).
const CORRECTOR_TOL: f64 = 1e-11;
/// [`correct_long`] iterates until the residual is this small (or stops decreasing), then
/// accepts at [`CORRECTOR_TOL`].
const FINE_TOL: f64 = 1e-14;
/// The start must solve the pose to this (scaled residual, as [`super::solve_traced`]).
const START_TOL: f64 = 1e-9;

/// How far [`refine_singular`] walks the self-motion from its start, each way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularWindow {
    /// The walk stops where φ is this far from φ₀ (rad).
    pub phi: f64,
    /// The walk stops after this arc length in joint space (rad).
    pub arc: f64,
}

impl SingularWindow {
    /// φ₀ ± 0.5 rad and 2 rad of arc each way: beyond the largest shift measured on the
    /// issue's calibrated arms (docs/CONVENTIONS.md, "Singular φ on the true chain").
    pub const DEFAULT: SingularWindow = SingularWindow { phi: 0.5, arc: 2.0 };
}

/// A local minimum of σ_min along the self-motion of a pose on the true chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainSingular {
    /// The user's joints there (the pose solved to 1e-11, scaled).
    pub joints: [f64; 7],
    /// φ on the true chain there (W from the target), wrapped to (−π, π].
    pub phi: f64,
    /// σ_min of the 6 × 7 Jacobian at W there.
    pub sigma_min: f64,
    /// σ_min at the start.
    pub start_sigma_min: f64,
    /// The smaller σ_min of the two ends of the walk (how deep the minimum is).
    pub edge_sigma_min: f64,
    /// Samples walked (both directions, the start included).
    pub samples: usize,
    /// Golden-section evaluations.
    pub evaluations: usize,
}

/// One sample of the walk: the point, the curve's unit tangent there, σ_min.
struct Sampled {
    p: Point,
    tau: V7,
    sigma: f64,
}

fn sigma_at(chain: &Chain, q: &[f64; 7]) -> f64 {
    sigma_min_of(&chain.jacobian_wrist(q))
}

/// The unit tangent at a point, oriented towards increasing φ (or any orientation at a
/// fold of φ, where ∇φ is normal to the curve).
fn start_tangent(p: &Point) -> Option<V7> {
    let grad = p.phi_gradient();
    if let Some(t) = tangent(p, &grad) {
        return Some(t);
    }
    (0..7).find_map(|k| tangent(p, &V7::from_fn(|i, _| f64::from(u8::from(i == k)))))
}

/// Walk the curve from `start` along `tau0` until the window ends (module docs).
fn walk(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi0: f64,
    start: &Point,
    tau0: V7,
    window: &SingularWindow,
) -> Vec<Sampled> {
    let mut out = Vec::new();
    let (mut p, mut tau) = (start.clone(), tau0);
    let (mut h, mut arc) = (FIRST_STEP, 0.0);
    while out.len() < MAX_SAMPLES {
        // d1 = φ₀ − φ at the new point, wrapped.
        let Some(Step {
            n, tau: tau_n, d1, ..
        }) = step(chain, t, w, phi0, (&p, &tau), &mut h, MAX_PHI_STEP)
        else {
            break;
        };
        arc += h;
        let sigma = sigma_at(chain, &n.q);
        out.push(Sampled {
            p: n.clone(),
            tau: tau_n,
            sigma,
        });
        if d1.abs() > window.phi || arc >= window.arc {
            break;
        }
        p = n;
        tau = tau_n;
        h = (h * 1.5).min(MAX_STEP);
    }
    out
}

/// The minimum of σ_min along the self-motion of `target` on `chain` nearest φ₀ = `phi0`
/// (module docs). `start`: the user's joints of a solution of the pose (to 1e-9 scaled)
/// near φ₀, e.g. the exact IK at φ₀ or nearby on the branch of interest.
pub fn refine_singular(
    chain: &Chain,
    target: &Pose,
    phi0: f64,
    start: &[f64; 7],
    window: &SingularWindow,
) -> Result<ChainSingular, ChainError> {
    super::solve::check_inputs(phi0, start)?;
    let fail = |reason: &'static str, samples: usize| ChainError::NoSingularMinimum {
        phi0,
        reason,
        samples,
        window_rad: window.phi,
    };
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    let p0 = at(chain, *start, &t, &w, phi0)?;
    if !(p0.pose_norm() <= START_TOL) {
        return Err(fail("the start does not solve the pose", 0));
    }
    let Some(tau0) = start_tangent(&p0) else {
        return Err(fail(
            "the tangent of the self-motion is undefined at the start",
            0,
        ));
    };
    let sigma0 = sigma_at(chain, start);
    let back = walk(chain, &t, &w, phi0, &p0, -tau0, window);
    let ahead = walk(chain, &t, &w, phi0, &p0, tau0, window);
    let mut seq: Vec<Sampled> = back.into_iter().rev().collect();
    seq.push(Sampled {
        p: p0,
        tau: tau0,
        sigma: sigma0,
    });
    seq.extend(ahead);
    let n = seq.len();
    let k = (0..n)
        .min_by(|&a, &b| seq[a].sigma.total_cmp(&seq[b].sigma))
        .unwrap_or(0);
    if k == 0 || k + 1 == n {
        return Err(fail(
            "σ_min keeps decreasing to an end of the walk (no bracketed minimum)",
            n,
        ));
    }
    let best = golden(chain, &t, &w, phi0, &seq[k - 1..=k + 1]);
    let (p, sigma, evaluations) = match best {
        Some(b) => b,
        None => return Err(fail("the bracket does not enclose its middle sample", n)),
    };
    Ok(ChainSingular {
        joints: p.q,
        phi: wrap_to_pi(phi0 - p.r[6]),
        sigma_min: sigma,
        start_sigma_min: sigma0,
        edge_sigma_min: seq[0].sigma.min(seq[n - 1].sigma),
        samples: n,
        evaluations,
    })
}

/// Most Newton iterations of [`correct_long`].
const LONG_ITERATIONS: usize = 40;

/// The corrector of [`super::trace`] for the golden-section search, where the points lie
/// next to a singular configuration (on an ideal chain, at distance δ → 0 from it): the
/// corrector's matrix has a singular value of about δ there, so Newton may converge only
/// linearly. More iterations, and a point is accepted once its pose residual is at
/// the tolerance (the trace's corrector gives up when a step doubles a small residual,
/// which round-off alone does next to a singular point).
fn correct_long(
    chain: &Chain,
    pred: [f64; 7],
    tau: &V7,
    t: &Transform,
    w: &Vector3<f64>,
    phi: f64,
) -> Option<Point> {
    let mut p = at(chain, pred, t, w, phi).ok()?;
    for _ in 0..LONG_ITERATIONS {
        let (n, dq) = corrector_step(chain, &p, pred, tau, t, w, phi)?;
        if n.pose_norm() <= FINE_TOL && (dq.norm() < 1e-12 || n.pose_norm() >= p.pose_norm()) {
            return Some(if n.pose_norm() <= p.pose_norm() { n } else { p });
        }
        if n.pose_norm() > 2.0 * p.pose_norm()
            && p.pose_norm() > CORRECTOR_TOL
            && p.pose_norm() < 1e-3
        {
            return None;
        }
        p = n;
    }
    (p.pose_norm() <= CORRECTOR_TOL).then_some(p)
}

/// The points of the curve evaluated by [`golden`], by their coordinate t.
struct Known<'a> {
    chain: &'a Chain,
    t: &'a Transform,
    w: &'a Vector3<f64>,
    phi0: f64,
    tau: V7,
    points: Vec<(f64, Point, f64)>,
    evaluations: usize,
}

impl Known<'_> {
    /// σ_min at coordinate x: the point corrected from the known point of nearest t,
    /// moved along τ_b (+∞ if the corrector fails).
    fn sigma(&mut self, x: f64) -> f64 {
        self.evaluations += 1;
        let Some((tn, pn, _)) = self
            .points
            .iter()
            .min_by(|a, c| (a.0 - x).abs().total_cmp(&(c.0 - x).abs()))
        else {
            return f64::INFINITY;
        };
        let pred: [f64; 7] = std::array::from_fn(|i| pn.q[i] + (x - tn) * self.tau[i]);
        match correct_long(self.chain, pred, &self.tau, self.t, self.w, self.phi0) {
            Some(p) => {
                let s = sigma_at(self.chain, &p.q);
                self.points.push((x, p, s));
                s
            }
            None => f64::INFINITY,
        }
    }
}

/// Golden-section search for the minimum of σ_min on the curve between the outer two of
/// `abc` (three successive samples, the middle one the smallest): the coordinate is
/// t = τ_b·(q − q_b), the arc along the middle sample's tangent. Each point is corrected
/// onto the curve from the evaluated point of nearest t, moved along τ_b (a warm start
/// that keeps the corrector converging next to a singular point, where its matrix is
/// nearly singular). Returns the best point, its σ_min and the evaluations made; `None`
/// when the outer samples are not on both sides of the middle one along τ_b.
fn golden(
    chain: &Chain,
    t: &Transform,
    w: &Vector3<f64>,
    phi0: f64,
    abc: &[Sampled],
) -> Option<(Point, f64, usize)> {
    const R: f64 = 0.618_033_988_749_894_8;
    const C: f64 = 1.0 - R;
    let b = &abc[1];
    let tau = b.tau;
    let coord = |q: &[f64; 7]| (0..7).map(|i| tau[i] * (q[i] - b.p.q[i])).sum::<f64>();
    let (ta, tc) = (coord(&abc[0].p.q), coord(&abc[2].p.q));
    let (mut x0, mut x3) = if ta < 0.0 && tc > 0.0 {
        (ta, tc)
    } else if ta > 0.0 && tc < 0.0 {
        (tc, ta)
    } else {
        return None;
    };
    let mut k = Known {
        chain,
        t,
        w,
        phi0,
        tau,
        points: vec![(0.0, b.p.clone(), b.sigma)],
        evaluations: 0,
    };
    // The middle sample is one of the two inner points (the bracket's longer side split).
    let (mut x1, mut x2, mut f1, mut f2) = if x3 > -x0 {
        let x2 = C * x3;
        (0.0, x2, b.sigma, k.sigma(x2))
    } else {
        let x1 = C * x0;
        (x1, 0.0, k.sigma(x1), b.sigma)
    };
    while (x3 - x0).abs() > ARC_TOLERANCE && k.evaluations < MAX_GOLDEN {
        if f2 < f1 {
            x0 = x1;
            x1 = x2;
            x2 = R * x2 + C * x3;
            f1 = f2;
            f2 = k.sigma(x2);
        } else {
            x3 = x2;
            x2 = x1;
            x1 = R * x1 + C * x0;
            f2 = f1;
            f1 = k.sigma(x1);
        }
    }
    let evaluations = k.evaluations;
    k.points
        .into_iter()
        .min_by(|a, c| a.2.total_cmp(&c.2))
        .map(|(_, p, s)| (p, s, evaluations))
}

/// The point of the self-motion of `target` at arc `h` (signed; positive towards
/// increasing φ) from `q` (a solution of the pose to 1e-9 scaled): the predictor `h` along
/// the unit tangent, corrected onto the curve in the plane normal to it (its arc length
/// from `q` is `h` to O(h³)). For checking that a point is a local minimum along the curve.
pub fn self_motion_step(
    chain: &Chain,
    target: &Pose,
    q: &[f64; 7],
    h: f64,
) -> Result<[f64; 7], ChainError> {
    super::solve::check_inputs(h, q)?;
    let fail = |reason| ChainError::NoSingularMinimum {
        phi0: f64::NAN,
        reason,
        samples: 0,
        window_rad: h.abs(),
    };
    let t = Transform::of(target);
    let w = t.apply(&chain.wrist_in_tool);
    let p = at(chain, *q, &t, &w, 0.0)?;
    if !(p.pose_norm() <= START_TOL) {
        return Err(fail("the start does not solve the pose"));
    }
    let tau =
        start_tangent(&p).ok_or_else(|| fail("the tangent of the self-motion is undefined"))?;
    let pred: [f64; 7] = std::array::from_fn(|i| q[i] + h * tau[i]);
    correct(chain, pred, &tau, &t, &w, 0.0)
        .map(|n| n.q)
        .ok_or_else(|| fail("the corrector did not converge"))
}
