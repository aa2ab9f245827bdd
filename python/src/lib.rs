//! Python bindings of redres: `redres.Arm`, `redres.plan`, `redres.plan_toml`,
//! `redres.Config`, `redres.OnlineResolver`, `redres.Plan`, `redres.RedresError`. A thin
//! layer: one binding per library entry point, conversions in [`convert`], errors in
//! [`error`]; settings and paths are checked by the library's config layer.

#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
// As in the library: every unsafe operation in its own block with a `// SAFETY:` comment.
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]

mod arm;
mod config;
mod convert;
mod error;
mod online;
mod plan;

use pyo3::prelude::*;

/// redres: kinematics, closed-form IK over the redundancy angle, singularities and
/// optimisation-based redundancy resolution of a 7-DOF arm (Shi et al., Sensors 2021).
#[pymodule]
fn _redres(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RedresError", m.py().get_type::<error::RedresError>())?;
    m.add_class::<arm::PyArm>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<config::PyConfig>()?;
    m.add_class::<online::PyOnlineResolver>()?;
    m.add_function(wrap_pyfunction!(config::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::plan_toml, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
