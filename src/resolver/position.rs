//! The position method's run ([`super::resolve`] for `Method::Position`): the candidate
//! grid of every branch, the relative ω floor, each branch through DP, SQP and
//! verification (in parallel), the choice of a branch; and, when a limited run fails,
//! the diagnosis by the unlimited run.

use super::branches;
use super::clearance::GridClearance;
use super::context::Context;
use super::true_singular::TrueSingular;
use super::{
    candidates, dp, qp, verify, BranchChoice, BranchOutcome, BranchReport, BranchSelection,
    BranchStage, CandidateGrid, ChoiceRule, FeasibleBranch, HoldTheta2, MethodReport,
    PositionReport, QpReport, Resolution, ResolvedSample, ResolverSettings, Timings, Verification,
};
use crate::arm::Arm;
use crate::ik::Branch;
use crate::resolver::error::{RateKind, ResolveError, Result};
use crate::trajectory::Sample;
use std::time::Instant;

/// One branch through the position method's stages after its grid.
struct BranchRun {
    grid: CandidateGrid,
    start: dp::StartPath,
    qp: QpReport,
    out: Vec<ResolvedSample>,
    verification: Verification,
}

/// A branch that failed: at which stage, and the error.
type Failed = (BranchStage, ResolveError);

/// Per branch: what it has reached, or where it failed.
type PerBranch<T> = Vec<(Branch, std::result::Result<T, Failed>)>;

/// Run `f` on every branch still going (in parallel; the result in branch order), time it.
fn stage<A: Send, B: Send>(
    items: PerBranch<A>,
    what: BranchStage,
    seconds: &mut f64,
    f: impl Fn(A) -> Result<B> + Sync,
) -> PerBranch<B> {
    use rayon::prelude::*;
    let t = Instant::now();
    let out = items
        .into_par_iter()
        .map(|(b, r)| (b, r.and_then(|a| f(a).map_err(|e| (what, e)))))
        .collect();
    *seconds = t.elapsed().as_secs_f64();
    out
}

/// The position method on every branch of `settings.branch`; the branch of the lowest
/// final cost is the result.
pub(super) fn resolve_position(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<GridClearance>,
    true_singular: Option<TrueSingular>,
    progress: &(dyn Fn() + Sync),
) -> Result<Resolution> {
    let mut timings = Timings::default();
    let branches = settings.branch.branches(arm);
    let grids = candidate_grids(
        arm,
        samples,
        settings,
        &branches,
        collision,
        true_singular,
        progress,
        &mut timings,
    )?;
    let omega_ref = grids
        .iter()
        .filter_map(|(_, g)| g.as_ref().ok())
        .map(CandidateGrid::omega_ref)
        .fold(0.0, f64::max);
    let (floored, grids) = relative_floor(settings, grids, omega_ref, samples)?;
    let settings = floored.as_ref().unwrap_or(settings);
    let ctx = Context {
        arm,
        weights: &settings.weights,
        settings,
        omega_ref,
        collision,
    };
    let runs = run_branches(&ctx, samples, grids, &mut timings);
    choose(runs, settings, timings)
}

/// The IK problems and singular sets of the samples (on a calibrated robot with the true
/// chain's refined singular φ added: `true_singular`), then the candidate grid of each
/// branch (a grid with a row of no admissible cell fails its branch); with a collision
/// check, without the cells closer than its minimum clearance.
#[allow(clippy::too_many_arguments)]
fn candidate_grids(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    branches: &[Branch],
    collision: Option<GridClearance>,
    true_singular: Option<TrueSingular>,
    progress: &(dyn Fn() + Sync),
    timings: &mut Timings,
) -> Result<PerBranch<CandidateGrid>> {
    let t = Instant::now();
    let (problems, mut singular) = candidates::prepare(arm, samples)?;
    if let Some(chain) = true_singular {
        chain.extend(&mut singular, branches);
    }
    timings.prepare = t.elapsed().as_secs_f64();
    if branches.is_empty() {
        return Err(ResolveError::NoBranch);
    }
    let t = Instant::now();
    let grids = branches
        .iter()
        .map(|&b| {
            let rows = candidates::PathRows {
                problems: &problems,
                singular: &singular,
                branch: b,
            };
            let n = samples.len();
            // The check on the grid's rows (moving obstacles placed at each row's time).
            let check = collision.as_ref().map(|c| c.at_samples(samples));
            let (mut g, checked) =
                candidates::evaluate_with(arm, n, rows, settings, progress, check.as_ref());
            let ok = match &check {
                Some(c) => g.finish_exclusion(c, samples, checked),
                None => Ok(()),
            }
            .and_then(|()| candidates::check_every_row_admissible(&g, samples));
            (b, ok.map(|()| g).map_err(|e| (BranchStage::Candidates, e)))
        })
        .collect();
    timings.candidates = t.elapsed().as_secs_f64();
    Ok(grids)
}

