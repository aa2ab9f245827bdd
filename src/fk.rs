//! Forward kinematics from the modified (Craig) D-H table ([`dh_table`];
//! docs/CONVENTIONS.md, "D-H table").
//!
//! Each joint transform is `T_{i-1,i} = RotX(α_{i-1}) · TransX(a_{i-1}) · RotZ(θ_i) · TransZ(d_i)`:
//!
//! | i | a_{i-1} | α_{i-1} | d_i |
//! |---|---|---|---|
//! | 1 | 0  | 0    | d1 |
//! | 2 | 0  | +π/2 | 0  |
//! | 3 | d2 | 0    | 0  |
//! | 4 | d3 | 0    | 0  |
//! | 5 | 0  | +π/2 | d4 |
//! | 6 | 0  | +π/2 | 0  |
//! | 7 | 0  | +π/2 | 0  |
//!
//! There is no tool frame: the end-effector position is the wrist centre W.

use crate::arm::{Arm, Geometry};
use crate::joints::Joints;
use crate::pose::Pose;
use nalgebra::{Matrix3, Rotation3, Vector3};

/// A rigid frame in the base frame: orientation (columns x, y, z) and origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Orientation; its columns are the frame's x, y, z axes in base coordinates.
    pub rotation: Matrix3<f64>,
    /// Origin in base coordinates, mm.
    pub origin: Vector3<f64>,
}

impl Frame {
    const IDENTITY: Frame = Frame {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        origin: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The frame's z axis (the joint axis), base coordinates.
    #[must_use]
    pub fn z(&self) -> Vector3<f64> {
        self.rotation.column(2).into_owned()
    }

    /// `self ∘ T_{i-1,i}` for one D-H row. `alpha_half_pi` selects α = +π/2 (else α = 0),
    /// the only two values in this table, so that cos(π/2) is exactly 0.
    fn then_dh(&self, alpha_half_pi: bool, a: f64, theta: f64, d: f64) -> Frame {
        let (s, c) = theta.sin_cos();
        // Local transform: R = RotX(α)·RotZ(θ), p = (a, −sα·d, cα·d).
        let (r_local, p_local) = if alpha_half_pi {
            (
                Matrix3::new(c, -s, 0.0, 0.0, 0.0, -1.0, s, c, 0.0),
                Vector3::new(a, -d, 0.0),
            )
        } else {
            (
                Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
                Vector3::new(a, 0.0, d),
            )
        };
        Frame {
            rotation: self.rotation * r_local,
            origin: self.origin + self.rotation * p_local,
        }
    }
}

/// One row of the modified D-H table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// α_{i-1} = +π/2 (else 0): the only two values in this table, kept as a flag so that
    /// cos(π/2) is exactly 0.
    pub alpha_half_pi: bool,
    /// a_{i-1}, mm.
    pub a: f64,
    /// d_i, mm.
    pub d: f64,
}

/// The D-H table of `geometry`, rows i = 1..7 (index 0 is joint 1): the one table behind
/// FK and the URDF export.
///
/// ```
/// use redres::{fk::dh_table, Geometry};
/// let t = dh_table(&Geometry::PAPER);
/// assert_eq!((t[0].a, t[0].d), (0.0, 10.0)); // d1
/// assert_eq!((t[2].a, t[3].a), (20.0, 30.0)); // a2 = d2, a3 = d3
/// assert!(t[4].alpha_half_pi && t[4].d == 20.0); // α4 = π/2, d5 = d4
/// ```
#[must_use]
pub fn dh_table(g: &Geometry) -> [DhRow; 7] {
    let row = |alpha_half_pi, a, d| DhRow {
        alpha_half_pi,
        a,
        d,
    };
    [
        row(false, 0.0, g.d1()),
        row(true, 0.0, 0.0),
        row(false, g.d2(), 0.0),
        row(false, g.d3(), 0.0),
        row(true, 0.0, g.d4()),
        row(true, 0.0, 0.0),
        row(true, 0.0, 0.0),
    ]
}

/// All seven joint frames {1}..{7} in the base frame (index 0 is frame {1}).
///
/// ```
/// use redres::{Arm, Joints, fk::frames};
/// let f = frames(&Arm::paper(), &Joints::try_new([0.0; 7]).unwrap());
/// // Frame {1} sits at the shoulder S = (0, 0, d1).
/// assert!((f[0].origin.z - 10.0).abs() < 1e-12);
/// ```
#[must_use]
pub fn frames(arm: &Arm, q: &Joints) -> [Frame; 7] {
    let mut out = [Frame::IDENTITY; 7];
    let mut cur = Frame::IDENTITY;
    let table = dh_table(arm.geometry());
    for (i, (slot, row)) in out.iter_mut().zip(table).enumerate() {
        cur = cur.then_dh(row.alpha_half_pi, row.a, q.as_vector()[i], row.d);
        *slot = cur;
    }
    out
}

/// The named points S, A, E, W (docs/CONVENTIONS.md, "Units and frames"), base frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Points {
    /// S = (0, 0, d1), the shoulder (origin of frames 1 and 2).
    pub shoulder: Vector3<f64>,
    /// A, origin of frame 3.
    pub a: Vector3<f64>,
    /// E, origin of frame 4 (elbow).
    pub elbow: Vector3<f64>,
    /// W, origin of frames 5, 6, 7 (wrist centre, end-effector position).
    pub wrist: Vector3<f64>,
}

/// The named points S, A, E, W of a configuration.
#[must_use]
pub fn points(arm: &Arm, q: &Joints) -> Points {
    let f = frames(arm, q);
    Points {
        shoulder: f[1].origin,
        a: f[2].origin,
        elbow: f[3].origin,
        wrist: f[4].origin,
    }
}

/// Forward kinematics: the pose of frame {7} (orientation) at W (position).
///
/// ```
/// use redres::{Arm, Joints, fk};
/// let pose = fk::fk(&Arm::paper(), &Joints::try_new([0.0; 7]).unwrap());
/// // All joints at zero: S-A-E along x at height d1, EW pointing down by d4.
/// let p = pose.position();
/// assert!((p.x - 50.0).abs() < 1e-12 && (p.z - (10.0 - 20.0)).abs() < 1e-12);
/// ```
#[must_use]
pub fn fk(arm: &Arm, q: &Joints) -> Pose {
    let f = frames(arm, q);
    Pose::new_unchecked(Rotation3::from_matrix_unchecked(f[6].rotation), f[6].origin)
}
