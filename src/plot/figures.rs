//! The figures of a planning run: the φ–ω heatmap (paper Fig. 14), ω(t) (Fig. 15), joint
//! angles (Fig. 11), joint velocities (Fig. 16) and planned vs actual end-effector path
//! (Fig. 10), each as PNG and SVG. A velocity-method run has no candidate grid: no heatmap
//! and no per-sample maximum of ω.

use super::heatmap::{CellKind, HeatMap};
use super::{encode_png, render_rgb, render_svg, ChartGrid, LineChart, Series, VMarker};
use crate::config::Plan;
use crate::error::Result;
use crate::fk::fk;
use crate::joints::{wrap_to_pi, Joints};
use crate::plan::PlanResult;
use crate::resolver::{Cell, Method};
use std::path::{Path, PathBuf};

/// Render `png` as `{stem}.png` and `svg` as `{stem}.svg` into `out` (name, bytes).
fn save_both<F: super::Figure>(
    png: &F,
    svg: &F,
    stem: &str,
    out: &mut Vec<(String, Vec<u8>)>,
) -> Result<()> {
    let (rgb, w, h) = render_rgb(png)?;
    out.push((format!("{stem}.png"), encode_png(&rgb, w, h)?));
    out.push((format!("{stem}.svg"), render_svg(svg)?.into_bytes()));
    Ok(())
}

/// The heatmap of a run's candidate grid with the chosen path; `None` without a grid
/// (velocity method).
#[must_use]
pub fn heatmap(run: &PlanResult, title: &str) -> Option<HeatMap> {
    let res = &run.resolution;
    let g = res.grid.as_ref()?;
    let times: Vec<f64> = run.samples.iter().map(|s| s.t).collect();
    let kinds = g
        .cells
        .iter()
        .map(|c| match c {
            Cell::Admissible => CellKind::Value,
            Cell::Infeasible => CellKind::Infeasible,
            _ => CellKind::Excluded,
        })
        .collect();
    let mut singular = Vec::new();
    for (i, set) in g.singular.iter().enumerate() {
        for s in set.for_branch(g.branch) {
            singular.push((times[i], s.phi));
        }
    }
    let argmax = g
        .argmax()
        .iter()
        .enumerate()
        .filter_map(|(i, k)| k.map(|k| (times[i], g.phis[k])))
        .collect();
    Some(HeatMap {
        title: title.to_string(),
        times: times.clone(),
        phis: g.phis.clone(),
        values: g.omega.clone(),
        kinds,
        singular,
        chosen: res.samples.iter().map(|s| (s.t, s.phi)).collect(),
        argmax,
        max_blocks: (1000, 720),
        size: (1400, 900),
    })
}

/// Unwrap a sequence of angles (continuous across ±π).
fn unwrap(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for x in v {
        let y = match out.last() {
            Some(&p) => p + wrap_to_pi(x - p),
            None => x,
        };
        out.push(y);
    }
    out
}

/// Write all figures of a run into `dir`, named `{name}_heatmap.png` etc., atomically as a
/// set (see [`crate::plan::write_files`]).
pub fn plan_figures(dir: &Path, name: &str, plan: &Plan, run: &PlanResult) -> Result<Vec<PathBuf>> {
    crate::plan::write_files(dir, &figure_files(name, plan, run)?)
}

/// Render all figures of a run in memory: (file name, bytes) pairs.
pub fn figure_files(name: &str, plan: &Plan, run: &PlanResult) -> Result<Vec<(String, Vec<u8>)>> {
    let res = &run.resolution;
    let mut out = Vec::new();
    let b = res.branch;
    if let Some(hm) = heatmap(
        run,
        &format!("{name}: manipulability ω over t and φ, branch {b}"),
    ) {
        let hm_svg = HeatMap {
            max_blocks: (160, 120),
            ..hm.clone()
        };
        save_both(&hm, &hm_svg, &format!("{name}_heatmap"), &mut out)?;
    }

    let t: Vec<f64> = res.samples.iter().map(|s| s.t).collect();
    let knots: Vec<VMarker> = plan
        .trajectory
        .waypoints()
        .iter()
        .enumerate()
        .map(|(i, w)| VMarker::new(w.t, "waypoint").with_note(format!("W{i}")))
        .collect();
    let with_knots = |mut c: LineChart| {
        for k in &knots {
            c = c.with_marker(k.clone());
        }
        c
    };

    // ω(t) with the per-sample maximum (position method).
    let mut omega = LineChart::new(
        format!("{name}: manipulability along the path"),
        "t (s)",
        "ω (mm³)",
    )
    .with_series(Series::line(
        match res.method {
            Method::Position => "ω on the chosen φ(t)",
            Method::Velocity => "ω along the velocity-method path",
        },
        res.samples
            .iter()
            .map(|s| (s.t, s.manipulability))
            .collect(),
    ));
    if let Some(g) = &res.grid {
        let best: Vec<(f64, f64)> = g
            .argmax()
            .iter()
            .enumerate()
            .map(|(i, k)| (t[i], k.map_or(f64::NAN, |k| g.omega[g.idx(i, k)])))
            .collect();
        omega = omega.with_series(Series::line("largest admissible ω per sample", best));
    }
    let omega = with_knots(omega);
    save_both(&omega, &omega, &format!("{name}_omega"), &mut out)?;

    // Joint angles (unwrapped) and velocities.
    let mut angles = LineChart::new(format!("{name}: joint angles"), "t (s)", "θ (rad)");
    let mut vel = LineChart::new(
        format!("{name}: joint velocities"),
        "t (s)",
        "dθ/dt (rad/s)",
    );
    for j in 0..7 {
        let q = unwrap(res.samples.iter().map(|s| s.joints[j]));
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
    let angles = with_knots(angles);
    let vel = with_knots(vel);
    save_both(&angles, &angles, &format!("{name}_joints"), &mut out)?;
    save_both(&vel, &vel, &format!("{name}_velocities"), &mut out)?;

    // Planned vs actual position (FK of the joints).
    let mut panels = Vec::new();
    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
        let planned: Vec<(f64, f64)> = run.samples.iter().map(|s| (s.t, s.xyz_rpy[c])).collect();
        let actual: Vec<(f64, f64)> = res
            .samples
            .iter()
            .filter_map(|s| {
                Joints::try_new(s.joints)
                    .ok()
                    .map(|q| (s.t, fk(&plan.arm, &q).position()[c]))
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
        panels.push(with_knots(
            LineChart::new("", "t (s)", format!("{axis} (mm)"))
                .with_series(Series::line("planned", planned))
                .with_series(Series::points(
                    "actual (FK of the joints)",
                    actual.into_iter().step_by(step).collect(),
                ))
                .with_y_range(mid - half, mid + half),
        ));
    }
    let path = ChartGrid::new(
        format!(
            "{name}: planned vs actual wrist-centre path (max error {:.1e} mm)",
            res.verification.max_pos_err
        ),
        panels,
        3,
        1,
    )
    .with_size(1200, 1400);
    save_both(&path, &path, &format!("{name}_path"), &mut out)?;
    Ok(out)
}
