//! The figure of a time-optimal timing: the path speed ṡ(s) against the limit curves (the
//! "maximum velocity curve" of the TOPP literature), with the limit that binds marked.

use super::figures::File;
use super::palette;
use super::{ChartGrid, LineChart, Series};
use crate::error::Result;
use crate::time_optimal::{limit_name, Limit, Retimed, ACTIVE};
use plotters::style::RGBColor;

/// Binding limits drawn one by one (by the time they bind, longest first); the others
/// share one series.
const MAX_BINDING_SERIES: usize = 6;

/// The figure: two panels of the same chart ([`mvc_chart`]), the whole range of ṡ above
/// and, below, ṡ up to 1.5 × its 80th percentile (most of the path when ṡ peaks briefly),
/// one legend below both.
pub fn mvc_figure(name: &str, retimed: &Retimed) -> Result<ChartGrid> {
    let law = &retimed.law;
    let mut sorted = law.sdot.clone();
    sorted.sort_by(f64::total_cmp);
    let max = sorted[sorted.len() - 1];
    let zoom = 1.5 * sorted[(sorted.len() - 1) * 4 / 5];
    let whole = mvc_chart(retimed, if max > 0.0 { 1.1 * max } else { 1.0 })?;
    let mut panels = vec![whole.clone()];
    panels[0].title = "the whole range".into();
    if zoom > 0.0 && zoom < 0.5 * max {
        let mut z = whole.with_y_range(0.0, zoom);
        z.title = format!("zoomed to ṡ ≤ {zoom:.3}");
        panels.push(z);
    }
    let rows = panels.len();
    Ok(ChartGrid::new(
        format!(
            "{name}: ṡ(s) and the limit curves, time-optimal {:.2} s",
            retimed.duration()
        ),
        panels,
        rows,
        1,
    )
    .with_size(1400, 560 * rows as u32 + 200))
}

/// The chart: ṡ(s) of the time law (black), the curve of each kind of limit (the largest ṡ
/// it admits alone: joint speeds min_j v_j/|q′_j|, joint accelerations, the TCP limits),
/// and ṡ again, a thick line coloured by the limit active (within 1 %) on each stage.
/// The y range is 0 to `top`; curves above it leave the plot.
pub fn mvc_chart(retimed: &Retimed, top: f64) -> Result<LineChart> {
    let law = &retimed.law;
    let curves = retimed.limit_curves()?;
    let s = &law.s;
    let line = |v: &[f64]| -> Vec<(f64, f64)> {
        s.iter()
            .zip(v)
            .map(|(&x, &y)| (x, if y.is_finite() { y } else { f64::NAN }))
            .collect()
    };
    let mut chart = LineChart::new("", "s, the path's own time (s)", "ṡ = ds/dt (path s per s)")
        .with_x_range(s[0], s[s.len() - 1])
        .with_y_range(0.0, top);
    let mut color = 0;
    let mut next = || {
        color += 1;
        palette(color - 1)
    };
    for (label, v) in [
        (
            "joint speed limits (min over j of v_j / |dq_j/ds|)",
            &curves.speed,
        ),
        ("joint acceleration limits", &curves.acceleration),
        ("TCP speed limit", &curves.rates[0]),
        ("TCP angular speed limit", &curves.rates[1]),
    ] {
        if v.iter().any(|x| x.is_finite()) {
            chart = chart.with_series(
                Series::line(label, line(v))
                    .with_color(next())
                    .with_width(2),
            );
        }
    }
    chart = chart.with_series(
        Series::line(
            "ṡ(s), the time-optimal timing",
            law.sdot.iter().zip(s).map(|(&y, &x)| (x, y)).collect(),
        )
        .with_color(RGBColor(0, 0, 0))
        .with_width(2),
    );
    // Where each limit binds: ṡ over each stage where it is active, a thick line.
    // (limit, seconds it binds, its stages).
    type Binds = (Limit, f64, Vec<usize>);
    let mut by_limit: Vec<Binds> = Vec::new();
    for (i, b) in law.binding.iter().enumerate() {
        if b.usage < ACTIVE {
            continue;
        }
        let dt = law.t[i + 1] - law.t[i];
        match by_limit.iter_mut().find(|(l, _, _)| *l == b.limit) {
            Some((_, t, stages)) => {
                *t += dt;
                stages.push(i);
            }
            None => by_limit.push((b.limit, dt, vec![i])),
        }
    }
    by_limit.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    // ṡ over the stages, in runs of consecutive stages, the runs apart (NaN breaks).
    let runs = |stages: &[usize]| -> Vec<(f64, f64)> {
        let mut pts = Vec::new();
        for (k, &i) in stages.iter().enumerate() {
            if k == 0 || stages[k - 1] + 1 != i {
                if k > 0 {
                    pts.push((f64::NAN, f64::NAN));
                }
                pts.push((s[i], law.sdot[i]));
            }
            pts.push((s[i + 1], law.sdot[i + 1]));
        }
        pts
    };
    let total = retimed.duration();
    let mut rest: Vec<usize> = Vec::new();
    let mut rest_time = 0.0;
    let colors = [5, 4, 2, 3, 6, 1];
    for (k, (limit, t, stages)) in by_limit.into_iter().enumerate() {
        if k < MAX_BINDING_SERIES {
            let label = format!(
                "binds: {} ({:.1} % of the time)",
                limit_name(limit),
                100.0 * t / total
            );
            chart = chart.with_series(
                Series::line(label, runs(&stages))
                    .with_color(palette(colors[k]))
                    .with_width(7),
            );
        } else {
            rest.extend(stages);
            rest_time += t;
        }
    }
    if !rest.is_empty() {
        rest.sort_unstable();
        chart = chart.with_series(
            Series::line(
                format!(
                    "binds: another limit ({:.1} % of the time)",
                    100.0 * rest_time / total
                ),
                runs(&rest),
            )
            .with_color(RGBColor(128, 128, 128))
            .with_width(7),
        );
    }
    Ok(chart)
}

/// `{name}_mvc.png` and `.svg` of a retimed run ([`mvc_figure`]), drawn in parallel.
pub fn mvc_files(name: &str, retimed: &Retimed) -> Result<Vec<File>> {
    let chart = mvc_figure(name, retimed)?;
    super::png_and_svg(&format!("{name}_mvc"), &chart)
}
