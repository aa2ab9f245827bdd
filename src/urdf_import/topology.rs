//! The topology checks on the seven axes at the URDF's zero (module docs of [`super`],
//! "What is accepted") and the extraction of the model from them ("What is extracted").

use super::{Defect, UrdfImportError, ANGLE_TOLERANCE, DISTANCE_TOLERANCE};
use crate::arm::{Geometry, JointLimit};
use crate::ik::Sign;
use crate::joints::Joints;
use crate::pose::Pose;
use crate::robot::{Rigid, Robot, RobotError};
use nalgebra::{Matrix3, Vector3};

/// A line: point and unit direction.
#[derive(Debug, Clone, Copy)]
pub(super) struct Line {
    /// A point on the line.
    pub(super) p: Vector3<f64>,
    /// Its unit direction.
    pub(super) u: Vector3<f64>,
}

/// Closest points of two lines (None if parallel) and their distance.
fn closest(a: &Line, b: &Line) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
    let w = a.p - b.p;
    let c = a.u.dot(&b.u);
    let den = 1.0 - c * c;
    if !(den > 1e-12) {
        return None;
    }
    let d = a.u.dot(&w);
    let e = b.u.dot(&w);
    let s = (c * e - d) / den;
    let t = (e - c * d) / den;
    let pa = a.p + a.u * s;
    let pb = b.p + b.u * t;
    Some((pa, pb, (pa - pb).norm()))
}

fn parallel_angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.cross(v).norm().atan2(u.dot(v).abs())
}

fn perpendicular_angle(u: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
    u.dot(v).abs().atan2(u.cross(v).norm())
}

fn distance_to_line(x: &Vector3<f64>, l: &Line) -> f64 {
    let w = x - l.p;
    (w - l.u * w.dot(&l.u)).norm()
}

fn topo(first: usize, second: usize, defect: Defect, amount: f64) -> UrdfImportError {
    UrdfImportError::Topology {
        first,
        second,
        defect,
        amount,
    }
}

fn check_perp(i: usize, k: usize, a: &Line, b: &Line) -> Result<(), UrdfImportError> {
    let e = perpendicular_angle(&a.u, &b.u);
    if e > ANGLE_TOLERANCE {
        return Err(topo(i, k, Defect::NotPerpendicular, e));
    }
    Ok(())
}

fn meet(i: usize, k: usize, a: &Line, b: &Line) -> Result<Vector3<f64>, UrdfImportError> {
    match closest(a, b) {
        Some((pa, pb, d)) if d <= DISTANCE_TOLERANCE => Ok((pa + pb) * 0.5),
        Some((_, _, d)) => Err(topo(i, k, Defect::DoNotIntersect, d)),
        None => Err(topo(i, k, Defect::NotPerpendicular, FRAC_PI_2_VALUE)),
    }
}

const FRAC_PI_2_VALUE: f64 = std::f64::consts::FRAC_PI_2;

/// The unit vector of `v` made perpendicular to `z`, or of `alt` if `v` is along `z`.
fn perpendicular_part(v: &Vector3<f64>, alt: &Vector3<f64>, z: &Vector3<f64>) -> Vector3<f64> {
    let p = v - z * v.dot(z);
    if p.norm() > 1e-6 {
        p.normalize()
    } else {
        (alt - z * alt.dot(z)).normalize()
    }
}

/// The model axis for a URDF axis `a` whose child link has z axis `c`.
fn model_axis(a: &Vector3<f64>, c: &Vector3<f64>) -> Vector3<f64> {
    if parallel_angle(a, c) <= ANGLE_TOLERANCE {
        *c
    } else {
        *a
    }
}

