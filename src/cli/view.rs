//! `redres view DIR`: write the offline viewer of a plan output directory.

use super::args::ViewArgs;
use super::CliError;

/// Write `DIR/view.html` and say where.
pub fn run(a: &ViewArgs) -> Result<String, CliError> {
    let path = redres::view::write_view(&a.dir)?;
    Ok(format!("wrote {}", path.display()))
}
