//! The figures of a planning run: the φ–ω heatmap (paper Fig. 14), ω(t) (Fig. 15), joint
//! angles (Fig. 11), joint velocities (Fig. 16) and planned vs actual end-effector path
//! (Fig. 10), each as PNG and SVG. A velocity-method run has no candidate grid: no heatmap
//! and no per-sample maximum of ω.
//!
//! The figures take what they draw — the resolution, the planned samples, the knot times
//! (and the robot, for the FK of the joints) — and return bytes; writing them is the caller's
//! (`plan::write_outputs` puts them in place with the run's results).
//!
//! Each figure's data is computed once and drawn twice (PNG, SVG); the figures and their
//! two formats are drawn in parallel (rayon), each independently, so the bytes do not
//! depend on the thread count. Waypoint markers are thinned to at most
//! [`MAX_WAYPOINT_MARKERS`].

use super::heatmap::{self, CellKind, HeatMap};
use super::{
    encode_png_with, ensure_font, render_rgb, render_svg, ChartGrid, LineChart, PngFilter, Series,
    VMarker,
};
use crate::error::Result;
use crate::joints::Joints;
use crate::resolver::{Cell, Method, Resolution};
use crate::robot::Robot;
use crate::trajectory::Sample;
use rayon::prelude::*;

/// A rendered file: (name, bytes).
pub type File = (String, Vec<u8>);

/// Most waypoint markers drawn on a time axis (more waypoints, e.g. a CSV path, are
/// thinned: see [`knot_markers`]).
pub const MAX_WAYPOINT_MARKERS: usize = 12;

/// The heatmap of a run's candidate grid with the chosen path; `None` without a grid
/// (velocity method). `samples` are the planned samples (their times label the rows).
#[must_use]
pub fn heatmap(res: &Resolution, samples: &[Sample], title: &str) -> Option<HeatMap> {
    let g = res.grid()?;
    let times: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let kinds = g
        .cells()
        .iter()
        .map(|c| match c {
            Cell::Admissible => CellKind::Value,
            Cell::Infeasible => CellKind::Infeasible,
            Cell::JointLimit => CellKind::JointLimit,
            Cell::NearSingular | Cell::LowManipulability => CellKind::Excluded,
            Cell::Collision => CellKind::Collision,
        })
        .collect();
    let mut singular = Vec::new();
    for (i, set) in g.singular().iter().enumerate() {
        for s in set.for_branch(g.branch()) {
            singular.push((times[i], s.phi));
        }
    }
    let argmax = g
        .argmax()
        .iter()
        .enumerate()
        .filter_map(|(i, k)| k.map(|k| (times[i], g.phis()[k])))
        .collect();
    Some(HeatMap {
        title: title.to_string(),
        times,
        phis: g.phis().to_vec(),
        values: g.omega().to_vec(),
        kinds,
        singular,
        chosen: res.samples.iter().map(|s| (s.t, s.phi)).collect(),
        argmax,
        size: (1400, 900),
    })
}

/// Vertical markers at the knot times, labelled W0, W1, …: all of them up to
/// [`MAX_WAYPOINT_MARKERS`], else that many evenly spaced by index (the first and the last
/// included, each labelled with its own index) and the legend says how many are shown.
#[must_use]
pub fn knot_markers(knots: &[f64]) -> Vec<VMarker> {
    let n = knots.len();
    if n <= MAX_WAYPOINT_MARKERS {
        return knots
            .iter()
            .enumerate()
            .map(|(i, &t)| VMarker::new(t, "waypoint").with_note(format!("W{i}")))
            .collect();
    }
    let k = MAX_WAYPOINT_MARKERS;
    let label = format!("waypoint ({k} of {n} shown)");
    (0..k)
        .map(|j| (j * (n - 1) + (k - 1) / 2) / (k - 1))
        .map(|i| VMarker::new(knots[i], label.as_str()).with_note(format!("W{i}")))
        .collect()
}

fn with_markers(mut c: LineChart, markers: &[VMarker]) -> LineChart {
    for k in markers {
        c = c.with_marker(k.clone());
    }
    c
}