fn angle_about(from: &Vector3<f64>, to: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

fn sign_of(a: &Vector3<f64>, z: &Vector3<f64>) -> Sign {
    Sign::of(a.dot(z))
}

/// The named points of the zero configuration and the lengths d2..d4.
struct Points {
    s: Vector3<f64>,
    a: Vector3<f64>,
    e: Vector3<f64>,
    w: Vector3<f64>,
    d2: f64,
    d3: f64,
    d4: f64,
}

/// Frame 0 in the base link's frame, and d1.
struct Frame0 {
    r: Matrix3<f64>,
    origin: Vector3<f64>,
    d1: f64,
}

/// The topology checks and the extraction of the model (module docs).
pub(super) fn extract(
    l: &[Line],
    child: &[Rigid],
    parent_of_first: Option<Rigid>,
    tip_zero: &Rigid,
    limits: &[Option<JointLimit>],
) -> Result<Robot, UrdfImportError> {
    let pts = check_topology(l)?;
    let f0 = frame0(l, child, parent_of_first, &pts);
    let (theta, dirs) = zero_angles(l, child, &f0.r, &pts);
    let geometry =
        Geometry::new(f0.d1, pts.d2, pts.d3, pts.d4).map_err(UrdfImportError::Geometry)?;
    let base = Pose::try_from_matrix(f0.r, f0.origin).map_err(RobotError::Kinematics)?;
    let lim: [Option<JointLimit>; 7] = std::array::from_fn(|i| limits[i]);
    let no_tool = Robot::new(geometry)
        .with_base(base)
        .with_joint_offsets(theta)?
        .with_joint_directions(dirs)
        .with_limits(lim);
    let wrist = Rigid::of(&no_tool.fk(&Joints::new_unchecked([0.0; 7])).wrist);
    let tool = wrist.inverse().then(tip_zero);
    let tool = Pose::try_from_matrix(tool.r, tool.p).map_err(RobotError::Kinematics)?;
    Ok(no_tool.with_tool(tool))
}

/// Checks 1-5 of the module docs, in that order; the points S, A, E, W.
fn check_topology(l: &[Line]) -> Result<Points, UrdfImportError> {
    // 1. Axes 1 ⟂ 2 meeting at S.
    check_perp(1, 2, &l[0], &l[1])?;
    let s = meet(1, 2, &l[0], &l[1])?;
    // 2. Axes 2 ∥ 3 ∥ 4.
    for (i, k) in [(2, 3), (3, 4)] {
        let e = parallel_angle(&l[i - 1].u, &l[k - 1].u);
        if e > ANGLE_TOLERANCE {
            return Err(topo(i, k, Defect::NotParallel, e));
        }
    }
    let n = l[1].u; // normal of P
    let a_pt = {
        let tt = (s - l[2].p).dot(&n) / l[2].u.dot(&n);
        l[2].p + l[2].u * tt
    };
    let d2 = (a_pt - s).norm();
    if d2 <= DISTANCE_TOLERANCE {
        return Err(topo(2, 3, Defect::Coincide, d2));
    }
    // 3. Axis 5 ⟂ axis 4, meeting it at E in P.
    check_perp(4, 5, &l[3], &l[4])?;
    let e_pt = meet(4, 5, &l[3], &l[4])?;
    let off = (e_pt - s).dot(&n).abs();
    if off > DISTANCE_TOLERANCE {
        return Err(topo(2, 4, Defect::OffsetAlongAxes, off));
    }
    let d3 = (e_pt - a_pt).norm();
    if d3 <= DISTANCE_TOLERANCE {
        return Err(topo(3, 4, Defect::Coincide, d3));
    }
    // 4. Axes 5, 6, 7 at W.
    check_perp(5, 6, &l[4], &l[5])?;
    let w = meet(5, 6, &l[4], &l[5])?;
    check_perp(6, 7, &l[5], &l[6])?;
    let w67 = meet(6, 7, &l[5], &l[6])?;
    let miss = (w - w67).norm().max(distance_to_line(&w, &l[6]));
    if miss > DISTANCE_TOLERANCE {
        return Err(topo(5, 7, Defect::NotConcurrent, miss));
    }
    let d4 = (w - e_pt).norm();
    if d4 <= DISTANCE_TOLERANCE {
        return Err(topo(4, 6, Defect::Coincide, d4));
    }
    Ok(Points {
        s,
        a: a_pt,
        e: e_pt,
        w,
        d2,
        d3,
        d4,
    })
}

/// Frame 0 and d1 (module docs, "What is extracted").
fn frame0(l: &[Line], child: &[Rigid], parent_of_first: Option<Rigid>, pts: &Points) -> Frame0 {
    let s = pts.s;
    let parent = parent_of_first.unwrap_or(Rigid {
        r: Matrix3::identity(),
        p: Vector3::zeros(),
    });
    let foot = {
        let w0 = parent.p - l[0].p;
        l[0].p + l[0].u * w0.dot(&l[0].u)
    };
    let (z0, d1) = if (s - foot).norm() > DISTANCE_TOLERANCE {
        ((s - foot).normalize(), (s - foot).norm())
    } else {
        (model_axis(&l[0].u, &child_z(child, 0)), pts.d2)
    };
    let x0 = perpendicular_part(
        &parent.r.column(0).into_owned(),
        &parent.r.column(1).into_owned(),
        &z0,
    );
    let y0 = z0.cross(&x0);
    Frame0 {
        r: Matrix3::from_columns(&[x0, y0, z0]),
        origin: s - z0 * d1,
        d1,
    }
}

/// The z axis of child link frame `i`.
fn child_z(child: &[Rigid], i: usize) -> Vector3<f64> {
    child[i].r.column(2).into_owned()
}

/// The model's joint angles at the URDF's zero (the joint offsets) and the joint
/// directions (URDF axis · model axis), from frame 0 (`r0`) and the points.
fn zero_angles(
    l: &[Line],
    child: &[Rigid],
    r0: &Matrix3<f64>,
    pts: &Points,
) -> ([f64; 7], [Sign; 7]) {
    let (s, a_pt, e_pt, w) = (pts.s, pts.a, pts.e, pts.w);
    let x0 = r0.column(0).into_owned();
    let z0 = r0.column(2).into_owned();
    let zc = |i: usize| child_z(child, i);
    let z2 = model_axis(&l[1].u, &zc(1));
    let y1 = -z2;
    let x1 = y1.cross(&z0);
    let x2 = (a_pt - s).normalize();
    let x3 = (e_pt - a_pt).normalize();
    let y4 = -(w - e_pt).normalize();
    let x4 = y4.cross(&z2);
    let z5 = -y4;
    let z6 = model_axis(&l[5].u, &zc(5));
    let x5 = (-z6).cross(&z5);
    let z7 = model_axis(&l[6].u, &zc(6));
    let x6 = (-z7).cross(&z6);
    let x7 = perpendicular_part(
        &child[6].r.column(0).into_owned(),
        &child[6].r.column(1).into_owned(),
        &z7,
    );
    let theta = [
        angle_about(&x0, &x1, &z0),
        angle_about(&x1, &x2, &z2),
        angle_about(&x2, &x3, &z2),
        angle_about(&x3, &x4, &z2),
        angle_about(&x4, &x5, &z5),
        angle_about(&x5, &x6, &z6),
        angle_about(&x6, &x7, &z7),
    ];
    let model_z = [z0, z2, z2, z2, z5, z6, z7];
    let dirs: [Sign; 7] = std::array::from_fn(|i| sign_of(&l[i].u, &model_z[i]));
    (theta, dirs)
}
