//! URDF import: any serial chain with this arm's topology, whatever its link frames, as a
//! [`Robot`] (geometry d1..d4, base, tool, joint offsets and directions, limits).
//!
//! # What is accepted
//!
//! The chain runs from a base link (default: the root) to a tip link (default: the single
//! leaf) through exactly seven `revolute` or `continuous` joints and any number of `fixed`
//! ones. At the zero configuration the seven joint axes (lines in the base link's frame)
//! must have the structure of the model's D-H table — its α column and its zero entries,
//! only d1..d4 free:
//!
//! 1. axis 1 ⟂ axis 2, meeting at S;
//! 2. axes 2 ∥ 3 ∥ 4, with no offset along them: axis 5 meets axis 4 (at E) in the plane P
//!    through S perpendicular to them (A is where axis 3 crosses P);
//! 3. axis 5 ⟂ axis 4;
//! 4. axes 5, 6, 7 meet at one point W, with 5 ⟂ 6 and 6 ⟂ 7;
//! 5. d2 = |SA|, d3 = |AE|, d4 = |EW| are not zero.
//!
//! Checks are made in that order, to [`ANGLE_TOLERANCE`] and [`DISTANCE_TOLERANCE`]; the
//! first that fails is the error, naming the pair of axes and by how much
//! (e.g. "axes 3 and 4 are not parallel: 0.12 rad").
//!
//! # What is extracted
//!
//! The URDF only fixes the product base·Trans(0, 0, d1)·RotZ(offset1), and the sign of the
//! model axes 2, 6 and 7 only together with the offsets before them; redres takes:
//!
//! - frame 0: z0 along axis 1, pointing from the foot of the origin of joint 1's parent
//!   link on axis 1 towards S, and d1 the distance between the two (if they coincide:
//!   z0 as the axis rule below, d1 = d2); x0 the parent link's x axis (else y axis)
//!   made perpendicular to z0;
//! - the model axes z2, z6, z7: the child link's z axis if the URDF axis lies along it (an
//!   axis `0 0 -1` is a reversed joint), else the URDF axis;
//! - x7: the x axis (else y axis) of joint 7's child link made perpendicular to z7; the
//!   tool is then frame 7 → the tip link;
//! - every joint's direction: the sign of (URDF axis · model axis); its offset: the model's
//!   angle at the URDF's zero; the limits as written (`continuous`: no limit).
//!
//! A URDF written by [`crate::urdf::robot_to_urdf`] has link i = D-H frame i, so these
//! rules give back the robot that was exported.
//!
//! # Self-check
//!
//! The imported robot's FK is compared with the URDF chain's own FK (composed here from the
//! joint origins and axes) on [`SELF_CHECK_SAMPLES`] joint vectors (deterministic,
//! uniform in [−π, π]); beyond 1e-9 m or 1e-9 rad the import is refused.

mod chain;
pub mod collision;
mod error;
mod near;
mod toml_table;
mod topology;

pub use collision::{CollisionImport, ShapeRadius, SkippedShape};
pub use error::{Defect, UrdfImportError};
pub use near::{
    chain_deviations, within_bound, worst_beyond_bound, PairDeviation, NEAR_ANGLE, NEAR_DISTANCE,
};
pub use toml_table::robot_toml;

use crate::robot::Robot;
use chain::{LinkTree, ZeroChain};

/// Angular tolerance of the topology checks, rad.
pub const ANGLE_TOLERANCE: f64 = 1e-9;
/// Distance tolerance of the topology checks, mm (1e-9 m).
pub const DISTANCE_TOLERANCE: f64 = 1e-6;
/// Number of joint vectors of the self-check.
pub const SELF_CHECK_SAMPLES: usize = 1000;
/// Self-check tolerance on the TCP position, mm (1e-9 m).
pub const SELF_CHECK_POSITION: f64 = 1e-6;
/// Self-check tolerance on the TCP orientation, rad.
pub const SELF_CHECK_ROTATION: f64 = 1e-9;

