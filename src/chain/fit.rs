//! The nominal arm fitted to a true chain: the nearest ideal arm of the paper's topology
//! (geometry d1..d4, base, tool, joint offsets and directions).
//!
//! From the seven axes at the zero configuration (lines in the world), like the URDF
//! import's extraction but without its tolerance checks:
//!
//! 1. S and z₀ as the chain's ([`Chain::shoulder`], [`Chain::z0`]); d1 the distance from
//!    the foot of the world origin on axis 1 to S (d2 if they coincide, frame 0 then moved
//!    down axis 1 by d2);
//! 2. n, the common direction of axes 2, 3, 4: their sign-aligned mean made perpendicular to
//!    z₀; P the plane through S normal to n; A = axis 3 ∩ P, E = axis 4 ∩ P;
//! 3. W: the point nearest to axes 5, 6, 7 in the least-squares sense, projected onto P;
//! 4. z₅ = unit(EW), z₆ = axis 6 made perpendicular to z₅, z₇ = axis 7 made perpendicular
//!    to z₆; x₇ = link 7's x axis (else y) made perpendicular to z₇;
//! 5. d2 = |SA|, d3 = |AE|, d4 = |EW|; the offsets are the model's angles at q = 0 and the
//!    directions the signs of (true axis · model axis). A model axis points along its joint's
//!    local z when the true axis is within 60° of ±z there, else along the true axis.
//! 6. The tool makes the nominal TCP at q = 0 the true one exactly.
//!
//! On an ideal chain every step is exact: the fit gives the arm back (to round-off).

use super::{Chain, ChainError, Transform};
use crate::arm::{Arm, Geometry};
use crate::ik::Sign;
use crate::pose::Pose;
use nalgebra::{Matrix3, Vector3};

/// Below this distance (mm) two points coincide in the fit.
pub(super) const COINCIDE: f64 = 1e-6;

/// The nominal arm of a chain ([`fit_nominal`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalParts {
    /// d1..d4.
    pub geometry: Geometry,
    /// Frame 0 in the world.
    pub base: Pose,
    /// The TCP in frame 7.
    pub tool: Pose,
    /// θ_model = direction·q + offset.
    pub offsets: [f64; 7],
    /// The joint directions.
    pub directions: [Sign; 7],
}

/// The model axis for a true axis `a` (world) whose local direction is `local`.
pub(super) fn model_axis(a: &Vector3<f64>, local: &Vector3<f64>) -> Vector3<f64> {
    if local.z < -0.5 {
        -a
    } else {
        *a
    }
}

fn perpendicular(v: &Vector3<f64>, z: &Vector3<f64>) -> Option<Vector3<f64>> {
    let p = v - z * v.dot(z);
    let n = p.norm();
    (n > 1e-6).then(|| p / n)
}

fn angle_about(from: &Vector3<f64>, to: &Vector3<f64>, axis: &Vector3<f64>) -> f64 {
    from.cross(to).dot(axis).atan2(from.dot(to))
}

fn degenerate(what: &'static str) -> ChainError {
    ChainError::Degenerate { what }
}

