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
