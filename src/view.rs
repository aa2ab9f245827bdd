//! See the arm move: the [`Scene`] of a plan (the arm's points, the readouts and a φ–ω map
//! per sample), the offline HTML viewer `redres view DIR` writes, and the input of the GIF
//! of [`crate::plot::animation`].
//!
//! A scene is recomputed from the joint angles alone with the library, so the viewer does
//! not depend on how the plan was made: for each sample, FK gives S, A, E, W and the pose;
//! [`crate::jacobian`] gives ω and σ_min; [`crate::singularity::predict`] on the FK pose
//! gives the nearest predicted singular φ of the branch and the distance to it. The φ–ω
//! heatmap is re-evaluated with [`crate::ik::IkProblem`] on the FK poses at a reduced
//! resolution: at most [`HEATMAP_TIMES`] samples (evenly spaced indices, ends included) ×
//! [`HEATMAP_PHIS`] values of φ over (−π, π] (2° apart).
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

use crate::arm::Arm;
use crate::error::{Error, KinematicsError, Result};
use crate::fk;
use crate::ik::{Branch, IkProblem};
use crate::jacobian;
use crate::joints::Joints;
use crate::singularity;
use crate::trajectory::TrajectoryError;
use serde::Serialize;
use std::f64::consts::PI;
#[cfg(feature = "config")]
use std::path::{Path, PathBuf};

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
}

fn v3(v: &nalgebra::Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Round to 6 decimals (the viewer's JSON stays short; 1e-6 mm is far below a pixel).
fn r6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

impl Scene {
    /// The scene of the samples (t s, φ rad, θ1..θ7 rad) of one branch on `arm`. Fails on
    /// fewer than 2 samples, non-finite numbers, times that do not increase, or a sample
    /// with W on the joint-1 axis.
    pub fn new(arm: &Arm, branch: Branch, samples: &[(f64, f64, [f64; 7])]) -> Result<Scene> {
        if samples.len() < 2 {
            return Err(TrajectoryError::TooFewSamples { got: samples.len() }.into());
        }
        let mut out = Vec::with_capacity(samples.len());
        let mut poses = Vec::with_capacity(samples.len());
        for (i, &(t, phi, q)) in samples.iter().enumerate() {
            for (what, v) in [("Scene sample t", t), ("Scene sample phi", phi)] {
                if !v.is_finite() {
                    return Err(KinematicsError::NonFinite {
                        what,
                        index: i,
                        value: v,
                    }
                    .into());
                }
            }
            if i > 0 && !(t > samples[i - 1].0) {
                return Err(TrajectoryError::NotIncreasing {
                    what: "Scene sample t",
                    index: i,
                    value: t,
                    previous: samples[i - 1].0,
                }
                .into());
            }
            let at = |e: KinematicsError| Error::AtSample {
                index: i,
                t,
                source: Box::new(e.into()),
            };
            let joints = Joints::try_new(q).map_err(at)?;
            let p = fk::points(arm, &joints);
            let pose = fk::fk(arm, &joints);
            let j = jacobian::jacobian(arm, &joints);
            let set = singularity::predict(arm, &pose).map_err(at)?;
            let near = set.nearest(phi, branch);
            let r = pose.rotation();
            out.push(SceneSample {
                t,
                phi,
                joints: q,
                points: [
                    [0.0; 3],
                    v3(&p.shoulder).map(r6),
                    v3(&p.a).map(r6),
                    v3(&p.elbow).map(r6),
                    v3(&p.wrist).map(r6),
                ],
                tool: [0, 1, 2].map(|c| [r[(0, c)], r[(1, c)], r[(2, c)]].map(r6)),
                omega: jacobian::manipulability_of(&j),
                sigma_min: jacobian::sigma_min_of(&j),
                singular_phi: near.map(|(s, _)| s.phi),
                singular_distance: near.map(|(_, d)| d),
            });
            poses.push((pose, set));
        }
        let n = samples.len();
        let cols = n.min(HEATMAP_TIMES);
        let columns: Vec<usize> = (0..cols)
            .map(|c| ((c * (n - 1)) as f64 / (cols - 1) as f64).round() as usize)
            .collect();
        let phis: Vec<f64> = (0..HEATMAP_PHIS)
            .map(|k| -PI + (k + 1) as f64 * 2.0 * PI / HEATMAP_PHIS as f64)
            .collect();
        let mut omega = Vec::with_capacity(cols * HEATMAP_PHIS);
        let mut singular = Vec::new();
        let mut omega_max = 0.0f64;
        for &i in &columns {
            let (pose, _) = &poses[i];
            let prob = IkProblem::new(arm, pose).map_err(|e| Error::AtSample {
                index: i,
                t: samples[i].0,
                source: Box::new(e.into()),
            })?;
            for &phi in &phis {
                let w = prob
                    .solve_with_manipulability(phi, branch)
                    .ok()
                    .map(|(_, w)| w)
                    .filter(|w| w.is_finite());
                if let Some(w) = w {
                    omega_max = omega_max.max(w);
                }
                omega.push(w.map(|w| (w * 1e3).round() / 1e3));
            }
        }
        for (i, (_, set)) in poses.iter().enumerate() {
            for s in set.for_branch(branch) {
                singular.push([samples[i].0, r6(s.phi)]);
            }
        }
        Ok(Scene {
            geometry: arm.geometry().as_array(),
            branch: branch.to_ints(),
            samples: out,
            map: PhiOmegaMap {
                times: columns.iter().map(|&i| samples[i].0).collect(),
                columns,
                phis,
                omega,
                omega_max,
                singular,
            },
        })
    }
}

const TEMPLATE: &str = include_str!("../assets/viewer.html");
const CSS: &str = include_str!("../assets/viewer.css");
const JS: &str = include_str!("../assets/viewer.js");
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

/// The scene of a plan output directory read back with [`crate::plan::read_output`];
/// an error of a sample names the line of `trajectory.csv` it came from.
#[cfg(feature = "config")]
pub fn read_plan_dir(dir: &Path) -> Result<Scene> {
    let out = crate::plan::read_output(dir)?;
    let samples: Vec<(f64, f64, [f64; 7])> =
        out.rows.iter().map(|r| (r.t, r.phi, r.joints)).collect();
    Scene::new(&Arm::new(out.geometry), out.branch, &samples).map_err(|e| {
        let line = match &e {
            Error::AtSample { index, .. }
            | Error::Trajectory(TrajectoryError::NotIncreasing { index, .. })
            | Error::Kinematics(KinematicsError::NonFinite { index, .. }) => {
                out.rows.get(*index).map(|r| r.line)
            }
            _ => None,
        };
        Error::InFile {
            path: out.trajectory_path.clone(),
            line,
            source: Box::new(e),
        }
    })
}

/// `redres view DIR`: read the plan in `dir` and write `dir/view.html` (through
/// [`crate::output::write_set`]); returns its path.
#[cfg(feature = "config")]
pub fn write_view(dir: &Path) -> Result<PathBuf> {
    let scene = read_plan_dir(dir)?;
    let title = dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let page = html(&scene, &title)?;
    let out = crate::output::write_set(dir, &[(VIEW_HTML.to_string(), page.into_bytes())], &[])?;
    Ok(out
        .into_iter()
        .next()
        .unwrap_or_else(|| dir.join(VIEW_HTML)))
}

#[cfg(feature = "config")]
pub use crate::plan::VIEW_HTML;
