//! Numerical cross-check of the predictions: sweep φ on a grid for one branch, find the dips
//! of σ_min(J) (or the peaks of λ = 1/(ω + 1)) and refine each by golden-section search.
//!
//! This is the check that σ_min backs every predicted singular φ; it is slow (one IK, one
//! Jacobian and one SVD per sample) and meant for tests, examples and diagnostics, not for
//! the resolver, which should call [`super::SingularSet::distance`].

use crate::arm::Arm;
use crate::error::kinematics::{check_finite, KinematicsError, Result};
use crate::ik::{Branch, FeasiblePhi, IkProblem};
use crate::jacobian::dexterity;
use crate::joints::wrap_to_pi;
use crate::pose::Pose;
use serde::Serialize;
use std::f64::consts::PI;

/// What a sweep looks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Criterion {
    /// Local minima of σ_min(J) with σ_min ≤ `max` after refinement.
    SigmaMin {
        /// Largest σ_min kept.
        max: f64,
    },
    /// Local maxima of λ = 1/(ω + 1) (minima of ω) with λ ≥ `min` after refinement.
    SingularIndex {
        /// Smallest λ kept.
        min: f64,
    },
}

/// Options of [`numeric_singular_phis`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SweepOptions {
    /// Largest grid spacing in φ, rad (> 0).
    pub step: f64,
    /// What counts as a dip or a peak.
    pub criterion: Criterion,
    /// Golden-section search stops when the bracket is this narrow, rad.
    pub refine_tol: f64,
}

impl Default for SweepOptions {
    /// step 1e-3 rad, σ_min ≤ 1e-4, refined to 1e-10 rad.
    fn default() -> Self {
        SweepOptions {
            step: 1e-3,
            criterion: Criterion::SigmaMin { max: 1e-4 },
            refine_tol: 1e-10,
        }
    }
}

/// One evaluation of the arm along the self-motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhiSample {
    /// Redundancy angle, rad, in (−π, π].
    pub phi: f64,
    /// σ_min(J).
    pub sigma_min: f64,
    /// ω = √det(JJᵀ), mm³.
    pub manipulability: f64,
    /// λ = 1/(ω + 1).
    pub singular_index: f64,
}

/// A grid over the feasible φ set, as chains of consecutive points: neighbours in a chain
/// are neighbours in φ; different chains are not (they are separated by an infeasible gap).
/// Chain values are unwrapped (increasing, possibly beyond π when two intervals meet
/// through ±π); [`PhiGrid::points`] gives them wrapped.
#[derive(Debug, Clone, PartialEq)]
pub struct PhiGrid {
    /// The chains, each increasing.
    pub chains: Vec<Vec<f64>>,
    /// True when the feasible set is the whole circle: the single chain's last point
    /// neighbours its first.
    pub periodic: bool,
}

impl PhiGrid {
    /// All grid points, wrapped to (−π, π] and sorted.
    #[must_use]
    pub fn points(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self
            .chains
            .iter()
            .flatten()
            .map(|&p| wrap_to_pi(p))
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }
}

/// A grid of spacing ≤ `step` over `feasible`. `step` must be finite and > 0; at most
/// ~10⁷ points are made (a smaller step is widened). Each interval's end points are grid
/// points.
pub fn phi_grid(feasible: &FeasiblePhi, step: f64) -> Result<PhiGrid> {
    let step = check_finite("step", step)?;
    if !(step > 0.0) {
        return Err(KinematicsError::NotPositive {
            what: "step",
            value: step,
        });
    }
    let step = step.max(2.0 * PI / 1e7);
    let chain = |lo: f64, hi: f64, closed_end: bool| -> Vec<f64> {
        if !(hi > lo) {
            return vec![lo];
        }
        let n = ((hi - lo) / step).ceil().max(1.0) as usize;
        let last = if closed_end { n } else { n - 1 };
        (0..=last)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect()
    };
    let (lo, hi) = (feasible.lo(), feasible.hi());
    if feasible.is_full_circle() {
        // (−π, π] without repeating −π ≡ π.
        let mut c = chain(-PI, PI, true);
        c.remove(0);
        return Ok(PhiGrid {
            chains: vec![c],
            periodic: true,
        });
    }
    if lo <= 0.0 {
        return Ok(PhiGrid {
            chains: vec![chain(-hi, hi, true)],
            periodic: false,
        });
    }
    if hi >= PI {
        // [lo, π] and [−π, −lo] meet through ±π: one chain [lo, 2π − lo].
        return Ok(PhiGrid {
            chains: vec![chain(lo, 2.0 * PI - lo, true)],
            periodic: false,
        });
    }
    Ok(PhiGrid {
        chains: vec![chain(-hi, -lo, true), chain(lo, hi, true)],
        periodic: false,
    })
}