/// ω(t), with the per-sample admissible maximum of the grid (position method).
#[must_use]
pub fn omega_chart(name: &str, res: &Resolution, knots: &[f64]) -> LineChart {
    let label = match res.method() {
        Method::Position => "ω on the chosen φ(t)",
        Method::Velocity => "ω along the velocity-method path",
        Method::Online => "ω along the online-method path",
        Method::CoarseToFine => "ω on the coarse-to-fine φ(t)",
    };
    let mut omega = LineChart::new(
        format!("{name}: manipulability along the path"),
        "t (s)",
        "ω (mm³)",
    )
    .with_series(Series::line(
        label,
        res.samples
            .iter()
            .map(|s| (s.t, s.manipulability))
            .collect(),
    ));
    if let Some(g) = res.grid() {
        let best: Vec<(f64, f64)> = g
            .argmax()
            .iter()
            .zip(&res.samples)
            .enumerate()
            .map(|(i, (k, s))| (s.t, k.map_or(f64::NAN, |k| g.omega()[g.idx(i, k)])))
            .collect();
        omega = omega.with_series(Series::line("largest admissible ω per sample", best));
    }
    with_markers(omega, &knot_markers(knots))
}

/// Joint angles and joint velocities (central differences), as two charts. The angles are
/// drawn as resolved — for a robot run ([`crate::resolver::resolve`]) the continuous user
/// joints of `trajectory.csv`, number for number.
#[must_use]
pub fn joint_charts(name: &str, res: &Resolution, knots: &[f64]) -> (LineChart, LineChart) {
    let t: Vec<f64> = res.samples.iter().map(|s| s.t).collect();
    let mut angles = LineChart::new(format!("{name}: joint angles"), "t (s)", "θ (rad)");
    let mut vel = LineChart::new(
        format!("{name}: joint velocities"),
        "t (s)",
        "dθ/dt (rad/s)",
    );
    for j in 0..7 {
        let q: Vec<f64> = res.samples.iter().map(|s| s.joints[j]).collect();
        angles = angles.with_series(Series::line(
            format!("θ{}", j + 1),
            t.iter().copied().zip(q.iter().copied()).collect(),
        ));
        let v: Vec<(f64, f64)> = (0..q.len())
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(q.len() - 1));
                (t[i], (q[b] - q[a]) / (t[b] - t[a]))
            })
            .collect();
        vel = vel.with_series(Series::line(format!("θ{}", j + 1), v));
    }
    let markers = knot_markers(knots);
    (with_markers(angles, &markers), with_markers(vel, &markers))
}

/// Planned vs actual (the robot's FK of the resolved joints: the TCP in the world) x, y, z
/// over time, one panel each.
#[must_use]
pub fn path_chart(
    name: &str,
    robot: &Robot,
    samples: &[Sample],
    res: &Resolution,
    knots: &[f64],
) -> ChartGrid {
    let markers = knot_markers(knots);
    let mut panels = Vec::new();
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        let planned: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, s.xyz_rpy[c])).collect();
        let actual: Vec<(f64, f64)> = res
            .samples
            .iter()
            .filter_map(|s| {
                Joints::try_new(s.joints)
                    .ok()
                    .map(|q| (s.t, robot.fk(&q).tcp.position()[c]))
            })
            .collect();
        let step = (actual.len() / 40).max(1);
        // At least 2 mm of y range, so a constant coordinate is not zoomed to round-off.
        let (lo, hi) = planned
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        let (mid, half) = (0.5 * (lo + hi), (0.5 * (hi - lo)).max(1.0) * 1.1);
        panels.push(with_markers(
            LineChart::new("", "t (s)", format!("{axis} (mm)"))
                .with_series(Series::line("planned", planned))
                .with_series(Series::points(
                    "actual (FK of the joints)",
                    actual.into_iter().step_by(step).collect(),
                ))
                .with_y_range(mid - half, mid + half),
            &markers,
        ));
    }
    // The TCP is the wrist centre W unless the robot has a tool.
    let point = if robot.tool() == Robot::paper().tool() {
        "wrist-centre"
    } else {
        "TCP"
    };
    ChartGrid::new(
        format!(
            "{name}: planned vs actual {point} path (max error {:.1e} mm)",
            res.verification.max_pos_err
        ),
        panels,
        3,
        1,
    )
    .with_size(1200, 1400)
}

