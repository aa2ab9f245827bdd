//! The scene of a robot (issues 21 and 22): base, tool and the true chain drawn in the
//! world, the obstacles and the link capsules coloured by clearance; the GIF's pixels, and
//! `redres view` of Case 4 and of Case 3 on a calibrated arm with a tool in chromium.

use crate::collision_geometry::{point_seg, seg_seg};
use crate::view::{browser_check, gif_frames, line_scene, ok, redres, tmpdir};
use nalgebra::Vector3;
use redres::collision::{Link, LinkRadii, Obstacle, Scene as Cell, Shape};
use redres::plot::animation;
use redres::resolver::ClearanceSettings;
use redres::robot::Robot;
use redres::view::Scene;
use redres::{fk, Arm, Branch, Joints, Pose};
use std::path::Path;

fn samples(n: usize) -> Vec<(f64, f64, [f64; 7])> {
    line_scene(n)
        .1
        .samples
        .iter()
        .map(|s| (s.t, s.phi, s.joints))
        .collect()
}

fn v(p: [f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

fn close(a: [f64; 3], b: &Vector3<f64>, tol: f64) -> bool {
    (v(a) - b).norm() <= tol
}

#[test]
fn a_robot_with_the_models_frames_gives_the_model_scene_byte_for_byte() {
    let s = samples(30);
    let ideal = Scene::of_robot(&Robot::paper(), Branch::ALL[0], &s, None).unwrap();
    let model = Scene::new(&Arm::paper(), Branch::ALL[0], &s).unwrap();
    assert_eq!(ideal, model);
    assert_eq!(
        redres::view::html(&ideal, "x").unwrap(),
        redres::view::html(&model, "x").unwrap()
    );
    let json = serde_json::to_string(&ideal).unwrap();
    for key in ["world", "tcp_axes", "frames", "collision", "link_clearance"] {
        assert!(
            !json.contains(&format!("\"{key}\"")),
            "{key} in an ideal scene"
        );
    }
}

#[test]
fn base_and_tool_put_the_world_points_o_to_tcp_where_the_robot_has_them() {
    let base = Pose::from_xyz_rpy([5.0, -3.0, 8.0, 0.1, -0.2, 0.3]).unwrap();
    let tool = Pose::from_xyz_rpy([1.0, 0.5, 4.0, 0.0, 0.2, 0.0]).unwrap();
    let robot = Robot::paper().with_base(base).with_tool(tool);
    let scene = Scene::of_robot(&robot, Branch::ALL[0], &samples(25), None).unwrap();
    let f = scene.frames.as_ref().expect("frames");
    assert!(!f.true_chain);
    assert!(close(f.base[0], base.position(), 1e-6));
    for s in &scene.samples {
        let q = Joints::try_new(s.joints).unwrap();
        let w = s.world.expect("world points");
        let p = fk::points(&Arm::paper(), &q);
        // Base · (the model's points in frame 0), by hand.
        let to_world = |x: Vector3<f64>| base.rotation() * x + base.position();
        assert!(close(w[0], base.position(), 1e-6));
        for (k, x) in [p.shoulder, p.a, p.elbow, p.wrist].into_iter().enumerate() {
            assert!(close(w[k + 1], &to_world(x), 1e-6), "point {k}");
            // The frame-0 points (the four-bar inset) stay the model's.
            assert!(close(s.points[k + 1], &x, 1e-6));
        }
        let tcp = robot.fk(&q).tcp;
        assert!(close(w[5], tcp.position(), 1e-6));
        // The tool is 4.1 mm long: TCP and W apart by exactly that.
        assert!(((v(w[5]) - v(w[4])).norm() - tool.position().norm()).abs() < 1e-5);
        let r = tcp.rotation();
        for c in 0..3 {
            let axis = s.tcp_axes.unwrap()[c];
            assert!(close(
                axis,
                &Vector3::new(r[(0, c)], r[(1, c)], r[(2, c)]),
                1e-6
            ));
        }
    }
}

fn calibrated() -> Robot {
    let mut c = [[0.0; 6]; 7];
    c[1] = [0.2, 0.0, 0.0, 0.0, 0.001, 0.0];
    c[2] = [0.0, -0.15, 0.0, 0.0008, 0.0, 0.0];
    c[3] = [0.0, 0.0, 0.2, 0.0, 0.0, -0.0006];
    c[5] = [-0.1, 0.0, 0.0, 0.0, 0.0005, 0.0];
    let tool = Pose::from_xyz_rpy([0.0, 0.0, 2.0, 0.0, 0.0, 0.0]).unwrap();
    Robot::paper().with_tool(tool).with_corrections(&c).unwrap()
}

#[test]
fn a_calibrated_robot_is_drawn_with_its_true_chain_not_the_nominal_arm() {
    let robot = calibrated();
    assert!(robot.is_calibrated());
    let chain = robot.chain().unwrap().clone();
    let scene = Scene::of_robot(&robot, Branch::ALL[0], &samples(25), None).unwrap();
    assert!(scene.frames.as_ref().unwrap().true_chain);
    let mut off_nominal = 0.0f64;
    for s in &scene.samples {
        let q = Joints::try_new(s.joints).unwrap();
        let w = s.world.unwrap();
        let f = robot.fk(&q);
        let (sh, a, wrist) = chain.points(&s.joints);
        assert!(close(w[1], &sh, 1e-6));
        assert!(close(w[2], &a.unwrap(), 1e-6));
        assert!(close(w[4], &wrist, 1e-6) && close(w[4], f.wrist.position(), 1e-6));
        assert!(close(
            w[5],
            &chain.fk(&s.joints).position().clone_owned(),
            1e-6
        ));
        // E on axis 4, in the plane through S normal to axis 2.
        let fr = chain.frames(&s.joints);
        let e = v(w[3]);
        assert!((e - fr.origins[3]).cross(&fr.axes[3]).norm() < 1e-5);
        assert!((e - sh).dot(&fr.axes[1]).abs() < 1e-5);
        off_nominal = off_nominal.max((v(w[4]) - robot.nominal_fk(&q).wrist.position()).norm());
        assert_eq!(s.omega, robot.dexterity(&q).manipulability);
    }
    println!("the true W is up to {off_nominal:.3} mm off the nominal arm's");
    assert!(off_nominal > 0.05, "{off_nominal}");
}

fn ball(c: [f64; 3], r: f64) -> Obstacle {
    Obstacle::new(Shape::Sphere {
        center: v(c),
        radius: r,
    })
    .unwrap()
}

/// A collision check on the line scene's arm: two balls near its path, a box, and
/// self-collision.
fn check() -> ClearanceSettings {
    let boxed = Obstacle::new(Shape::Box {
        center: v([-25.0, -25.0, 5.0]),
        half_extents: v([3.0, 4.0, 5.0]),
        rpy: [0.0, 0.0, 0.4],
    })
    .unwrap();
    let radii = LinkRadii::try_new([3.0, 2.5, 2.0, 1.5, 1.0]).unwrap();
    let obstacles = vec![
        ball([20.0, 30.0, 25.0], 2.0),
        ball([35.0, 5.0, 20.0], 3.0),
        boxed,
    ];
    ClearanceSettings::new(Cell::new(radii, obstacles), 0.5).unwrap()
}

#[test]
fn each_links_clearance_is_the_least_over_its_pairs_by_the_tests_own_distances() {
    let c = check();
    let robot = Robot::paper();
    let scene = Scene::of_robot(&robot, Branch::ALL[0], &samples(40), Some(&c)).unwrap();
    let col = scene.collision.as_ref().unwrap();
    assert_eq!(col.obstacles.len(), 3);
    assert_eq!(col.link_radii, [3.0, 2.5, 2.0, 1.5, 1.0]);
    let radii = col.link_radii;
    for s in &scene.samples {
        let q = Joints::try_new(s.joints).unwrap();
        let p = fk::points(&Arm::paper(), &q);
        let pts = [Vector3::zeros(), p.shoulder, p.a, p.elbow, p.wrist, p.wrist];
        let got = s.link_clearance.unwrap();
        for (k, link) in Link::ALL.iter().enumerate() {
            let (a, b) = (pts[k], pts[k + 1]);
            let mut want = f64::INFINITY;
            for (centre, r) in [([20.0, 30.0, 25.0], 2.0), ([35.0, 5.0, 20.0], 3.0)] {
                want = want.min(point_seg(v(centre), a, b) - radii[k] - r);
            }
            for j in 0..5usize {
                if j.abs_diff(k) >= 2 {
                    let d = seg_seg(a, b, pts[j], pts[j + 1]) - radii[k] - radii[j];
                    want = want.min(d);
                }
            }
            // The box is far (> 20 mm) from every link here: it never holds the least.
            let g = got[k].unwrap();
            assert!(g <= want + 1e-6, "{link}: {g} > own {want}");
            assert!(
                (g - want).abs() < 1e-5,
                "{link}: scene {g}, own distances {want}"
            );
            assert!(g >= col.scale[0] && g <= col.scale[1]);
        }
    }
}

fn dist(a: &[u8], b: RGBish) -> f64 {
    let d = |i: usize| f64::from(a[i]) - b[i];
    (d(0).powi(2) + d(1).powi(2) + d(2).powi(2)).sqrt()
}

type RGBish = [f64; 3];

/// The GIF's frames as shown (each frame's rectangle over the previous one, transparent
/// pixels keeping it), RGB of [`animation::SIZE`].
fn composite(bytes: &[u8]) -> Vec<Vec<u8>> {
    let (w, h) = animation::SIZE;
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts.read_info(bytes).unwrap();
    let mut canvas = vec![255u8; (w * h * 3) as usize];
    let mut out = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        for y in 0..usize::from(f.height) {
            for x in 0..usize::from(f.width) {
                let i = 4 * (y * usize::from(f.width) + x);
                if f.buffer[i + 3] == 0 {
                    continue;
                }
                let o = 3 * ((y + usize::from(f.top)) * w as usize + x + usize::from(f.left));
                canvas[o..o + 3].copy_from_slice(&f.buffer[i..i + 3]);
            }
        }
        out.push(canvas.clone());
    }
    out
}

fn rgb(c: plotters::style::RGBColor) -> RGBish {
    [f64::from(c.0), f64::from(c.1), f64::from(c.2)]
}

#[test]
fn gif_frames_draw_the_obstacles_and_the_capsules_in_their_clearance_colours() {
    let c = check();
    let robot = Robot::paper();
    let scene = Scene::of_robot(&robot, Branch::ALL[0], &samples(12), Some(&c)).unwrap();
    let col = scene.collision.as_ref().unwrap();
    let (w, _) = animation::SIZE;
    let at = |buf: &[u8], p: (i32, i32)| {
        let o = 3 * (p.1 as usize * w as usize + p.0 as usize);
        buf[o..o + 3].to_vec()
    };
    let obstacle = rgb(animation::OBSTACLE);
    let frame = animation::frame_rgb(&scene, "t", 0).unwrap();
    // The box's centre, where nothing of the arm passes, in every frame; the first ball's
    // in at least one (the arm may pass in front of it).
    let centres = [[-25.0, -25.0, 5.0], [20.0, 30.0, 25.0]];
    let frames: Vec<Vec<u8>> = (0..scene.samples.len())
        .map(|i| animation::frame_rgb(&scene, "t", i).unwrap())
        .collect();
    for (k, p) in centres.iter().enumerate() {
        let px = animation::frame_point(&scene, *p);
        let n = frames.iter().filter(|f| at(f, px) == [120, 96, 72]).count();
        println!(
            "obstacle centre {p:?} at {px:?}: the obstacle colour in {n} of {} frames",
            frames.len()
        );
        assert!(if k == 0 { n == frames.len() } else { n > 0 }, "{p:?}: {n}");
    }
    // The same scene without the check: no pixel of the obstacle colour at all.
    let bare = Scene::of_robot(&robot, Branch::ALL[0], &samples(12), None).unwrap();
    let plain = animation::frame_rgb(&bare, "t", 0).unwrap();
    let count = |f: &[u8]| f.chunks(3).filter(|p| *p == [120, 96, 72]).count();
    println!(
        "obstacle-coloured pixels: {} with the check, {} without",
        count(&frame),
        count(&plain)
    );
    assert!(count(&frame) > 200 && count(&plain) == 0);
    // Each capsule (alpha 0.8 over the background) shows its clearance's colour.
    let s0 = &scene.samples[0];
    for k in 0..4 {
        let d = s0.link_clearance.unwrap()[k].unwrap();
        let want = rgb(animation::clearance_colour(d, col.scale)).map(|x| 0.8 * x + 0.2 * 250.0);
        let n = frame.chunks(3).filter(|p| dist(p, want) < 12.0).count();
        println!("link {k}: clearance {d:.2} mm, {n} pixels near its colour");
        assert!(n > 30, "link {k}: {n} pixels of its capsule's colour");
    }
    // The GIF itself (a 255-colour palette), its frames composited as a viewer shows them:
    // where a frame drew the obstacle colour at a centre, the GIF shows it there too.
    let bytes = animation::gif(&scene, "t").unwrap();
    let shown = composite(&bytes);
    assert_eq!(shown.len(), frames.len());
    for p in centres {
        let px = animation::frame_point(&scene, p);
        for (i, (g, f)) in shown.iter().zip(&frames).enumerate() {
            if at(f, px) == [120, 96, 72] {
                let o = 3 * (px.1 as usize * w as usize + px.0 as usize);
                assert!(
                    dist(&g[o..o + 3], obstacle) < 16.0,
                    "GIF frame {i} at {p:?}: {:?}",
                    &g[o..o + 3]
                );
            }
        }
    }
    assert_eq!(gif_frames(&bytes).len(), 12);
}

/// Case 4 planned by the binary with its GIF, viewed, and checked in chromium: the
/// obstacles, the five capsules in their clearance colours and the colour bar.
#[test]
fn case4_view_and_gif_draw_the_obstacles_and_coloured_capsules() {
    let dir = tmpdir("case4");
    let d = dir.to_str().unwrap();
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/case4.toml");
    ok(&redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--out",
        d,
        "--animation",
    ]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let shapes = summary["clearance"]["shapes"].as_array().unwrap();
    assert_eq!(shapes.len(), 2);
    assert_eq!(shapes[0]["shape"], "sphere");
    assert_eq!(
        shapes[0]["center"],
        serde_json::json!([24.82, 13.22, 29.12])
    );
    ok(&redres(&["view", d]));
    let html = dir.join("view.html");
    let page = std::fs::read_to_string(&html).unwrap();
    let open = "<script id=\"redres-scene\" type=\"application/json\">";
    let start = page.find(open).unwrap() + open.len();
    let end = start + page[start..].find("</script>").unwrap();
    let scene: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    // The page's link clearances: their least over the path is the plan's least clearance.
    let least = scene["samples"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["link_clearance"].as_array().unwrap().clone())
        .filter_map(|x| x.as_f64())
        .fold(f64::INFINITY, f64::min);
    let min = summary["clearance"]["min"].as_f64().unwrap();
    println!("least link clearance on the page {least} mm, summary.json {min} mm");
    assert!((least - min).abs() < 1e-6);
    let shot = std::env::var_os("REDRES_VIEW4_SCREENSHOT").map(std::path::PathBuf::from);
    let r = browser_check(&html, shot.as_deref());
    let out = String::from_utf8_lossy(&r.stdout);
    println!("{out}");
    assert!(
        r.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    for want in [
        "ok: 2 of 2 obstacles drawn",
        "ok: obstacle colour at",
        "ok: 5 link capsules drawn",
        "ok: capsules redder where the clearance is smaller",
        "ok: the clearance colour bar is drawn",
    ] {
        assert!(out.contains(want), "missing {want:?}");
    }
    // The GIF: the obstacle colour at the first ball's centre in its first frame.
    let bytes = std::fs::read(dir.join("case4_arm.gif")).unwrap();
    let p = redres::config::load(&cfg).unwrap();
    let run = redres::plan::run(&p, &|| {}).unwrap();
    let scene =
        animation::resolution_scene(&p.robot, &run.resolution, p.collision.as_ref()).unwrap();
    assert_eq!(animation::gif(&scene, "case4").unwrap(), bytes);
    let shown = composite(&bytes);
    let (w, _) = animation::SIZE;
    let hits: Vec<usize> = [[24.82, 13.22, 29.12], [24.11, 1.59, 18.07]]
        .iter()
        .map(|c| {
            let (x, y) = animation::frame_point(&scene, *c);
            let o = 3 * (y as usize * w as usize + x as usize);
            shown
                .iter()
                .filter(|f| dist(&f[o..o + 3], rgb(animation::OBSTACLE)) < 16.0)
                .count()
        })
        .collect();
    println!(
        "frames showing the obstacle colour at each ball's centre: {hits:?} of {}",
        shown.len()
    );
    let hits = hits.iter().filter(|&&n| n > 0).count();
    assert_eq!(hits, 2, "a ball's centre never shows the obstacle colour");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 3 on a calibrated arm with a 2 mm tool and a raised base (configs/robot.toml and
/// a calibration) through `redres plan` and `redres view`: the page's points are the true
/// chain's, and chromium shows the base and the TCP.
#[test]
fn calibrated_case3_view_draws_the_true_chain_base_and_tool() {
    let dir = tmpdir("case3cal");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot_text = std::fs::read_to_string(root.join("configs/robot.toml")).unwrap();
    // The case-3 path keeps joint 2 beyond robot.toml's ±2 rad: its limits are left out.
    let robot_text: String = robot_text
        .lines()
        .filter(|l| !l.starts_with("limits"))
        .map(|l| format!("{l}\n"))
        .collect();
    let robot_file = dir.join("robot.toml");
    std::fs::write(
        &robot_file,
        robot_text
            + "\n[robot.calibration]\njoint2 = { dx = 0.15, dpitch = 0.001 }\n\
               joint3 = { dy = -0.1, droll = 0.0008 }\njoint4 = { dz = 0.12, dyaw = -0.0006 }\n\
               joint6 = { dx = -0.08, dpitch = 0.0005 }\n",
    )
    .unwrap();
    let out_dir = dir.join("plan");
    let o = out_dir.to_str().unwrap();
    let cfg = root.join("configs/case3.toml");
    ok(&redres(&[
        "plan",
        cfg.to_str().unwrap(),
        "--robot",
        robot_file.to_str().unwrap(),
        "--out",
        o,
        "--no-figures",
    ]));
    ok(&redres(&["view", o]));
    let html = out_dir.join("view.html");
    let scene = redres::view::read_plan_dir(&out_dir).unwrap();
    let robot = redres::config::load_robot(&robot_file).unwrap();
    assert!(robot.is_calibrated());
    let chain = robot.chain().unwrap();
    let mut worst = 0.0f64;
    for s in &scene.samples {
        let w = s.world.unwrap();
        let tcp = chain.fk(&s.joints);
        worst = worst.max((v(w[5]) - tcp.position()).norm());
        assert!(close(
            w[4],
            robot
                .fk(&Joints::try_new(s.joints).unwrap())
                .wrist
                .position(),
            1e-6
        ));
    }
    println!("page TCP vs the true chain's FK: {worst:.2e} mm");
    assert!(worst <= 1e-6);
    assert!(scene.frames.as_ref().unwrap().true_chain);
    let r = browser_check(&html, None);
    let out = String::from_utf8_lossy(&r.stdout);
    println!("{out}");
    assert!(
        r.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&r.stderr)
    );
    for want in [
        "ok: the base frame is drawn at O",
        "ok: the drawn points are the scene's world points",
        "ok: the TCP is drawn",
    ] {
        assert!(out.contains(want), "missing {want:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
