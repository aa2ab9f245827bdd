//! Set-up that the suites need on a fresh machine, done by the tests themselves so that
//! `cargo test` alone (README's test command) installs what is missing and runs every
//! suite. Each step runs a script of `.ci/` once per test process; a failed step fails the
//! test that needs it with the script's output (no test skips).

use std::path::Path;
use std::process::Command;
use std::sync::OnceLock;

/// Run `bash <script>` from the repository root once per process; `Err` holds its output.
fn run_once(
    cell: &'static OnceLock<Result<String, String>>,
    script: &str,
) -> Result<String, String> {
    cell.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut words = script.split_whitespace();
        let file = words.next().unwrap_or(script);
        match Command::new("bash")
            .arg(root.join(file))
            .args(words)
            .current_dir(root)
            .output()
        {
            Ok(out) => {
                let text = format!(
                    "{script}: exit {:?}\n--- stdout\n{}\n--- stderr\n{}",
                    out.status.code(),
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
                if out.status.success() {
                    Ok(text)
                } else {
                    Err(text)
                }
            }
            Err(e) => Err(format!("{script}: cannot run bash: {e}")),
        }
    })
    .clone()
}

/// Debian's chromium, Node.js and `npm ci` in tests/browser (`.ci/view.sh`, idempotent:
/// a second run installs nothing).
pub fn browser() {
    static CELL: OnceLock<Result<String, String>> = OnceLock::new();
    if let Err(log) = run_once(&CELL, ".ci/view.sh") {
        panic!("browser set-up failed:\n{log}");
    }
}

/// The Python packages the tests use (pytest, the Robotics Toolbox, toppra, maturin),
/// pip-installed when missing (`.ci/python.sh deps`). Every test that runs python3 calls
/// this first, so that no two pip processes install into one environment at once.
pub fn python_packages() {
    static CELL: OnceLock<Result<String, String>> = OnceLock::new();
    if let Err(log) = run_once(&CELL, ".ci/python.sh deps") {
        panic!("python set-up failed:\n{log}");
    }
}

/// Build and install the Python package and run its pytest suite (`.ci/python.sh`).
pub fn python_suite() -> Result<String, String> {
    python_packages();
    static CELL: OnceLock<Result<String, String>> = OnceLock::new();
    run_once(&CELL, ".ci/python.sh")
}
