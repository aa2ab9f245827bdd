//! See the arm move: the [`Scene`] of a plan (the arm's points, the readouts and a φ–ω map
//! per sample), the offline HTML viewer `redres view DIR` writes, and the input of the GIF
//! of [`crate::plot::animation`].
//!
//! A scene is recomputed from the joint angles alone with the library, so the viewer does
//! not depend on how the plan was made, and the page draws what the scene holds without
//! any kinematics of its own. For each sample, FK gives S, A, E, W and the pose;
//! [`crate::jacobian`] gives ω and σ_min; [`crate::singularity::predict`] on the FK pose
//! gives the nearest predicted singular φ of the branch and the distance to it. The φ–ω
//! heatmap is re-evaluated with [`crate::ik::IkProblem`] on the FK poses at a reduced
//! resolution: at most [`HEATMAP_TIMES`] samples (evenly spaced indices, ends included) ×
//! [`HEATMAP_PHIS`] values of φ over (−π, π] (2° apart).
//!
//! [`Scene::of_robot`] builds it from a [`crate::robot::Robot`] and the user's joints:
//! - A robot whose frames are not the model's (a base or a tool) or that has a true chain
//!   also gets, per sample, the points O, S, A, E, W, TCP in the world
//!   ([`SceneSample::world`]) and the TCP frame ([`SceneSample::tcp_axes`]), and the scene
//!   its base frame ([`Scene::frames`]). The points are the collision skeleton's
//!   ([`crate::collision::Skeleton::of`]: on a true chain the chain's own points,
//!   [`crate::chain::Chain::link_points`]). ω and σ_min are then the true chain's; the φ–ω
//!   map and the singular φ stay the nominal arm's at the true wrist pose.
//! - With a collision check, the scene holds the obstacles, the link radii and
//!   `min_clearance` ([`Scene::collision`]), and each sample the least clearance of each
//!   link over the checked pairs it is in ([`SceneSample::link_clearance`]), on the same
//!   skeleton as the drawn points. Moving obstacles are placed at each sample's time: the
//!   sample holds them there ([`SceneSample::obstacles`]), and its clearances are to them.
//!
//! Neither is written for a robot with the model's frames and no collision check: their
//! scenes (and pages and GIFs) are those of [`Scene::new`] on the model arm, byte for byte.
//!
//! `view.html` is one self-contained file: `assets/viewer.html` with `assets/viewer.css`,
//! `assets/viewer.js` and the scene as JSON inlined; it loads no URL. The same directory
//! gives byte-identical HTML.
//!
//! Behind the `plot` feature (it draws pages, as `plot` draws figures); reading a plan
//! output directory back (`read_plan_dir`, `write_view`, through `plan::read_output`)
//! also needs `config`.
//!
//! ```
//! use redres::{fk, Arm, Branch, Joints, view::Scene};
//! let arm = Arm::paper();
//! let q = [0.1, 0.4, -0.6, 0.9, 0.3, 0.8, 0.2];
//! let phi = redres::ik::recover(&arm, &Joints::try_new(q).unwrap()).unwrap().phi;
//! let scene = Scene::new(&arm, Branch::ALL[0], &[(0.0, phi, q), (1.0, phi, q)]).unwrap();
//! let w = fk::points(&arm, &Joints::try_new(q).unwrap()).wrist;
//! // Points are rounded to 1e-6 mm for the page.
//! assert!((scene.samples[0].points[4][0] - w.x).abs() <= 1e-6);
//! let html = redres::view::html(&scene, "demo").unwrap();
//! assert!(html.contains("<canvas") && !html.contains("src=\"http"));
//! ```

mod build;
#[cfg(feature = "config")]
mod read;

#[cfg(feature = "config")]
pub use read::{read_plan_dir, write_view};

use crate::collision::Shape;
use crate::error::{Error, Result};
use serde::Serialize;

/// Most heatmap columns (samples) of a scene.
pub const HEATMAP_TIMES: usize = 200;
/// Heatmap rows: φ = −π + (k + 1)·2π/[`HEATMAP_PHIS`], k = 0..HEATMAP_PHIS − 1 (2° apart).
pub const HEATMAP_PHIS: usize = 180;