/// The relative ω floor, now that ω_ref is known: as if it had been the absolute one. When
/// it is above the absolute floor, the settings with it (`Some`) and the grids without
/// the cells below it.
fn relative_floor(
    settings: &ResolverSettings,
    grids: PerBranch<CandidateGrid>,
    omega_ref: f64,
    samples: &[Sample],
) -> Result<(Option<ResolverSettings>, PerBranch<CandidateGrid>)> {
    let floor = settings.min_manipulability_fraction * omega_ref;
    if !(floor > settings.min_manipulability) {
        return Ok((None, grids));
    }
    let floored = settings.modified(|s| s.min_manipulability = floor)?;
    let grids = grids
        .into_iter()
        .map(|(b, g)| {
            let g = g.and_then(|mut g| {
                g.exclude_below(floor);
                candidates::check_every_row_admissible(&g, samples)
                    .map(|()| g)
                    .map_err(|e| (BranchStage::Candidates, e))
            });
            (b, g)
        })
        .collect();
    Ok((Some(floored), grids))
}

/// Every branch through DP, SQP and verification, in parallel over the branches (each
/// branch's computation does not depend on the thread count).
fn run_branches(
    ctx: &Context,
    samples: &[Sample],
    grids: PerBranch<CandidateGrid>,
    timings: &mut Timings,
) -> PerBranch<BranchRun> {
    let (arm, settings, omega_ref) = (ctx.arm, ctx.settings, ctx.omega_ref);
    let starts = stage(grids, BranchStage::Dp, &mut timings.global, |g| {
        let start = match settings.hold_theta2 {
            HoldTheta2::Weighted => {
                dp::dynamic_programming(&g, samples, &settings.weights, settings, omega_ref)
            }
            HoldTheta2::Exact => {
                dp::theta2_constant(arm, &g, samples, &settings.weights, settings, omega_ref)
            }
        }?;
        Ok((g, start))
    });
    let refined = stage(starts, BranchStage::Qp, &mut timings.qp, |(g, start)| {
        let (phi, qp) = qp::refine_with(
            arm,
            &g,
            &start,
            (&settings.weights, settings, omega_ref),
            samples,
            ctx.collision,
        )?;
        Ok((g, start, phi, qp))
    });
    stage(
        refined,
        BranchStage::Verification,
        &mut timings.verify,
        |(grid, start, phi, qp)| {
            let (out, verification) = verify::verify(arm, &grid, samples, settings, &phi)?;
            Ok(BranchRun {
                grid,
                start,
                qp,
                out,
                verification,
            })
        },
    )
}

/// What each branch reached, for the report.
fn branch_reports(runs: &PerBranch<BranchRun>, settings: &ResolverSettings) -> Vec<BranchReport> {
    runs.iter()
        .map(|(b, r)| BranchReport {
            branch: *b,
            outcome: match r {
                Ok(run) => BranchOutcome::Feasible(FeasibleBranch {
                    costs: run.qp.fin,
                    weighted: branches::weighted(&run.qp.fin, &settings.weights),
                    start_costs: run.qp.initial,
                    omega_min: run.verification.omega_min,
                    omega_mean: run.verification.omega_mean,
                    travel: branches::joint_travel(&run.out),
                    qp_stop: run.qp.stop,
                }),
                Err((stage, e)) => BranchOutcome::Infeasible {
                    stage: *stage,
                    reason: e.to_string(),
                },
            },
        })
        .collect()
}

