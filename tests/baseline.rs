//! The architecture refactor (issue 9) changes no number: `configs/case1.toml` and
//! `configs/case3.toml` give byte-identical `trajectory.csv` to the pre-refactor build
//! (main @ 14e3104, `redres plan <config> --no-figures`; identical with 1 and 2 threads)
//! in their first 13 columns (the joint rates added since follow them).

use redres::{config, plan};
use sha2::{Digest, Sha256};
use std::path::Path;

/// SHA-256 of `trajectory.csv` before the refactor.
const BASELINE: [(&str, &str); 2] = [
    (
        "case1.toml",
        "250ccde140997661151b7c5a034303fdb89347b6ff50c213cc9f3e4e33dde0fc",
    ),
    (
        "case3.toml",
        "55f1d33c5aa461e68e570ff29822239bcaabd2d6143a1caf965b85793e82805b",
    ),
];

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn trajectory_csv_is_byte_identical_to_the_pre_refactor_baseline() {
    for (name, want) in BASELINE {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .join(name);
        let p = config::load(&path).unwrap();
        let run = plan::run(&p, &|| {}).unwrap();
        // The file has since gained dq1..dq7, ddq1..ddq7 after the 13 columns of the
        // baseline: those 13 must be byte-identical.
        let csv = plan::trajectory_csv(&run);
        let old: String = csv
            .lines()
            .map(|l| {
                let cut = l.match_indices(',').nth(12).map_or(l.len(), |(i, _)| i);
                format!("{}\n", &l[..cut])
            })
            .collect();
        assert_eq!(csv.lines().next().unwrap().split(',').count(), 13 + 14);
        let got = hex(&Sha256::digest(old.as_bytes()));
        assert_eq!(got, want, "{name}: trajectory.csv changed");
    }
}
