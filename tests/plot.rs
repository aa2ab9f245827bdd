//! Figures: files are written atomically as valid PNG and SVG, whatever the data.

use redres::plot::{self, ChartGrid, LineChart, Series, VMarker};
use std::path::PathBuf;

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("plot-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn chart() -> LineChart {
    let xs: Vec<f64> = (0..=2000).map(|i| -3.0 + 6.0 * i as f64 / 2000.0).collect();
    let mut pts: Vec<(f64, f64)> = xs.iter().map(|&x| (x, (3.0 * x).sin())).collect();
    pts[700] = (f64::NAN, f64::NAN); // a break
    pts.push((f64::INFINITY, 0.0)); // skipped
    LineChart::new("test chart", "x (rad)", "y (mm)")
        .with_series(Series::line("sin 3x", pts))
        .with_series(Series::points(
            "dots",
            vec![(0.0, 0.0), (1.0, 0.5), (5.0, 9.0)],
        ))
        .with_marker(VMarker::new(0.5, "marker").with_note("0.5"))
        .with_marker(VMarker::new(f64::NAN, "bad marker"))
        .with_x_range(-2.0, 2.0)
}

#[test]
fn line_chart_writes_png_and_svg() {
    let dir = out_dir("line");
    let [png, svg] = plot::save(&chart(), &dir.join("chart")).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR: width and height.
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 1200);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 800);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("sin 3x") && text.contains("x (rad)"));
    // Nothing but the two files (no temporary left behind).
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["chart.png", "chart.svg"]);
}

#[test]
fn empty_and_degenerate_charts_still_draw() {
    let dir = out_dir("degenerate");
    let empty = LineChart::new("", "x", "y");
    plot::save(&empty, &dir.join("empty")).unwrap();
    let flat = LineChart::new("flat", "x", "y")
        .with_series(Series::line("c", vec![(1.0, 2.0), (1.0, 2.0)]))
        .with_y_range(f64::NAN, 1.0);
    plot::save(&flat, &dir.join("flat")).unwrap();
    let grid =
        ChartGrid::new("grid", vec![chart(), chart(), chart()], 2, 2).with_layout(vec![1, 2]);
    plot::save(&grid, &dir.join("grid")).unwrap();
}

#[test]
fn unwritable_path_is_an_error_not_a_panic() {
    let dir = out_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    // A directory where the file should go.
    std::fs::create_dir_all(dir.join("x.png")).unwrap();
    assert!(plot::save_png(&chart(), &dir.join("x.png")).is_err());
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(names.len(), 1, "temporary file left behind");
}

/// Rows (or, `by_column`, columns) of `rgb` (w × h) holding `c`, with their pixel counts.
fn runs_of(rgb: &[u8], w: u32, h: u32, c: [u8; 3], by_column: bool) -> Vec<(u32, usize)> {
    let (outer, inner) = if by_column { (w, h) } else { (h, w) };
    (0..outer)
        .filter_map(|a| {
            let n = (0..inner)
                .filter(|&b| {
                    let (x, y) = if by_column { (a, b) } else { (b, a) };
                    let i = ((y * w + x) * 3) as usize;
                    rgb[i..i + 3] == c
                })
                .count();
            (n > 0).then_some((a, n))
        })
        .collect()
}