/// The branch of the lowest final cost as the resolution (with every branch's report), or
/// the error: a fixed branch's own, else every branch's.
fn choose(
    runs: PerBranch<BranchRun>,
    settings: &ResolverSettings,
    timings: Timings,
) -> Result<Resolution> {
    let reports = branch_reports(&runs, settings);
    let totals: Vec<Option<f64>> = runs
        .iter()
        .map(|(_, r)| r.as_ref().ok().map(|run| run.qp.fin.total))
        .collect();
    let Some((chosen, runner_up)) = branches::lowest(&totals) else {
        let mut tried: Vec<(Branch, ResolveError)> = runs
            .into_iter()
            .filter_map(|(b, r)| r.err().map(|(_, e)| (b, e)))
            .collect();
        return Err(match settings.branch {
            // One branch: its own error.
            BranchChoice::Fixed(_) if tried.len() == 1 => tried.remove(0).1,
            _ => ResolveError::NoFeasibleBranch { tried },
        });
    };
    let selection = BranchSelection {
        rule: match settings.branch {
            BranchChoice::Fixed(_) => ChoiceRule::Fixed,
            BranchChoice::Auto => ChoiceRule::LowestFinalCost,
        },
        chosen: runs[chosen].0,
        evaluated: runs.len(),
        feasible: totals.iter().flatten().count(),
        runner_up: runner_up.map(|(i, d)| (runs[i].0, d)),
    };
    let Some((branch, Ok(run))) = runs.into_iter().nth(chosen) else {
        return Err(ResolveError::NoBranch);
    };
    Ok(Resolution {
        branch,
        samples: run.out,
        costs: run.qp.fin,
        verification: run.verification,
        timings,
        report: MethodReport::Position(Box::new(PositionReport {
            grid: run.grid,
            start_phi: run.start.phi,
            intervals: run.start.intervals,
            qp: run.qp,
            branches: reports,
            selection,
        })),
        clearance: None,
    })
}

/// When a run with a joint speed or acceleration limit fails: resolve without the limits.
/// If that path keeps every limit (the limited run could not reach it), it is the result.
/// If it breaks one, the error names the joint, where, the speed or acceleration needed
/// and the shortest span that would keep every limit ([`ResolveError::JointRate`], of the
/// speed or the acceleration, whichever sets that span: stretching the times by k
/// divides speeds by k and accelerations by k²); otherwise the error as it was.
pub(super) fn limit_diagnosis(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    collision: Option<GridClearance>,
    true_singular: Option<TrueSingular>,
    with_limit: ResolveError,
) -> Result<Resolution> {
    let Ok(free) = settings.modified(|s| {
        s.qp.max_joint_speed = None;
        s.qp.max_joint_acceleration = None;
    }) else {
        return Err(with_limit);
    };
    let Ok(res) = resolve_position(arm, samples, &free, collision, true_singular, &|| {}) else {
        return Err(with_limit);
    };
    // Speed: (needed / allowed, joint, sample, needed)
    let mut speed: (f64, usize, usize, f64) = (0.0, 0, 0, 0.0);
    if let Some(limit) = settings.qp.max_joint_speed {
        for i in 1..res.samples.len() {
            let (a, b) = (&res.samples[i - 1], &res.samples[i]);
            for j in 0..7 {
                let v = crate::wrap_to_pi(b.joints[j] - a.joints[j]).abs() / (b.t - a.t);
                let ratio = v / limit[j];
                if ratio > speed.0 {
                    speed = (ratio, j, i, v);
                }
            }
        }
    }
    // Acceleration: (sample, joint, q̈) of the largest |q̈| / limit.
    let mut acc_ratio = 0.0;
    let mut acc = (0, 0, 0.0);
    if let Some(limit) = settings.qp.max_joint_acceleration {
        match verify::worst_acceleration(&res.samples, samples, &limit) {
            Ok(w) => {
                acc = w;
                acc_ratio = w.2.abs() / limit[w.1];
            }
            Err(_) => return Err(with_limit),
        }
    }
    if !(speed.0 > 1.0 || acc_ratio > 1.0) {
        // The unlimited path keeps every limit: it is the result, once checked.
        return match verify::check_speed(&res.samples, samples, settings)
            .and_then(|()| verify::check_acceleration(&res.samples, samples, settings))
        {
            Ok(()) => Ok(res),
            Err(_) => Err(with_limit),
        };
    }
    let span = samples[samples.len() - 1].t - samples[0].t;
    let stretch = speed.0.max(acc_ratio.sqrt());
    let duration = span * stretch;
    let with_limit = Box::new(with_limit);
    Err(if speed.0 >= acc_ratio.sqrt() {
        let limit = settings.qp.max_joint_speed.unwrap_or([f64::INFINITY; 7]);
        ResolveError::JointRate {
            kind: RateKind::Speed,
            joint: speed.1 + 1,
            index: speed.2,
            t: samples[speed.2].t,
            needed: speed.3,
            allowed: limit[speed.1],
            duration,
            with_limit,
        }
    } else {
        let limit = settings
            .qp
            .max_joint_acceleration
            .unwrap_or([f64::INFINITY; 7]);
        ResolveError::JointRate {
            kind: RateKind::Acceleration,
            joint: acc.1 + 1,
            index: acc.0,
            t: samples[acc.0].t,
            needed: acc.2.abs(),
            allowed: limit[acc.1],
            duration,
            with_limit,
        }
    })
}
