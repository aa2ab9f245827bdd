//! Case 2 of the paper (§5.2, Figures 12 and 13): the singular index λ = 1/(ω + 1) against
//! the redundancy angle φ for the Type I pose X_e1 and the Type II pose X_e2, with the
//! singular φ predicted from the pose alone marked.
//!
//! Run with `cargo run --release --example case2`; writes `plots/case2_type1.{png,svg}` and
//! `plots/case2_type2.{png,svg}` and prints predicted against numeric peak positions.

use redres::ik::IkProblem;
use redres::plot::{self, ChartGrid, LineChart, Series, VMarker};
use redres::singularity::{
    numeric_singular_phis, paper_type1_pose, paper_type2_pose, phi_grid, predict, sample,
    Criterion, SingularSet, SweepOptions,
};
use redres::{Arm, Branch, Pose, Sign};
use std::path::PathBuf;

/// Representative branch of each elbow side (GK3 and the (GK1, GK2) → (−GK1, −GK2) pair
/// give the same λ curve).
const SIDES: [(Sign, Branch); 2] = [
    (Sign::Pos, Branch::new(Sign::Pos, Sign::Pos, Sign::Pos)),
    (Sign::Neg, Branch::new(Sign::Pos, Sign::Neg, Sign::Pos)),
];

fn side_label(side: Sign) -> String {
    let s = if side == Sign::Pos { "+" } else { "−" };
    let (a, b) = if side == Sign::Pos {
        ("(+,+,±)", "(−,−,±)")
    } else {
        ("(+,−,±)", "(−,+,±)")
    };
    format!("λ, E side GK1·GK2 = {s}1: branches {a} {b}")
}

/// λ(φ) for one branch: a grid of 1e-3 rad over the feasible set, densified near each
/// `focus` φ (offsets 1e-9 … 1e-2 rad, log-spaced, on both sides; and 1e-5 rad steps
/// within ±5e-3) so that narrow peaks reach their true height. φ exactly at a focus is not
/// sampled: there the IK snaps the aligned wrist to θ7 = 0, which is not the limit of the
/// self-motion. Separate feasible intervals are separated by a NaN (a break in the line).
fn lambda_curve(arm: &Arm, pose: &Pose, branch: Branch, focus: &[f64]) -> Vec<(f64, f64)> {
    use std::f64::consts::PI;
    let Ok(problem) = IkProblem::new(arm, pose) else {
        return Vec::new();
    };
    let Ok(grid) = phi_grid(&problem.feasible(), 1e-3) else {
        return Vec::new();
    };
    let mut phis = grid.points();
    for &f in focus {
        for i in 0..=700 {
            let off = 1e-9 * 10f64.powf(i as f64 / 100.0);
            phis.push(f - off);
            phis.push(f + off);
        }
        for i in -500..=500 {
            if i != 0 {
                phis.push(f + i as f64 * 1e-5);
            }
        }
    }
    phis.retain(|&p| problem.feasible().contains(p) && p > -PI && p <= PI);
    phis.sort_by(f64::total_cmp);
    phis.dedup();
    let mut out = Vec::with_capacity(phis.len() + 2);
    let mut prev: Option<f64> = None;
    for p in phis {
        if let Some(q) = prev {
            if p - q > 0.01 {
                out.push((f64::NAN, f64::NAN));
            }
        }
        prev = Some(p);
        if let Ok(s) = sample(&problem, arm, p, branch) {
            out.push((p, s.singular_index));
        }
    }
    out
}

fn numeric_peaks(arm: &Arm, pose: &Pose, branch: Branch) -> Vec<(f64, f64)> {
    let opts = SweepOptions {
        step: 1e-3,
        criterion: Criterion::SingularIndex { min: 0.5 },
        refine_tol: 1e-10,
    };
    numeric_singular_phis(arm, pose, branch, &opts)
        .map(|v| v.iter().map(|s| (s.phi, s.singular_index)).collect())
        .unwrap_or_default()
}

fn report(name: &str, arm: &Arm, pose: &Pose, set: &SingularSet) {
    println!("== {name} ==");
    println!(
        "|SW| = {:.6} mm, a·k = {:.3e}, pose conditions {:?}",
        set.sw_len,
        set.off_plane.unwrap_or(f64::NAN),
        set.pose_conditions
            .iter()
            .map(|k| k.number())
            .collect::<Vec<_>>()
    );
    println!(
        "predicted: {}",
        serde_json::to_string(set).unwrap_or_default()
    );
    for s in &set.singular_phis {
        println!(
            "  φ = {:+.6} rad  condition {} (type {})  gap {:.2e} mm  half-width {:.1e}  branches {}",
            s.phi,
            s.condition.number(),
            s.singularity_type(),
            s.gap,
            s.half_width,
            s.branches.iter().map(|b| b.to_string()).collect::<Vec<_>>().join(" ")
        );
    }
    println!(
        "  branch      numeric λ peaks (φ, λ)                       | nearest predicted, |Δφ|"
    );
    for b in Branch::ALL {
        let peaks = numeric_peaks(arm, pose, b);
        let text: Vec<String> = peaks
            .iter()
            .map(|(p, l)| format!("({p:+.6}, {l:.4})"))
            .collect();
        let errs: Vec<String> = peaks
            .iter()
            .map(|(p, _)| match set.nearest(*p, b) {
                Some((s, _)) => format!(
                    "{:+.6} ({:.1e})",
                    s.phi,
                    redres::wrap_to_pi(p - s.phi).abs()
                ),
                None => "none".into(),
            })
            .collect();
        println!("  {b}  {:<52} | {}", text.join(" "), errs.join(", "));
    }
}

