//! The architecture refactor (issue 9) changes no number, and the robot model (issue 10)
//! changes only what its continuity rule asks: `configs/case1.toml` and
//! `configs/case3.toml` give, from the resolver on the model, byte-identical
//! `trajectory.csv` to the pre-refactor build (main @ 14e3104, `redres plan <config>
//! --no-figures`; identical with 1 and 2 threads). The plan's `trajectory.csv` then holds
//! the continuous joints: Case 1 is unchanged, Case 3's q5 column differs by exact
//! multiples of 2π where the wrapped angle jumped, and nothing else changes. Only the
//! first 13 columns are compared (the joint rates added since follow the joints).

use redres::{config, plan, resolver};
use sha2::{Digest, Sha256};
use std::f64::consts::TAU;
use std::path::Path;

/// SHA-256 of `trajectory.csv` before the refactor. Case 3's since 2026-12-25 (issue 24):
/// Clarabel's static regularisation is now relative to the SQP model's curvature (the
/// default 10⁻⁸ outweighed it from N ≈ 3000), which moves Case 3's plan by round-off, at most
/// 3.3e-9 rad in φ and 4.4e-9 rad in a joint, to the same optimum (cost 2.9e-15 lower;
/// BENCHMARKS.md, "SQP iterations against N"). Case 1 holds θ2 exactly and keeps the default.
const BASELINE: [(&str, &str); 2] = [
    (
        "case1.toml",
        "250ccde140997661151b7c5a034303fdb89347b6ff50c213cc9f3e4e33dde0fc",
    ),
    (
        "case3.toml",
        "11e9037cc575f1faefa9130ff89c55938af590c6b2799b6159f2d739ab299b61",
    ),
];

/// The first 13 columns of each line (the baseline's `t` … `rot_err`).
fn first_13(csv: &str) -> String {
    csv.lines()
        .map(|l| {
            let cut = l.match_indices(',').nth(12).map_or(l.len(), |(i, _)| i);
            format!("{}\n", &l[..cut])
        })
        .collect()
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The CSV columns (after the header) that differ between `old` and `new`, checking that
/// they differ only in q1..q7 and there by `old + 2πk` exactly (k ≠ 0 an integer).
fn changed_columns(old: &str, new: &str) -> Vec<String> {
    let header: Vec<&str> = old.lines().next().unwrap().split(',').collect();
    assert_eq!(new.lines().next().unwrap(), old.lines().next().unwrap());
    let mut changed = std::collections::BTreeSet::new();
    for (i, (lo, ln)) in old.lines().zip(new.lines()).enumerate().skip(1) {
        for (c, (a, b)) in lo.split(',').zip(ln.split(',')).enumerate() {
            if a == b {
                continue;
            }
            let name = header[c];
            assert!(
                name.starts_with('q'),
                "row {i}: column {name} changed: {a} → {b}"
            );
            let (a, b): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
            let k = ((b - a) / TAU).round();
            assert!(k != 0.0, "row {i}: {name} {a} → {b}");
            assert_eq!(
                (a + TAU * k).to_bits(),
                b.to_bits(),
                "row {i}: {name}: {b} is not {a} + 2π·{k} to the bit"
            );
            changed.insert(name.to_string());
        }
    }
    assert_eq!(old.lines().count(), new.lines().count());
    changed.into_iter().collect()
}

#[test]
fn trajectory_csv_is_the_baseline_made_continuous() {
    for (name, want) in BASELINE {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .join(name);
        let p = config::load(&path).unwrap();
        let run = plan::run(&p, &|| {}).unwrap();
        let model =
            resolver::resolve_model(&p.robot.model_arm(), &run.samples, &p.settings, &|| {})
                .unwrap();
        let model_run = plan::PlanResult {
            resolution: model,
            ..run.clone()
        };
        let csv = plan::trajectory_csv(&run);
        assert_eq!(csv.lines().next().unwrap().split(',').count(), 13 + 14);
        let old = first_13(&plan::trajectory_csv(&model_run));
        assert_eq!(
            hex(&Sha256::digest(old.as_bytes())),
            want,
            "{name}: the resolver's trajectory.csv changed"
        );
        let new = first_13(&csv);
        let changed = changed_columns(&old, &new);
        println!("{name}: columns made continuous: {changed:?}");
        match name {
            "case1.toml" => assert_eq!(hex(&Sha256::digest(new.as_bytes())), want),
            _ => assert_eq!(changed, ["q5"], "{name}"),
        }
    }
}