#[test]
fn legends_are_drawn_outside_the_data_area() {
    use plotters::style::RGBColor;
    let magenta = RGBColor(255, 0, 255);
    let chart = |legend| {
        LineChart::new("legend test", "x", "y")
            .with_series(Series::line("flat", vec![(0.0, 0.0), (1.0, 0.0)]).with_color(magenta))
            .with_series(Series::line("rising", vec![(0.0, -1.0), (1.0, 1.0)]))
            .with_marker(VMarker::new(0.5, "marker"))
            .with_y_range(-1.0, 1.0)
            .with_legend(Some(legend))
    };
    for legend in [plot::Legend::Below, plot::Legend::Right] {
        let (rgb, w, h) = plot::render_rgb(&chart(legend)).unwrap();
        // The x axis: the lowest row with a long black run; the y axis: the leftmost such
        // column; the data line: the rows of the long magenta run.
        let black = |by_column| {
            runs_of(&rgb, w, h, [0, 0, 0], by_column)
                .into_iter()
                .filter(|&(_, n)| n > 400)
                .map(|(a, _)| a)
                .collect::<Vec<u32>>()
        };
        let axis_row = *black(false).last().unwrap();
        let magenta_rows = runs_of(&rgb, w, h, [255, 0, 255], false);
        let data_rows: Vec<u32> = magenta_rows
            .iter()
            .filter(|&&(_, n)| n > 400)
            .map(|&(r, _)| r)
            .collect();
        assert!(!data_rows.is_empty() && data_rows.iter().all(|&r| r < axis_row));
        // Everything else of that colour is the legend sample: outside the data area.
        let sample: Vec<(u32, usize)> = magenta_rows
            .into_iter()
            .filter(|&(r, n)| n <= 400 && !data_rows.iter().any(|&d| d.abs_diff(r) <= 2))
            .collect();
        assert!(!sample.is_empty(), "{legend:?}: no legend drawn");
        match legend {
            plot::Legend::Below => {
                assert!(
                    sample.iter().all(|&(r, _)| r > axis_row),
                    "{legend:?}: {sample:?}"
                );
            }
            plot::Legend::Right => {
                // The data line spans the plot's columns in one block; the legend sample
                // is a second block right of it (inside, it would fall in the first).
                let cols: Vec<u32> = runs_of(&rgb, w, h, [255, 0, 255], true)
                    .into_iter()
                    .map(|(c, _)| c)
                    .collect();
                // (The rising line crosses it: gaps of a few px do not count.)
                let breaks: Vec<&[u32]> = cols.windows(2).filter(|p| p[1] > p[0] + 10).collect();
                assert_eq!(breaks.len(), 1, "{legend:?}: {breaks:?}");
                let line_cols = cols.iter().filter(|&&c| c <= breaks[0][0]).count();
                assert!(line_cols > 400, "{line_cols}");
                assert!(sample.iter().all(|&(r, _)| r < axis_row));
            }
        }
    }
}

/// Case 3 with 200 samples and θ1, θ6 limited to ±1.5 rad (some cells limit-excluded).
fn limited_case3() -> (redres::config::Plan, redres::plan::PlanResult) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/configs/case3.toml"))
        .unwrap();
    let text = text
        .lines()
        .map(|l| {
            if l.starts_with("# limits = ") {
                "limits = [[-1.5, 1.5], [-3.2, 3.2], [-3.2, 3.2], [-3.2, 3.2], [-3.2, 3.2], [-1.5, 1.5], [-3.2, 3.2]]".to_string()
            } else if l.starts_with("samples = ") {
                "samples = 200".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        text.contains("limits = [[-1.5"),
        "case3.toml changed: no `# limits` line"
    );
    let dir = out_dir("limited");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("limited.toml"), text).unwrap();
    let plan = redres::config::load(&dir.join("limited.toml")).unwrap();
    let run = redres::plan::run(&plan, &|| {}).unwrap();
    (plan, run)
}

#[test]
fn figures_are_the_same_bytes_at_1_and_2_threads_and_show_limit_exclusions() {
    use redres::plot::heatmap::CellKind;
    let (plan, run) = limited_case3();
    let hm = plot::figures::heatmap(&run.resolution, &run.samples, "t").unwrap();
    let count = |k: CellKind| hm.kinds.iter().filter(|&&c| c == k).count();
    // The heatmap tells joint-limit exclusions from the other exclusions.
    assert!(
        count(CellKind::JointLimit) > 1000,
        "{}",
        count(CellKind::JointLimit)
    );
    assert!(count(CellKind::Excluded) > 0 && count(CellKind::Value) > 0);
    let knots: Vec<f64> = plan.trajectory.waypoints().iter().map(|w| w.t).collect();
    let draw = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                plot::figures::figure_files(
                    &plan.output.name,
                    &plan.robot,
                    &run.samples,
                    &run.resolution,
                    &knots,
                )
                .unwrap()
            })
    };
    let one = draw(1);
    let two = draw(2);
    let names: Vec<&str> = one.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "case3_heatmap.png",
            "case3_heatmap.svg",
            "case3_omega.png",
            "case3_omega.svg",
            "case3_joints.png",
            "case3_joints.svg",
            "case3_velocities.png",
            "case3_velocities.svg",
            "case3_path.png",
            "case3_path.svg"
        ]
    );
    for ((a, x), (b, y)) in one.iter().zip(&two) {
        assert_eq!(a, b);
        assert!(x == y, "{a} differs between 1 and 2 threads");
    }
    // The SVG heatmap embeds its raster: small, one <image> for the map, one for the bar.
    let svg = std::str::from_utf8(&one[1].1).unwrap();
    assert_eq!(svg.matches("<image ").count(), 2);
    assert!(svg.len() < 600_000, "{} bytes", svg.len());
}
