//! `redres view` and the GIF: the offline page checked in Debian's headless chromium
//! (tests/browser/check_view.mjs; `setup::browser` runs .ci/view.sh, which installs Debian's
//! chromium and playwright-core when they are missing), and the GIF's frames.

use redres::plot::animation;
use redres::view::{self, Scene};
use redres::{fk, ik, Arm, Branch, Joints, Pose};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub(crate) fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("redres-view-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub(crate) fn redres(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_redres"))
        .args(args)
        .output()
        .expect("run redres")
}

pub(crate) fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Run the browser check on `html`; the browser must start (a failed start is a failure).
pub(crate) fn browser_check(html: &Path, screenshot: Option<&Path>) -> Output {
    crate::setup::browser();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/browser");
    assert!(
        dir.join("node_modules/playwright-core").is_dir(),
        "tests/browser/node_modules is missing after .ci/view.sh"
    );
    let mut cmd = Command::new("node");
    cmd.current_dir(&dir).arg("check_view.mjs").arg(html);
    if let Some(s) = screenshot {
        cmd.arg(s);
    }
    cmd.output().expect("run node (install nodejs)")
}

/// Frames of a GIF and their rectangles, decoded with the `gif` crate.
pub(crate) fn gif_frames(bytes: &[u8]) -> Vec<(u16, u16, u16, u16)> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes).unwrap();
    let mut out = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        out.push((f.left, f.top, f.width, f.height));
    }
    out
}

/// Case 3 planned by the binary (figures, and the GIF by `--animation`),
/// viewed, and checked in chromium; then the same page with its data removed must fail.
#[test]
fn case3_view_loads_offline_in_chromium_and_fails_without_data() {
    let dir = tmpdir("case3");
    let d = dir.to_str().unwrap();
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case3.toml");
    ok(&redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--animation",
    ]));
    let gif_bytes = std::fs::read(dir.join("case3_arm.gif")).unwrap();
    let frames = gif_frames(&gif_bytes);
    println!(
        "case3_arm.gif: {} frames, {} bytes",
        frames.len(),
        gif_bytes.len()
    );
    assert!(frames.len() >= 60, "{} frames", frames.len());
    assert!(gif_bytes.len() <= 5 << 20, "{} bytes", gif_bytes.len());

    let out = ok(&redres(&["view", d]));
    let html = dir.join("view.html");
    assert_eq!(out.trim(), format!("wrote {}", html.display()));
    let page = std::fs::read_to_string(&html).unwrap();
    // Self-contained: no URL at all.
    for bad in ["http://", "https://", "src=\"//", "@import", "url("] {
        assert!(!page.contains(bad), "view.html contains {bad:?}");
    }
    // Deterministic: the same directory gives the same bytes.
    ok(&redres(&["view", d]));
    assert_eq!(std::fs::read_to_string(&html).unwrap(), page);

    let shot = std::env::var_os("REDRES_VIEW_SCREENSHOT").map(PathBuf::from);
    let r = browser_check(&html, shot.as_deref());
    println!("{}", String::from_utf8_lossy(&r.stdout));
    assert!(
        r.status.success(),
        "browser check failed:\n{}{}",
        String::from_utf8_lossy(&r.stdout),
        String::from_utf8_lossy(&r.stderr)
    );

    // Second case: the page without its data must fail the same check.
    let open = "<script id=\"redres-scene\" type=\"application/json\">";
    let start = page.find(open).unwrap() + open.len();
    let end = start + page[start..].find("</script>").unwrap();
    assert!(
        end - start > 1000,
        "the data block is only {} bytes",
        end - start
    );
    let stripped = format!("{}{}", &page[..start], &page[end..]);
    let bare = dir.join("view_without_data.html");
    std::fs::write(&bare, stripped).unwrap();
    let r = browser_check(&bare, None);
    let err = String::from_utf8_lossy(&r.stderr);
    println!("without data: {}", err.trim());
    assert!(
        !r.status.success(),
        "the check passed on a page without data"
    );
    assert!(err.contains("no plan data"), "stderr: {err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn view_errors_name_the_file_and_the_line() {
    let dir = tmpdir("errors");
    let d = dir.to_str().unwrap();
    let out = redres(&["view", d]);
    crate::cli::assert_one_line_error(&out, "summary.json");
    std::fs::write(
        dir.join("summary.json"),
        r#"{"geometry": [10, 20, 30, 20], "branch": [1, 1, 1]}"#,
    )
    .unwrap();
    let head = "t,phi,q1,q2,q3,q4,q5,q6,q7,manipulability\n";
    std::fs::write(
        dir.join("trajectory.csv"),
        format!("{head}0,0.1,0,0.2,0.3,0.4,0.5,0.6,0.7,1\n1,0.1,0,0.2,x,0.4,0.5,0.6,0.7,1\n"),
    )
    .unwrap();
    let out = redres(&["view", d]);
    crate::cli::assert_one_line_error(&out, "line 3: q3 = \"x\" is not a number");
    // Times that do not increase: a typed error (NotIncreasing) at the file and line.
    std::fs::write(
        dir.join("trajectory.csv"),
        format!("{head}0,0.1,0,0.2,0.3,0.4,0.5,0.6,0.7,1\n0,0.1,0,0.2,0.3,0.4,0.5,0.6,0.7,1\n"),
    )
    .unwrap();
    let out = redres(&["view", d]);
    crate::cli::assert_one_line_error(
        &out,
        "trajectory.csv: line 3: t[1] = 0 after 0: times must increase strictly",
    );
    let text =
        format!("{head}0,0.1,0,0.2,0.3,0.4,0.5,0.6,0.7,1\n0,0.1,0,0.2,0.3,0.4,0.5,0.6,0.7,1\n");
    let e = redres::plan::parse_trajectory_csv(Path::new("trajectory.csv"), &text).unwrap_err();
    match e {
        redres::Error::InFile {
            line: Some(3),
            source,
            ..
        } => assert!(
            matches!(
                *source,
                redres::Error::Trajectory(redres::trajectory::TrajectoryError::NotIncreasing {
                    index: 1,
                    ..
                })
            ),
            "{source}"
        ),
        other => panic!("{other:?}"),
    }
    std::fs::write(dir.join("trajectory.csv"), "t,phi,q1\n0,0,0\n").unwrap();
    let out = redres(&["view", d]);
    crate::cli::assert_one_line_error(&out, "column 4");
    std::fs::write(
        dir.join("summary.json"),
        r#"{"geometry": [10, 20, 30, 20], "branch": [1, 2, 1]}"#,
    )
    .unwrap();
    let out = redres(&["view", d]);
    crate::cli::assert_one_line_error(&out, "`branch` must be three ±1");
    assert!(!dir.join("view.html").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A short scene: a straight wrist line at fixed φ on one branch, by the closed-form IK.
pub(crate) fn line_scene(n: usize) -> (Arm, Scene) {
    let arm = Arm::paper();
    let b = Branch::ALL[0];
    let samples: Vec<(f64, f64, [f64; 7])> = (0..n)
        .map(|i| {
            let s = i as f64 / (n - 1) as f64;
            let pose =
                Pose::from_xyz_rpy([30.0, 20.0 - 20.0 * s, 10.0 + 5.0 * s, 0.0, 0.6, 0.4]).unwrap();
            let phi = 1.2 + 0.3 * s;
            let q = ik::solve(&arm, &pose, phi, b).unwrap().joints.to_array();
            (10.0 * s, phi, q)
        })
        .collect();
    let scene = Scene::new(&arm, b, &samples).unwrap();
    (arm, scene)
}

#[test]
fn scene_points_are_fk_and_the_map_is_the_ik_manipulability() {
    let (arm, scene) = line_scene(40);
    for s in &scene.samples {
        let q = Joints::try_new(s.joints).unwrap();
        let p = fk::points(&arm, &q);
        for (k, v) in [p.shoulder, p.a, p.elbow, p.wrist].iter().enumerate() {
            for c in 0..3 {
                assert!((s.points[k + 1][c] - v[c]).abs() <= 1e-6);
            }
        }
        assert!((s.omega - redres::jacobian::manipulability(&arm, &q)).abs() < 1e-9);
    }
    // Every map cell at the chosen φ's row is close to the sample's own ω (brute force:
    // the nearest row is at most 1° away).
    let m = &scene.map;
    assert_eq!(m.columns.len(), 40);
    assert_eq!(m.phis.len(), view::HEATMAP_PHIS);
    for (c, &i) in m.columns.iter().enumerate() {
        let s = &scene.samples[i];
        let q = Joints::try_new(s.joints).unwrap();
        let prob = ik::IkProblem::new(&arm, &fk::fk(&arm, &q)).unwrap();
        for (r, &phi) in m.phis.iter().enumerate() {
            let want = prob
                .solve_with_manipulability(phi, Branch::ALL[0])
                .ok()
                .map(|x| x.1);
            match (m.omega[c * m.phis.len() + r], want) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-3, "{a} vs {b}"),
                (None, None) => {}
                (a, b) => panic!("cell ({c}, {r}): {a:?} vs {b:?}"),
            }
        }
    }
}