/// An imported robot and what the import measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Imported {
    /// The robot.
    pub robot: Robot,
    /// The base link used.
    pub base_link: String,
    /// The tip link used.
    pub tip_link: String,
    /// The seven moving joints, in chain order.
    pub joint_names: [String; 7],
    /// Largest self-check TCP position difference, mm.
    pub self_check_position_mm: f64,
    /// Largest self-check TCP orientation difference, rad.
    pub self_check_rotation_rad: f64,
    /// How the chain was classified.
    pub class: ChainClass,
    /// The deviation of each pair of axes from its ideal relation.
    pub deviations: Vec<PairDeviation>,
    /// The link radii read from the `<collision>` elements ([`collision`]).
    pub collision: CollisionImport,
}

/// How an imported chain relates to the ideal topology.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainClass {
    /// Within the topology tolerances ([`ANGLE_TOLERANCE`], [`DISTANCE_TOLERANCE`]): the robot
    /// is the ideal arm.
    Ideal,
    /// Within [`NEAR_ANGLE`] and [`NEAR_DISTANCE`]: the robot keeps its true chain and a
    /// fitted nominal arm ([`Robot::from_chain`]).
    NearIdeal,
}

/// Read a URDF file and import it ([`import_urdf`]).
pub fn import_urdf_file(
    path: &std::path::Path,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Imported, UrdfImportError> {
    let text = std::fs::read_to_string(path).map_err(|e| UrdfImportError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })?;
    import_urdf_in(&text, base_link, tip_link, path.parent())
}

