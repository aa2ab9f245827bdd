//! `redres.Arm(...)`: the arm from Python values (geometry, tool, base, joint conventions,
//! limits), converted and handed to the library's `Robot` builders, which check them.

use crate::convert::{f64_array, one_pose};
use crate::error::{value, BindError, BindResult};
use pyo3::prelude::*;
use redres::robot::Robot;
use redres::{Geometry, JointLimit, Sign};

/// The robot of `Arm(geometry, tool=, base=, joint_offsets=, joint_directions=, limits=)`.
pub fn robot(
    geometry: Option<&Bound<'_, PyAny>>,
    tool: Option<&Bound<'_, PyAny>>,
    base: Option<&Bound<'_, PyAny>>,
    joint_offsets: Option<&Bound<'_, PyAny>>,
    joint_directions: Option<&Bound<'_, PyAny>>,
    limits: Option<&Bound<'_, PyAny>>,
) -> PyResult<Robot> {
    let g = match given(geometry) {
        None => Geometry::PAPER,
        Some(obj) => {
            let a = f64_array(obj, "geometry")?;
            if a.shape.len() != 1 {
                return Err(value(format!(
                    "geometry: expected 4 numbers [d1, d2, d3, d4], got shape {:?}",
                    a.shape
                ))
                .into());
            }
            Geometry::from_slice(&a.data).map_err(BindError::from)?
        }
    };
    let mut robot = Robot::new(g);
    if let Some(t) = given(tool) {
        robot = robot.with_tool(one_pose(t, "tool")?);
    }
    if let Some(b) = given(base) {
        robot = robot.with_base(one_pose(b, "base")?);
    }
    if let Some(o) = given(joint_offsets) {
        robot = robot
            .with_joint_offsets(seven(o, "joint_offsets")?)
            .map_err(BindError::from)?;
    }
    if let Some(d) = given(joint_directions) {
        robot = robot.with_joint_directions(directions(d)?);
    }
    if let Some(l) = given(limits) {
        robot = robot.with_limits(limits_from(l)?);
    }
    Ok(robot)
}

/// An argument that was given and is not `None`.
pub fn given<'a, 'py>(o: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    o.filter(|o| !o.is_none())
}

/// One limit from a row `[min, max]`: `[-inf, inf]` is continuous (`None`).
fn limit_of(j: usize, lo: f64, hi: f64) -> BindResult<Option<JointLimit>> {
    if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
        return Ok(None);
    }
    Ok(Some(JointLimit::new_any(j + 1, lo, hi)?))
}

/// `limits`: a list of 7 entries (`None` or `[min, max]`), or a (7, 2) array.
fn limits_from(obj: &Bound<'_, PyAny>) -> PyResult<[Option<JointLimit>; 7]> {
    let mut lim = [None; 7];
    let is_array = obj.cast::<numpy::PyUntypedArray>().is_ok();
    if !is_array {
        if let Ok(items) = obj.extract::<Vec<Bound<'_, PyAny>>>() {
            if items.len() != 7 {
                return Err(value(format!(
                    "limits: expected 7 entries ([min, max] or None per joint), got {}",
                    items.len()
                ))
                .into());
            }
            for (j, (item, slot)) in items.iter().zip(lim.iter_mut()).enumerate() {
                if item.is_none() {
                    continue;
                }
                let a = f64_array(item, &format!("limits[{j}]"))?;
                let [lo, hi] = a.data.as_slice() else {
                    return Err(value(format!(
                        "limits[{j}]: expected [min, max] or None, got shape {:?}",
                        a.shape
                    ))
                    .into());
                };
                *slot = limit_of(j, *lo, *hi)?;
            }
            return Ok(lim);
        }
    }
    let a = f64_array(obj, "limits")?;
    if a.shape != [7, 2] {
        return Err(value(format!(
            "limits: expected shape (7, 2) ([min, max] per joint, rad), got {:?}",
            a.shape
        ))
        .into());
    }
    for (j, slot) in lim.iter_mut().enumerate() {
        *slot = limit_of(j, a.data[2 * j], a.data[2 * j + 1])?;
    }
    Ok(lim)
}

/// Seven numbers (`what`: offsets, seed).
pub fn seven(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 7]> {
    let a = f64_array(obj, what)?;
    <[f64; 7]>::try_from(a.data.as_slice())
        .ok()
        .filter(|_| a.shape.len() == 1)
        .ok_or_else(|| {
            value(format!(
                "{what}: expected 7 numbers, got shape {:?}",
                a.shape
            ))
            .into()
        })
}

/// Seven joint directions, each 1 or -1.
fn directions(obj: &Bound<'_, PyAny>) -> PyResult<[Sign; 7]> {
    let v = seven(obj, "joint_directions")?;
    let mut out = [Sign::Pos; 7];
    for (j, (&d, slot)) in v.iter().zip(out.iter_mut()).enumerate() {
        *slot = if d == 1.0 {
            Sign::Pos
        } else if d == -1.0 {
            Sign::Neg
        } else {
            return Err(value(format!(
                "joint_directions[{j}] = {d}: a direction is 1 or -1"
            ))
            .into());
        };
    }
    Ok(out)
}
