//! The candidate grid of the resolver against its scalar reference and against the
//! definitions of its row statistics, on the paper's Cases 1 and 3.

use redres::config::{self, Plan};
use redres::ik::IkProblem;
use redres::resolver::candidates::{evaluate, evaluate_cell, prepare, CandidateGrid, Cell};
use redres::resolver::{BranchChoice, ResolverSettings};
use redres::singularity::SingularSet;
use redres::trajectory::Sample;
use redres::{Arm, Branch, JointLimit};
use std::path::Path;

/// A case config of `configs/`.
fn load(name: &str) -> Plan {
    config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap()
}

/// Limits [lo + 0.1 j, hi + 0.1 j] on joint j (from 0): tight enough to exclude cells.
fn tight(lo: f64, hi: f64) -> [JointLimit; 7] {
    std::array::from_fn(|j| {
        JointLimit::new(j + 1, lo + 0.1 * j as f64, hi + 0.1 * j as f64).unwrap()
    })
}

/// The prepared samples and the grid of one branch.
fn grid(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    branch: Branch,
) -> (Vec<IkProblem>, Vec<SingularSet>, CandidateGrid) {
    let (problems, singular) = prepare(arm, samples).unwrap();
    let g = evaluate(arm, samples, &problems, &singular, settings, branch, &|| {});
    (problems, singular, g)
}

/// The batched, row-hoisted grid against the scalar `evaluate_cell`, cell by cell and
/// bit by bit: Cases 1 and 3 as configured, and with joint limits tight enough to
/// exclude cells, on every branch (with and without the limits).
#[test]
fn evaluate_matches_evaluate_cell_to_the_bit() {
    let mut counts = [0usize; 5];
    for name in ["configs/case1.toml", "configs/case3.toml"] {
        let p = load(name);
        let samples = p.trajectory.sample(60).unwrap();
        let settings = p.settings.modified(|b| b.grid = 301).unwrap();
        let BranchChoice::Fixed(b0) = p.settings.branch else {
            panic!("{name}: fixed branch expected")
        };
        let tight = p.robot.model_arm().with_limits(tight(-2.5, 2.0));
        // The arm without limits on every branch too: its grid takes the ω-only kernel.
        for (arm, branch) in [(p.robot.model_arm(), b0), (tight.clone(), b0)]
            .into_iter()
            .chain(
                Branch::ALL
                    .into_iter()
                    .flat_map(|b| [(tight.clone(), b), (p.robot.model_arm(), b)]),
            )
        {
            let (problems, singular, g) = grid(&arm, &samples, &settings, branch);
            for i in 0..g.rows() {
                let row = g.row_joints(i);
                assert_eq!(row.len(), g.cols());
                for (k, &phi) in g.phis().iter().enumerate() {
                    let (c, w, q) =
                        evaluate_cell(&arm, &problems[i], &singular[i], &settings, phi, branch);
                    let at = g.idx(i, k);
                    assert_eq!(g.cells()[at], c, "{name} {branch} ({i}, {k})");
                    assert_eq!(g.omega()[at].to_bits(), w.to_bits());
                    for j in 0..7 {
                        assert_eq!(row[k][j].to_bits(), q[j].to_bits());
                        assert_eq!(g.joints_at(i, k)[j].to_bits(), q[j].to_bits());
                    }
                    counts[c as usize] += 1;
                }
            }
        }
    }
    // Every kind of cell but the rarest occurred, so each test in the chain was taken.
    assert!(
        counts[0] > 0 && counts[1] > 0 && counts[2] > 0 && counts[3] > 0,
        "{counts:?}"
    );
}

/// ω_ref and the argmax from the per-row statistics against one scan of the whole grid
/// (the definitions), before and after a floor excludes cells: Case 3 with tight joint
/// limits on every branch (rows with and without admissible cells).
#[test]
fn row_statistics_agree_with_a_scan_of_the_grid() {
    let p = load("configs/case3.toml");
    let samples = p.trajectory.sample(80).unwrap();
    let settings = p.settings.modified(|b| b.grid = 360).unwrap();
    let arm = p.robot.model_arm().with_limits(tight(-2.0, 1.5));
    let scan = |g: &CandidateGrid| {
        let w = (0..g.len())
            .filter(|&c| g.cells()[c] == Cell::Admissible)
            .map(|c| g.omega()[c])
            .fold(0.0, f64::max);
        let best: Vec<Option<usize>> = (0..g.rows())
            .map(|i| {
                let mut best: Option<(usize, f64)> = None;
                for k in 0..g.cols() {
                    let w = g.omega()[g.idx(i, k)];
                    if g.admissible(i, k) && best.is_none_or(|(_, b)| w > b) {
                        best = Some((k, w));
                    }
                }
                best.map(|(k, _)| k)
            })
            .collect();
        (if w > 0.0 { w } else { 1.0 }, best)
    };
    let (mut empty_rows, mut floors) = (0, 0);
    for branch in Branch::ALL {
        let (_, _, mut g) = grid(&arm, &samples, &settings, branch);
        for fraction in [0.0, 0.6, 0.9, 1.5] {
            if fraction > 0.0 {
                g.exclude_below(fraction * g.omega_ref());
                floors += 1;
            }
            let (w, best) = scan(&g);
            assert_eq!(g.omega_ref().to_bits(), w.to_bits(), "{branch} {fraction}");
            assert_eq!(g.argmax(), best, "{branch} {fraction}");
            empty_rows += best.iter().filter(|b| b.is_none()).count();
        }
    }
    assert!(
        floors == 24 && empty_rows > 0,
        "{empty_rows} rows without a cell"
    );
}