/// One sample of a scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneSample {
    /// Time, s.
    pub t: f64,
    /// φ, rad.
    pub phi: f64,
    /// θ1..θ7, rad.
    pub joints: [f64; 7],
    /// Base O = (0, 0, 0), S, A, E, W in the base frame, mm.
    pub points: [[f64; 3]; 5],
    /// The axes x, y, z of frame {7} at W (unit vectors, base frame).
    pub tool: [[f64; 3]; 3],
    /// ω = √det(JJᵀ), mm³.
    pub omega: f64,
    /// σ_min(J).
    pub sigma_min: f64,
    /// The nearest predicted singular φ of the scene's branch, rad (`None` if there is none).
    pub singular_phi: Option<f64>,
    /// Distance in φ to it, rad (`None` if there is none).
    pub singular_distance: Option<f64>,
    /// O, S, A, E, W, TCP in the world, mm, on a robot with a base, a tool or a true
    /// chain (module docs); without, they are [`Self::points`] and W.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub world: Option<[[f64; 3]; 6]>,
    /// The axes x, y, z of the TCP frame (unit vectors, world), with [`Self::world`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tcp_axes: Option<[[f64; 3]; 3]>,
    /// With a collision check: per link (O-S, S-A, A-E, E-W, W-TCP) the least signed
    /// clearance over the checked pairs it is in, mm (`None` for a link in no pair).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_clearance: Option<[Option<f64>; 5]>,
    /// With moving obstacles: every obstacle placed at this sample's time (world, mm, as
    /// [`SceneCollision::obstacles`]); `None` when every obstacle is static (they are
    /// then [`SceneCollision::obstacles`] at every sample).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<Vec<Shape>>,
}

/// The φ–ω map of a scene at reduced resolution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PhiOmegaMap {
    /// The sample index of each column.
    pub columns: Vec<usize>,
    /// The time of each column, s.
    pub times: Vec<f64>,
    /// The φ of each row, rad, increasing.
    pub phis: Vec<f64>,
    /// ω per cell, column-major (`omega[c * phis.len() + r]`), mm³; `None` where the IK has
    /// no solution.
    pub omega: Vec<Option<f64>>,
    /// Largest ω of the map, mm³ (0 when no cell has a solution).
    pub omega_max: f64,
    /// Predicted singular (t, φ) of the branch at every sample.
    pub singular: Vec<[f64; 2]>,
}

/// Everything the viewer and the GIF show.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// d1..d4, mm.
    pub geometry: [f64; 4],
    /// The branch (GK1, GK2, GK3) of the map and of the singular distances.
    pub branch: [i8; 3],
    /// The samples, in time order.
    pub samples: Vec<SceneSample>,
    /// The φ–ω map.
    pub map: PhiOmegaMap,
    /// The robot's base frame, with [`SceneSample::world`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<SceneFrames>,
    /// The collision check's geometry, when the plan has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision: Option<SceneCollision>,
}

/// The robot's frames of a scene drawn in the world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneFrames {
    /// The base frame: its origin O, then its axes x, y, z (world, mm and unit vectors).
    pub base: [[f64; 3]; 4],
    /// Whether the points are the true chain's (a calibrated robot).
    pub true_chain: bool,
}

/// What the collision check of a scene holds: the shapes drawn and the clearance scale.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneCollision {
    /// The link radii O-S, S-A, A-E, E-W, W-TCP, mm.
    pub link_radii: [f64; 5],
    /// The plan's minimum clearance, mm.
    pub min_clearance: f64,
    /// The obstacles, world frame, mm (as [`crate::collision::Shape`] serialises); moving
    /// ones as given (at the path's start for a velocity; [`SceneSample::obstacles`] has
    /// them at each sample).
    pub obstacles: Vec<Shape>,
    /// The colour scale of the link clearances, mm: `[lo, hi]` with lo = min(0, least
    /// link clearance, min_clearance) and hi = the largest (at least lo + 1); every value
    /// of [`SceneSample::link_clearance`] lies in it.
    pub scale: [f64; 2],
}

const TEMPLATE: &str = include_str!("../../assets/viewer.html");
const CSS: &str = include_str!("../../assets/viewer.css");
const JS: &str = include_str!("../../assets/viewer.js");
/// Where the scene JSON goes in `assets/viewer.html`.
pub const DATA_MARK: &str = "__REDRES_SCENE__";

/// The self-contained viewer of `scene`, titled `title`.
pub fn html(scene: &Scene, title: &str) -> Result<String> {
    let json = serde_json::to_string(scene).map_err(|e| Error::Serialize {
        what: "view scene",
        source: Box::new(e),
    })?;
    // Inside <script>, "</" could end the element: JSON allows "<\\/" for it.
    let json = json.replace("</", "<\\/");
    let esc = title
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    Ok(TEMPLATE
        .replace("__REDRES_TITLE__", &esc)
        .replace("/*__REDRES_CSS__*/", CSS)
        .replace("/*__REDRES_JS__*/", JS)
        .replace(DATA_MARK, &json))
}

#[cfg(feature = "config")]
pub use crate::plan::VIEW_HTML;