/// The points of `curve` inside [lo, hi], φ taken modulo 2π into that window, sorted, with
/// breaks where consecutive φ are more than 0.01 rad apart.
fn window(curve: &[(f64, f64)], lo: f64, hi: f64) -> Vec<(f64, f64)> {
    use std::f64::consts::TAU;
    let mut pts: Vec<(f64, f64)> = curve
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|&(x, y)| {
            let mut x = x;
            while x < lo - 1.0 {
                x += TAU;
            }
            while x > hi + 1.0 {
                x -= TAU;
            }
            (x, y)
        })
        // One grid step beyond each edge, so lines reach the frame (the chart clips).
        .filter(|&(x, _)| x >= lo - 2e-3 && x <= hi + 2e-3)
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::with_capacity(pts.len());
    for p in pts {
        if let Some(&(q, _)) = out.last() {
            if p.0 - q > 0.01 {
                out.push((f64::NAN, f64::NAN));
            }
        }
        out.push(p);
    }
    out
}

fn figure(
    arm: &Arm,
    pose: &Pose,
    set: &SingularSet,
    title: &str,
    zooms: &[(f64, f64)],
) -> ChartGrid {
    use std::f64::consts::PI;
    let y_label = "singular index λ = 1/(ω+1)";
    let mut full = LineChart::new(title, "redundancy angle φ (rad)", y_label)
        .with_y_range(-0.02, 1.5)
        .with_x_range(-PI, PI)
        .with_legend(Some(plot::Legend::Below));
    let mut zoomed: Vec<LineChart> = zooms
        .iter()
        .map(|&(lo, hi)| {
            LineChart::new(
                format!("zoom: φ ∈ [{lo:.3}, {hi:.3}] rad"),
                "redundancy angle φ (rad)",
                y_label,
            )
            .with_x_range(lo, hi)
            .with_y_range(-0.02, 1.1)
            .with_legend(None)
        })
        .collect();
    for (i, (side, b)) in SIDES.iter().enumerate() {
        let color = plot::palette(i);
        // The first curve wider, so that it shows where the two coincide.
        let width = if i == 0 { 5 } else { 2 };
        let focus: Vec<f64> = set.for_branch(*b).map(|s| s.phi).collect();
        let curve = lambda_curve(arm, pose, *b, &focus);
        for (z, &(lo, hi)) in zoomed.iter_mut().zip(zooms) {
            z.series.push(
                Series::line("", window(&curve, lo, hi))
                    .with_color(color)
                    .with_width(width),
            );
        }
        full = full.with_series(
            Series::line(side_label(*side), curve)
                .with_color(color)
                .with_width(width),
        );
    }
    for s in &set.singular_phis {
        let (color, who) = if s.branches.len() == 8 {
            (plot::palette(7), "all 8 branches".to_string())
        } else {
            let side = s
                .branches
                .iter()
                .next()
                .map_or(Sign::Pos, |b| b.elbow_side());
            let i = usize::from(side == Sign::Neg);
            let sign = if side == Sign::Pos { "+" } else { "−" };
            (plot::palette(i), format!("E side GK1·GK2 = {sign}1"))
        };
        let m = VMarker::new(s.phi, format!("predicted singular φ, {who}"))
            .with_color(color)
            .with_y_span(-0.02, 1.0)
            .with_note(format!("{:+.4} (cond. {})", s.phi, s.condition.number()));
        full = full.with_marker(m.clone());
        for z in zoomed.iter_mut() {
            z.markers.push(m.clone());
        }
    }
    let n = zoomed.len();
    let mut charts = vec![full];
    charts.extend(zoomed);
    if n == 0 {
        ChartGrid::new("", charts, 1, 1).with_size(1200, 800)
    } else {
        ChartGrid::new("", charts, 2, 1)
            .with_layout(vec![1, n])
            .with_size(1200, 1500)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arm = Arm::paper();
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("plots");

    let p1 = paper_type1_pose();
    let set1 = predict(&arm, &p1)?;
    report(
        "Type I: X_e1 = (30, 10, 10), a = -(0.8250, 0.2750, 0.4937)/|.|",
        &arm,
        &p1,
        &set1,
    );
    let zoom_at = set1
        .singular_phis
        .iter()
        .find(|s| s.condition.number() == 1)
        .map(|s| (s.phi - 0.004, s.phi + 0.004))
        .into_iter()
        .collect::<Vec<_>>();
    let fig1 = figure(
        &arm,
        &p1,
        &set1,
        "Case 2, Type I (Fig. 12): X_e1, W = (30, 10, 10) mm, a in plane P",
        &zoom_at,
    );
    let files1 = plot::save(&fig1, &out.join("case2_type1"))?;

    let p2 = paper_type2_pose();
    let set2 = predict(&arm, &p2)?;
    report(
        "Type II: X_e2 = [30, 0, 10, 0.2, 0.3, 0.5]",
        &arm,
        &p2,
        &set2,
    );
    let fig2 = figure(
        &arm,
        &p2,
        &set2,
        "Case 2, Type II (Fig. 13): X_e2, |SW| = 30 mm = d2 + d3 − d4 = d3 + d4 − d2",
        &[
            (-0.02, 0.02),
            (std::f64::consts::PI - 0.02, std::f64::consts::PI + 0.02),
        ],
    );
    let files2 = plot::save(&fig2, &out.join("case2_type2"))?;

    for f in files1.iter().chain(files2.iter()) {
        println!("wrote {}", f.display());
    }
    Ok(())
}