/// The nominal arm of `chain` (module docs).
pub fn fit_nominal(chain: &Chain) -> Result<NominalParts, ChainError> {
    let f = chain.frames(&[0.0; 7]);
    let (o, ax) = (f.origins, f.axes);
    let local = |i: usize| chain.joints[i].axis;
    let s = chain.shoulder;
    let z0 = chain.z0;
    // 2. n and the plane P.
    let z2 = model_axis(&ax[1], &local(1));
    let mut n = z2;
    for i in [2, 3] {
        n += if ax[i].dot(&z2) < 0.0 { -ax[i] } else { ax[i] };
    }
    let n = perpendicular(&n, &z0).ok_or(degenerate("axes 2-4 are parallel to axis 1"))?;
    let cross_p = |i: usize| {
        let den = ax[i].dot(&n);
        (den.abs() > 1e-9).then(|| o[i] + ax[i] * ((s - o[i]).dot(&n) / den))
    };
    let a_pt = cross_p(2).ok_or(degenerate("axis 3 is parallel to the plane P"))?;
    let e_pt = cross_p(3).ok_or(degenerate("axis 4 is parallel to the plane P"))?;
    // 3. W.
    let mut m = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for i in 4..7 {
        let proj = Matrix3::identity() - ax[i] * ax[i].transpose();
        m += proj;
        b += proj * o[i];
    }
    let w_ls = m
        .lu()
        .solve(&b)
        .ok_or(degenerate("axes 5, 6, 7 are parallel: no wrist centre"))?;
    let w = w_ls - n * (w_ls - s).dot(&n);
    let (d2, d3, d4) = ((a_pt - s).norm(), (e_pt - a_pt).norm(), (w - e_pt).norm());
    if !(d2 > COINCIDE && d3 > COINCIDE && d4 > COINCIDE) {
        return Err(degenerate("S, A, E, W do not span three links"));
    }
    // 1. d1 and frame 0.
    let foot = s + z0 * (-s).dot(&z0);
    let (d1, z0) = if (s - foot).norm() > COINCIDE {
        ((s - foot).norm(), z0)
    } else {
        (d2, z0)
    };
    let x0 = perpendicular(&Vector3::x(), &z0)
        .or_else(|| perpendicular(&Vector3::y(), &z0))
        .ok_or(degenerate("no frame 0"))?;
    let r0 = Matrix3::from_columns(&[x0, z0.cross(&x0), z0]);
    let base = Pose::try_from_matrix(r0, s - z0 * d1).map_err(|_| degenerate("no frame 0"))?;
    // 4. The model axes and the zero angles (as the URDF import's extraction).
    let z2 = if n.dot(&z2) < 0.0 { -n } else { n };
    let y1 = -z2;
    let x1 = y1.cross(&z0);
    let x2 = (a_pt - s).normalize();
    let x3 = (e_pt - a_pt).normalize();
    let y4 = -(w - e_pt).normalize();
    let x4 = y4.cross(&z2);
    let z5 = -y4;
    let z6 = perpendicular(&model_axis(&ax[5], &local(5)), &z5)
        .ok_or(degenerate("axis 6 is parallel to axis 5"))?;
    let x5 = (-z6).cross(&z5);
    let z7 = perpendicular(&model_axis(&ax[6], &local(6)), &z6)
        .ok_or(degenerate("axis 7 is parallel to axis 6"))?;
    let x6 = (-z7).cross(&z6);
    let x7 = perpendicular(&f.flange.r.column(0).into_owned(), &z7)
        .or_else(|| perpendicular(&f.flange.r.column(1).into_owned(), &z7))
        .ok_or(degenerate("no frame 7"))?;
    let offsets = [
        angle_about(&x0, &x1, &z0),
        angle_about(&x1, &x2, &z2),
        angle_about(&x2, &x3, &z2),
        angle_about(&x3, &x4, &z2),
        angle_about(&x4, &x5, &z5),
        angle_about(&x5, &x6, &z6),
        angle_about(&x6, &x7, &z7),
    ];
    let model_z = [z0, z2, z2, z2, z5, z6, z7];
    let directions: [Sign; 7] = std::array::from_fn(|i| Sign::of(ax[i].dot(&model_z[i])));
    let geometry =
        Geometry::new(d1, d2, d3, d4).map_err(|_| degenerate("link lengths out of range"))?;
    // 6. The tool.
    let arm = Arm::new(geometry);
    let wrist0 = Transform::of(&base).then(&Transform::of(&crate::fk::fk(
        &arm,
        &crate::joints::Joints::new_unchecked(offsets),
    )));
    let tool = wrist0.inverse().then(&f.tcp);
    let tool = Pose::try_from_matrix(tool.r, tool.p).map_err(|_| degenerate("no tool frame"))?;
    Ok(NominalParts {
        geometry,
        base,
        tool,
        offsets,
        directions,
    })
}
