//! The static parts of every frame, drawn once: the ground grid, the whole wrist path, the
//! φ–ω map with the chosen φ(t), the panel titles and frames.

use super::*;

/// Everything that does not change between frames.
pub(super) fn draw_background(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
    title: &str,
) -> std::result::Result<(), String> {
    area.fill(&WHITE).map_err(draw_err)?;
    let b = scene.branch;
    text(
        area,
        &format!(
            "{title}: the arm along the planned path (branch {:+},{:+},{:+})",
            b[0], b[1], b[2]
        ),
        26,
        (16, 8),
    )?;
    // 3-D panel: ground grid, base axes, the whole wrist path.
    let g = lay.grid;
    let z = lay.ground;
    let mut x = g[0];
    while x <= g[1] + 1e-9 {
        path(
            area,
            vec![lay.project([x, g[2], z]), lay.project([x, g[3], z])],
            grey(225).stroke_width(1),
        )?;
        x += 10.0;
    }
    let mut y = g[2];
    while y <= g[3] + 1e-9 {
        path(
            area,
            vec![lay.project([g[0], y, z]), lay.project([g[1], y, z])],
            grey(225).stroke_width(1),
        )?;
        y += 10.0;
    }
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        let mut e = [0.0; 3];
        e[k] = 15.0;
        let q = lay.project(e);
        path(
            area,
            vec![lay.project([0.0; 3]), q],
            AXIS_COLOURS[k].stroke_width(2),
        )?;
        area.draw(&Text::new(
            name.to_string(),
            (q.0 + 4, q.1 - 18),
            text_style(18).color(&AXIS_COLOURS[k]),
        ))
        .map_err(draw_err)?;
    }
    if let Some(b) = &lay.base {
        // The base frame at O, when the arm is drawn in the world.
        for k in 0..3 {
            let e = [0, 1, 2].map(|c| b[0][c] + 12.0 * b[k + 1][c]);
            path(
                area,
                vec![lay.project(b[0]), lay.project(e)],
                AXIS_COLOURS[k].stroke_width(3),
            )?;
        }
        let o = lay.project(b[0]);
        text(area, "base", 16, (o.0 - 44, o.1 + 4))?;
    }
    if let Some(c) = &scene.collision {
        // The obstacles are drawn with each frame, over plane P.
        shapes::draw_clearance_bar(area, c, lay)?;
    }
    path(
        area,
        scene
            .samples
            .iter()
            .map(|s| lay.project(drawn(s)[4]))
            .collect(),
        grey(185).stroke_width(2),
    )?;
    text(
        area,
        &format!(
            "grid 10 mm on z = {:.0} mm with the arm's shadow; thin grey: whole wrist path",
            z
        ),
        16,
        (12, lay.arm.b - 24),
    )?;
    if scene.frames.as_ref().is_some_and(|f| f.true_chain) {
        text(
            area,
            "the calibrated robot's true chain (world frame, mm)",
            16,
            (12, lay.arm.b - 46),
        )?;
    }
    draw_map_background(area, scene, lay)?;
    // Four-bar panel frame.
    let p = lay.plane;
    text(
        area,
        "four-bar plane P of S, A, E, W",
        16,
        (p.l - 8, p.t - 30),
    )?;
    area.draw(&Rectangle::new(
        [(p.l, p.t), (p.r, p.b)],
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    let (zlo, zhi) = (
        lay.plane_origin.1,
        lay.plane_origin.1 + p.h() / lay.plane_scale,
    );
    path(
        area,
        vec![lay.plane_px(0.0, zlo), lay.plane_px(0.0, zhi)],
        grey(150).stroke_width(1),
    )?;
    text(
        area,
        "joint-1 axis",
        13,
        (lay.plane_px(0.0, zhi).0 + 4, p.b - 18),
    )?;
    text_pos(
        area,
        "h (mm): from the joint-1 axis towards W →",
        13,
        (p.r, p.b + 3),
        Pos::new(HPos::Right, VPos::Top),
    )?;
    text(area, "z ↑", 13, (p.l - 26, p.t))?;
    Ok(())
}

pub(super) fn draw_map_background(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
) -> std::result::Result<(), String> {
    let m = lay.map;
    let map = &scene.map;
    text(
        area,
        "manipulability ω over t and φ (re-evaluated, 2° rows)",
        18,
        (m.l - 60, m.t - 32),
    )?;
    let nc = map.times.len();
    let nr = map.phis.len();
    let wmax = if map.omega_max > 0.0 {
        map.omega_max
    } else {
        1.0
    };
    for c in 0..nc {
        let x0 = m.l + (c as f64 * m.w() / nc as f64).round() as i32;
        let x1 = m.l + ((c + 1) as f64 * m.w() / nc as f64).round() as i32;
        for r in 0..nr {
            // Row r covers φ in (φ_r − 2π/M, φ_r].
            let y0 = m.b - ((r + 1) as f64 * m.h() / nr as f64).round() as i32;
            let y1 = m.b - (r as f64 * m.h() / nr as f64).round() as i32;
            let col = match map.omega[c * nr + r] {
                Some(w) => ViridisRGB::get_color_normalized(w, 0.0, wmax),
                None => grey(230),
            };
            area.draw(&Rectangle::new([(x0, y0), (x1, y1)], col.filled()))
                .map_err(draw_err)?;
        }
    }
    for s in &map.singular {
        area.draw(&Circle::new(lay.map_px(s[0], s[1]), 2, SINGULAR.filled()))
            .map_err(draw_err)?;
    }
    // The chosen φ(t), broken where it wraps.
    let mut runs: Vec<Vec<Px>> = vec![Vec::new()];
    for (i, s) in scene.samples.iter().enumerate() {
        if i > 0 && (s.phi - scene.samples[i - 1].phi).abs() > PI {
            runs.push(Vec::new());
        }
        if let Some(r) = runs.last_mut() {
            r.push(lay.map_px(s.t, s.phi));
        }
    }
    for r in runs {
        path(area, r.clone(), BLACK.stroke_width(4))?;
        path(area, r, WHITE.stroke_width(2))?;
    }
    area.draw(&Rectangle::new(
        [(m.l, m.t), (m.r, m.b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    let (t0, t1) = lay.t_range;
    for k in 0..=5 {
        let t = t0 + f64::from(k) / 5.0 * (t1 - t0);
        let (x, _) = lay.map_px(t, -PI);
        path(area, vec![(x, m.b), (x, m.b + 5)], BLACK.stroke_width(1))?;
        let label = if t1 - t0 >= 10.0 {
            format!("{t:.0}")
        } else {
            format!("{t:.1}")
        };
        text_pos(
            area,
            &label,
            15,
            (x, m.b + 8),
            Pos::new(HPos::Center, VPos::Top),
        )?;
    }
    text_pos(
        area,
        "t (s)",
        16,
        ((m.l + m.r) / 2, m.b + 28),
        Pos::new(HPos::Center, VPos::Top),
    )?;
    for p in -3..=3 {
        let (_, y) = lay.map_px(t0, f64::from(p));
        path(area, vec![(m.l - 5, y), (m.l, y)], BLACK.stroke_width(1))?;
        text_pos(
            area,
            &p.to_string(),
            15,
            (m.l - 8, y),
            Pos::new(HPos::Right, VPos::Center),
        )?;
    }
    text_pos(
        area,
        "φ (rad)",
        16,
        (m.l - 34, m.t - 6),
        Pos::new(HPos::Left, VPos::Bottom),
    )?;
    // Colour bar.
    let (cx0, cx1) = (m.r + 18, m.r + 34);
    for y in m.t..m.b {
        let f = f64::from(m.b - y) / m.h();
        area.draw(&Rectangle::new(
            [(cx0, y), (cx1, y + 1)],
            ViridisRGB::get_color_normalized(f, 0.0, 1.0).filled(),
        ))
        .map_err(draw_err)?;
    }
    area.draw(&Rectangle::new(
        [(cx0, m.t), (cx1, m.b)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    for k in 0..=4 {
        let y = m.b - (f64::from(k) / 4.0 * m.h()).round() as i32;
        text_pos(
            area,
            &format!("{:.0}", f64::from(k) / 4.0 * wmax),
            14,
            (cx1 + 5, y),
            Pos::new(HPos::Left, VPos::Center),
        )?;
    }
    text_pos(
        area,
        "ω (mm³)",
        15,
        (cx0 - 4, m.t - 6),
        Pos::new(HPos::Left, VPos::Bottom),
    )?;
    // Legend, below the axis label (off the data).
    let ly = m.b + 50;
    area.draw(&Rectangle::new(
        [(m.l, ly), (m.l + 12, ly + 12)],
        grey(230).filled(),
    ))
    .map_err(draw_err)?;
    area.draw(&Rectangle::new(
        [(m.l, ly), (m.l + 12, ly + 12)],
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    text(area, "no IK solution", 14, (m.l + 18, ly - 1))?;
    area.draw(&Circle::new((m.l + 146, ly + 6), 3, SINGULAR.filled()))
        .map_err(draw_err)?;
    text(area, "predicted singular φ", 14, (m.l + 154, ly - 1))?;
    path(
        area,
        vec![(m.l + 318, ly + 6), (m.l + 342, ly + 6)],
        BLACK.stroke_width(4),
    )?;
    path(
        area,
        vec![(m.l + 318, ly + 6), (m.l + 342, ly + 6)],
        WHITE.stroke_width(2),
    )?;
    text(area, "chosen φ(t)", 14, (m.l + 348, ly - 1))?;
    Ok(())
}
