//! The Python package's suite (python/tests, pytest), run from `cargo test` so that the one
//! test command covers it: `.ci/python.sh` installs what is missing (pytest, the Robotics
//! Toolbox and the other peers the suite compares with), builds the package with pip
//! (maturin) and runs pytest, failing when pytest fails or collects no test.

use crate::setup;

#[test]
fn python_suite_passes() {
    match setup::python_suite() {
        Ok(log) => {
            // The pytest summary line, so that `cargo test`'s output shows what ran.
            let summary = log
                .lines()
                .rev()
                .find(|l| l.contains(" passed"))
                .unwrap_or("(no pytest summary line)");
            println!("python suite: {summary}");
            assert!(
                summary.contains(" passed") && !summary.contains(" failed"),
                "python suite did not report passing tests:\n{log}"
            );
        }
        Err(log) => panic!("python suite failed:\n{log}"),
    }
}