#[test]
fn gif_has_a_frame_per_sample_up_to_the_cap_and_is_deterministic() {
    let (_, scene) = line_scene(70);
    // Frames are drawn in parallel: one thread and two give the same bytes.
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| animation::gif(&scene, "line").unwrap())
    };
    let a = on(1);
    let b = on(2);
    assert_eq!(a, b, "one thread and two threads give different GIFs");
    let frames = gif_frames(&a);
    assert_eq!(frames.len(), 70);
    assert_eq!(frames[0], (0, 0, 1280, 640));
    // After the first, each frame redraws only a rectangle of changed pixels, and the
    // arm moves in every one (a rectangle wider than one pixel).
    for f in &frames[1..] {
        assert!(f.2 > 10 && f.3 > 10, "frame rectangle {f:?}");
    }
    assert_eq!(animation::frame_samples(1000).len(), animation::MAX_FRAMES);
    let fr = animation::frame_samples(1000);
    assert_eq!((fr[0], fr[fr.len() - 1]), (0, 999));
}

#[test]
fn a_new_plan_removes_the_view_of_the_previous_one() {
    let dir = tmpdir("stale");
    let d = dir.to_str().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/case1.toml");
    ok(&redres(&["plan", config, "--no-figures", "--out", d]));
    ok(&redres(&["view", d]));
    assert!(dir.join("view.html").is_file());
    ok(&redres(&["plan", config, "--no-figures", "--out", d]));
    assert!(
        !dir.join("view.html").exists(),
        "view.html of the previous plan left beside the new one"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