/// Import the chain `base_link` → `tip_link` (defaults: the root and the single leaf) of a
/// URDF document as a [`Robot`], checking its topology and its FK (module docs).
///
/// The stages: parse; index the link tree; pick the base and tip links; the joint path
/// between them; the chain at zero (axes as lines); the topology checks and the
/// extraction of the model; the self-check.
///
/// ```
/// use redres::{robot::Robot, urdf, urdf_import};
/// let text = urdf::robot_to_urdf(&Robot::paper());
/// let imported = urdf_import::import_urdf(&text, None, None).unwrap();
/// assert!(imported.self_check_position_mm < 1e-9);
/// let g = imported.robot.arm().geometry();
/// assert!((g.d3() - 30.0).abs() < 1e-12);
/// ```
pub fn import_urdf(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<Imported, UrdfImportError> {
    import_urdf_in(text, base_link, tip_link, None)
}

/// [`import_urdf`] of a URDF read from the directory `dir`, where its mesh files are
/// looked up (`None`: meshes are skipped as not found; [`collision`]).
pub fn import_urdf_in(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    dir: Option<&std::path::Path>,
) -> Result<Imported, UrdfImportError> {
    let doc = urdf_rs::read_from_string(text).map_err(|e| UrdfImportError::Parse {
        reason: e.to_string(),
    })?;
    let tree = LinkTree::new(&doc)?;
    let base = tree.base(base_link)?;
    let tip = tree.tip(tip_link)?;
    let path = tree.path(&base, &tip)?;
    let zero = ZeroChain::new(&path)?;
    if zero.lines.len() != 7 {
        return Err(UrdfImportError::JointCount {
            got: zero.lines.len(),
            base,
            tip,
        });
    }
    let deviations = near::deviations(&zero.lines);
    let lim: [Option<crate::arm::JointLimit>; 7] = std::array::from_fn(|i| zero.limits[i]);
    let (robot, class) = match topology::extract(
        &zero.lines,
        &zero.child_frames,
        zero.parent_of_first,
        &zero.tip,
        &zero.limits,
    ) {
        Ok(r) => (r, ChainClass::Ideal),
        Err(e @ UrdfImportError::Topology { .. }) => {
            // Refused: name the pair beyond the bound (the first topology defect found
            // may be a rounding well within it).
            if let Some(w) = near::worst_beyond_bound(&deviations) {
                let beyond = |first: usize, second: usize| {
                    deviations.iter().any(|p| {
                        (p.first, p.second) == (first, second)
                            && !near::within_bound(std::slice::from_ref(p))
                    })
                };
                return Err(match e {
                    UrdfImportError::Topology { first, second, .. } if beyond(first, second) => e,
                    _ => UrdfImportError::NotNearIdeal {
                        first: w.first,
                        second: w.second,
                        relation: w.relation,
                        angle: w.angle,
                        distance: w.distance,
                    },
                });
            }
            let true_chain = zero.chain.to_true_chain()?;
            let robot = Robot::from_chain(true_chain)?.with_limits(lim);
            (robot, ChainClass::NearIdeal)
        }
        Err(e) => return Err(e),
    };
    let (pos, rot) = chain::self_check(&robot, &zero.chain)?;
    let collision = collision::collision_radii(&doc, &base, &path, &robot, dir)?;
    let joint_names: [String; 7] = std::array::from_fn(|i| zero.names[i].clone());
    Ok(Imported {
        robot,
        base_link: base,
        tip_link: tip,
        joint_names,
        self_check_position_mm: pos,
        self_check_rotation_rad: rot,
        class,
        deviations,
        collision,
    })
}

/// What `redres import-urdf FILE [--base-link NAME] [--tip-link NAME]` prints: the robot
/// TOML of the imported chain, headed by a comment naming the file's chain and the
/// self-check.
pub fn import_urdf_toml(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
) -> Result<String, UrdfImportError> {
    import_urdf_toml_in(text, base_link, tip_link, None)
}

/// [`import_urdf_toml`] of a URDF read from the directory `dir` (its meshes, [`collision`]).
/// With `<collision>` geometry the `[robot]` table gets `link_radii`, and the heading says
/// which URDF shapes gave each radius, which links kept the default and which shapes were
/// skipped.
pub fn import_urdf_toml_in(
    text: &str,
    base_link: Option<&str>,
    tip_link: Option<&str>,
    dir: Option<&std::path::Path>,
) -> Result<String, UrdfImportError> {
    let imp = import_urdf_in(text, base_link, tip_link, dir)?;
    let class = match imp.class {
        ChainClass::Ideal => "ideal (within the topology tolerances)",
        ChainClass::NearIdeal => "near-ideal: kept as its true chain with a fitted nominal arm",
    };
    let comment = format!(
        "Imported by redres {} from the URDF chain '{}' -> '{}' (joints {}).\nThe chain is {class}; deviation of each axis pair from its ideal relation:\n{}\nSelf-check on {} joint vectors: FK agrees to {:.1e} mm and {:.1e} rad.",
        env!("CARGO_PKG_VERSION"),
        imp.base_link,
        imp.tip_link,
        imp.joint_names.join(", "),
        deviation_lines(&imp.deviations),
        SELF_CHECK_SAMPLES,
        imp.self_check_position_mm,
        imp.self_check_rotation_rad
    );
    let comment = format!("{comment}\n{}", imp.collision.describe());
    let toml = robot_toml(&imp.robot, &comment);
    let Some(radii) = imp.collision.link_radii() else {
        return Ok(toml);
    };
    // Round-off (a cylinder along its segment gives 2.0000000000000013): written to 1e-6
    // mm where that moves the radius by at most 1e-9 mm.
    let r: Vec<String> = radii
        .to_array()
        .iter()
        .map(|&v| {
            let r6 = (v * 1e6).round() / 1e6;
            format!("{:?}", if (v - r6).abs() <= 1e-9 { r6 } else { v })
        })
        .collect();
    let line = format!(
        "link_radii = [{}]  # mm, O-S, S-A, A-E, E-W, W-TCP: from <collision> (above)\n",
        r.join(", ")
    );
    Ok(match toml.split_once("\n[robot]\n") {
        Some((head, tail)) => format!("{head}\n[robot]\n{line}{tail}"),
        None => match toml.strip_prefix("[robot]\n") {
            Some(tail) => format!("[robot]\n{line}{tail}"),
            None => toml,
        },
    })
}

/// One line per pair: `axes i-k (relation): angle rad, distance mm`.
#[must_use]
pub fn deviation_lines(d: &[PairDeviation]) -> String {
    let lines: Vec<String> = d
        .iter()
        .map(|p| {
            format!(
                "  axes {}-{} ({}): {:.3e} rad, {:.3e} mm",
                p.first, p.second, p.relation, p.angle, p.distance
            )
        })
        .collect();
    lines.join("\n")
}