/// One figure of a run, for drawing in parallel.
enum Job<'a> {
    Heat(heatmap::Drawing<'a>),
    Line(LineChart),
    Grid(ChartGrid),
}

/// Render `job` as PNG (`svg = false`) or SVG.
fn render(job: &Job<'_>, svg: bool) -> Result<Vec<u8>> {
    fn one<F: super::Figure>(f: &F, svg: bool, filter: PngFilter) -> Result<Vec<u8>> {
        if svg {
            Ok(render_svg(f)?.into_bytes())
        } else {
            let (rgb, w, h) = render_rgb(f)?;
            encode_png_with(&rgb, w, h, filter)
        }
    }
    match job {
        Job::Heat(f) => one(f, svg, PngFilter::Paeth),
        Job::Line(f) => one(f, svg, PngFilter::Adaptive),
        Job::Grid(f) => one(f, svg, PngFilter::Adaptive),
    }
}

/// Render all figures of a run in memory: `{name}_heatmap`, `_omega`, `_joints`,
/// `_velocities` and `_path`, each `.png` and `.svg`, as (file name, bytes), in that order.
/// `samples` are the planned samples, `knots` the waypoint times (drawn as markers, thinned
/// by [`knot_markers`]). The ten renderings run in parallel; the bytes do not depend on the
/// thread count.
pub fn figure_files(
    name: &str,
    robot: &Robot,
    samples: &[Sample],
    res: &Resolution,
    knots: &[f64],
) -> Result<Vec<File>> {
    ensure_font()?;
    let b = res.branch;
    let title = format!("{name}: manipulability ω over t and φ, branch {b}");
    let hm = heatmap(res, samples, &title);
    let mut jobs: Vec<(String, Job<'_>)> = Vec::new();
    if let Some(hm) = &hm {
        jobs.push((
            format!("{name}_heatmap"),
            Job::Heat(heatmap::Drawing::new(hm)),
        ));
    }
    jobs.push((
        format!("{name}_omega"),
        Job::Line(omega_chart(name, res, knots)),
    ));
    let (angles, vel) = joint_charts(name, res, knots);
    jobs.push((format!("{name}_joints"), Job::Line(angles)));
    jobs.push((format!("{name}_velocities"), Job::Line(vel)));
    let path = path_chart(name, robot, samples, res, knots);
    jobs.push((format!("{name}_path"), Job::Grid(path)));
    let tasks: Vec<(usize, bool)> = (0..jobs.len())
        .flat_map(|i| [(i, false), (i, true)])
        .collect();
    tasks
        .par_iter()
        .map(|&(i, svg)| {
            let (stem, job) = &jobs[i];
            let ext = if svg { "svg" } else { "png" };
            Ok((format!("{stem}.{ext}"), render(job, svg)?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{knot_markers, MAX_WAYPOINT_MARKERS};

    #[test]
    fn waypoint_markers_are_thinned_to_twelve_evenly_by_index() {
        let few: Vec<f64> = (0..4).map(|i| 10.0 * f64::from(i)).collect();
        let m = knot_markers(&few);
        assert_eq!(m.len(), 4);
        assert!(m.iter().all(|k| k.label == "waypoint"));
        assert_eq!(m[3].note.as_deref(), Some("W3"));

        let many: Vec<f64> = (0..2000).map(|i| 0.01 * f64::from(i)).collect();
        let m = knot_markers(&many);
        assert_eq!(m.len(), MAX_WAYPOINT_MARKERS);
        assert!(m.iter().all(|k| k.label == "waypoint (12 of 2000 shown)"));
        let idx: Vec<usize> = m
            .iter()
            .map(|k| k.note.as_deref().unwrap()[1..].parse().unwrap())
            .collect();
        assert_eq!((idx[0], idx[11]), (0, 1999));
        for (k, i) in m.iter().zip(&idx) {
            assert_eq!(k.x, many[*i]);
        }
        // Evenly spaced: gaps of 181 or 182 rows.
        assert!(
            idx.windows(2).all(|w| (181..=182).contains(&(w[1] - w[0]))),
            "{idx:?}"
        );
        // 13 knots: also thinned, still first and last.
        let m = knot_markers(&many[..13]);
        assert_eq!(m.len(), 12);
        assert_eq!(m[11].note.as_deref(), Some("W12"));
    }
}