/// σ_min, ω and λ at one φ of one branch (an IK failure is an error).
pub fn sample(problem: &IkProblem, arm: &Arm, phi: f64, branch: Branch) -> Result<PhiSample> {
    let sol = problem.solve(phi, branch)?;
    let d = dexterity(arm, &sol.joints);
    Ok(PhiSample {
        phi: wrap_to_pi(phi),
        sigma_min: d.sigma_min,
        manipulability: d.manipulability,
        singular_index: d.singular_index,
    })
}

/// Samples of σ_min, ω, λ over the feasible set of `pose` for `branch`, on [`phi_grid`].
/// Points where the IK fails (round-off at the very ends) are skipped.
pub fn sweep(arm: &Arm, pose: &Pose, branch: Branch, step: f64) -> Result<Vec<PhiSample>> {
    let problem = IkProblem::new(arm, pose)?;
    let grid = phi_grid(&problem.feasible(), step)?;
    Ok(grid
        .points()
        .iter()
        .filter_map(|&phi| sample(&problem, arm, phi, branch).ok())
        .collect())
}

/// The numerically singular φ of one branch: local minima of the criterion's objective on a
/// grid of [`SweepOptions::step`], each refined by golden-section search over its two grid
/// neighbours, kept when the refined value passes the criterion's threshold. Sorted by φ.
pub fn numeric_singular_phis(
    arm: &Arm,
    pose: &Pose,
    branch: Branch,
    opts: &SweepOptions,
) -> Result<Vec<PhiSample>> {
    let problem = IkProblem::new(arm, pose)?;
    let grid = phi_grid(&problem.feasible(), opts.step)?;
    // Objective to minimise: σ_min, or ω for λ peaks.
    let objective = |s: &PhiSample| match opts.criterion {
        Criterion::SigmaMin { .. } => s.sigma_min,
        Criterion::SingularIndex { .. } => s.manipulability,
    };
    let eval = |phi: f64| -> (f64, Option<PhiSample>) {
        match sample(&problem, arm, phi, branch) {
            Ok(s) => (objective(&s), Some(s)),
            Err(_) => (f64::INFINITY, None),
        }
    };
    let mut found: Vec<PhiSample> = Vec::new();
    for chain in &grid.chains {
        let n = chain.len();
        let values: Vec<f64> = chain.iter().map(|&p| eval(p).0).collect();
        for i in 0..n {
            // Neighbours (index, φ offset for the periodic wrap).
            let left = if i > 0 {
                Some((i - 1, 0.0))
            } else if grid.periodic && n > 1 {
                Some((n - 1, -2.0 * PI))
            } else {
                None
            };
            let right = if i + 1 < n {
                Some((i + 1, 0.0))
            } else if grid.periodic && n > 1 {
                Some((0, 2.0 * PI))
            } else {
                None
            };
            let v = values[i];
            if !v.is_finite() {
                continue;
            }
            let is_min = left.is_none_or(|(l, _)| v < values[l])
                && right.is_none_or(|(r, _)| v <= values[r]);
            if !is_min {
                continue;
            }
            let phi = chain[i];
            let lo = left.map_or(phi, |(l, off)| chain[l] + off);
            let hi = right.map_or(phi, |(r, off)| chain[r] + off);
            let best = golden_min(|x| eval(x).0, lo, hi, opts.refine_tol, phi, v);
            if let (_, Some(s)) = eval(best) {
                let keep = match opts.criterion {
                    Criterion::SigmaMin { max } => s.sigma_min <= max,
                    Criterion::SingularIndex { min } => s.singular_index >= min,
                };
                let dup = found
                    .iter()
                    .any(|f| wrap_to_pi(f.phi - s.phi).abs() < 0.5 * opts.step);
                if keep && !dup {
                    found.push(s);
                }
            }
        }
    }
    found.sort_by(|a, b| a.phi.total_cmp(&b.phi));
    Ok(found)
}

/// Golden-section minimisation of `f` on [lo, hi]; returns the best point seen (starting
/// from `(x0, f0)`).
fn golden_min(f: impl Fn(f64) -> f64, lo: f64, hi: f64, tol: f64, x0: f64, f0: f64) -> f64 {
    let (mut best_x, mut best_f) = (x0, f0);
    if !(hi > lo) {
        return best_x;
    }
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut a, mut b) = (lo, hi);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for (x, fx) in [(c, fc), (d, fd)] {
        if fx < best_f {
            best_x = x;
            best_f = fx;
        }
    }
    for _ in 0..200 {
        if !(b - a > tol) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
        for (x, fx) in [(c, fc), (d, fd)] {
            if fx < best_f {
                best_x = x;
                best_f = fx;
            }
        }
    }
    best_x
}
