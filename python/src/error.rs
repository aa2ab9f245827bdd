//! Errors raised to Python: `redres.RedresError` (a `ValueError`) for bad values and
//! library failures, `TypeError` for inputs that are not numbers at all.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(
    redres,
    RedresError,
    PyValueError,
    "A redres failure: bad input (shape, value, non-finite number, not a rotation, invalid \
branch or geometry) or a library error (unreachable pose, phi outside the feasible set, \
config error). The message is the library's, naming what and where."
);

/// A failure in the binding layer, before it becomes a Python exception. Kept free of the
/// GIL so that batch code can produce it on rayon threads.
#[derive(Debug)]
pub enum BindError {
    /// An error from the library.
    Lib(redres::Error),
    /// A bad value noticed by the binding (shape, bottom row of T, branch signs).
    Value(String),
    /// Not numbers at all (strings, objects, complex).
    Type(String),
}

impl From<redres::Error> for BindError {
    fn from(e: redres::Error) -> Self {
        BindError::Lib(e)
    }
}

impl From<redres::KinematicsError> for BindError {
    fn from(e: redres::KinematicsError) -> Self {
        BindError::Lib(e.into())
    }
}

impl From<redres::resolver::ResolveError> for BindError {
    fn from(e: redres::resolver::ResolveError) -> Self {
        BindError::Lib(e.into())
    }
}

impl From<redres::trajectory::TrajectoryError> for BindError {
    fn from(e: redres::trajectory::TrajectoryError) -> Self {
        BindError::Lib(e.into())
    }
}

impl From<redres::robot::RobotError> for BindError {
    fn from(e: redres::robot::RobotError) -> Self {
        match e {
            redres::robot::RobotError::Kinematics(e) => BindError::Lib(e.into()),
            e => BindError::Value(e.to_string()),
        }
    }
}

impl BindError {
    /// Prefix the message with where it happened (e.g. `"poses[12]"`).
    pub fn at(self, place: &str) -> BindError {
        match self {
            BindError::Lib(e) => BindError::Value(format!("{place}: {e}")),
            BindError::Value(s) => BindError::Value(format!("{place}: {s}")),
            BindError::Type(s) => BindError::Type(format!("{place}: {s}")),
        }
    }
}

impl From<BindError> for PyErr {
    fn from(e: BindError) -> PyErr {
        match e {
            BindError::Lib(e) => RedresError::new_err(e.to_string()),
            BindError::Value(s) => RedresError::new_err(s),
            BindError::Type(s) => PyTypeError::new_err(s),
        }
    }
}

/// Result type of the binding layer.
pub type BindResult<T> = Result<T, BindError>;

/// A `RedresError` with this message.
pub fn value(msg: impl Into<String>) -> BindError {
    BindError::Value(msg.into())
}
