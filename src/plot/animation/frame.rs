//! What changes from frame to frame: the arm, its shadow, plane P, the frame-7 axes, the
//! path so far, the map cursor, the plane-P inset and the readouts.

use super::*;

/// What changes from frame to frame: sample `i`.
pub(super) fn draw_frame(
    area: &Area,
    scene: &Scene,
    lay: &Layout,
    i: usize,
) -> std::result::Result<(), String> {
    let s = &scene.samples[i];
    let w = s.points[4];
    // Plane P through the joint-1 axis and W.
    let r = w[0].hypot(w[1]);
    if r > 1e-9 {
        let u = [w[0] / r, w[1] / r];
        let (mut h0, mut h1, mut v1) = (0.0f64, 0.0f64, lay.ground);
        for p in &s.points {
            let (h, v) = plane_coords(w, *p);
            h0 = h0.min(h);
            h1 = h1.max(h);
            v1 = v1.max(v);
        }
        // Drawn in the world: the plane from the base frame's floor (z = 0 of frame 0, or
        // the lowest point below it).
        let floor = match lay.base {
            None => lay.ground,
            Some(_) => s.points.iter().fold(0.0f64, |z, p| z.min(p[2])),
        };
        let (h0, h1, v0, v1) = (h0 - 5.0, h1 + 5.0, floor, v1 + 5.0);
        let c = |h: f64, v: f64| lay.project(lay.to_world([h * u[0], h * u[1], v]));
        let quad = vec![c(h0, v0), c(h1, v0), c(h1, v1), c(h0, v1)];
        area.draw(&Polygon::new(quad.clone(), PALETTE[2].mix(0.12).filled()))
            .map_err(draw_err)?;
        let mut closed = quad.clone();
        closed.push(quad[0]);
        path(area, closed, PALETTE[2].mix(0.5).stroke_width(1))?;
    }
    if let Some(c) = &scene.collision {
        let at = s.obstacles.as_deref().unwrap_or(&c.obstacles);
        shapes::draw_obstacles(area, at, lay)?;
    }
    // Path so far, shadow, links, joints.
    path(
        area,
        scene.samples[..=i]
            .iter()
            .map(|x| lay.project(drawn(x)[4]))
            .collect(),
        ORANGE.stroke_width(3),
    )?;
    let pts = drawn(s);
    path(
        area,
        pts.iter()
            .map(|p| lay.project([p[0], p[1], lay.ground]))
            .collect(),
        grey(205).stroke_width(4),
    )?;
    let px: Vec<Px> = pts.iter().map(|p| lay.project(*p)).collect();
    let link_width = match &scene.collision {
        Some(c) => {
            shapes::draw_capsules(area, c, lay, &pts, s.link_clearance.as_ref())?;
            3
        }
        None => 6,
    };
    path(area, px.clone(), PALETTE[0].stroke_width(link_width))?;
    area.draw(&DashedPathElement::new(
        vec![px[1], px[4]],
        6,
        5,
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    for (k, p) in px.iter().enumerate().take(5) {
        area.draw(&Circle::new(
            *p,
            if k == 0 { 4 } else { 6 },
            grey(30).filled(),
        ))
        .map_err(draw_err)?;
        text(area, ["O", "S", "A", "E", "W"][k], 18, (p.0 + 8, p.1 - 24))?;
    }
    // The TCP, where it is not W, and its frame (frame 7 at W without a tool).
    let (at, tcp_axes) = match s.tcp_axes {
        Some(a) => (5, a),
        None => (4, s.tool),
    };
    let o = pts[at];
    for k in 0..3 {
        let a = tcp_axes[k];
        let l = if k == 2 { 10.0 } else { 6.0 };
        path(
            area,
            vec![
                px[at],
                lay.project([o[0] + l * a[0], o[1] + l * a[1], o[2] + l * a[2]]),
            ],
            AXIS_COLOURS[k].stroke_width(3),
        )?;
    }
    if at == 5 && px[5] != px[4] {
        area.draw(&Circle::new(px[5], 5, grey(30).filled()))
            .map_err(draw_err)?;
        text(area, "TCP", 18, (px[5].0 + 8, px[5].1 + 4))?;
    }
    text(
        area,
        &format!("t = {:.2} s   φ = {:+.3} rad", s.t, s.phi),
        20,
        (16, lay.arm.t + 4),
    )?;
    // Map cursor.
    let m = lay.map;
    let (cx, cy) = lay.map_px(s.t, s.phi);
    path(area, vec![(cx, m.t), (cx, m.b)], ORANGE.stroke_width(2))?;
    area.draw(&Circle::new((cx, cy), 7, ORANGE.stroke_width(3)))
        .map_err(draw_err)?;
    // Four-bar plane.
    let q: Vec<Px> = s.points[1..]
        .iter()
        .map(|p| {
            let (h, z) = plane_coords(w, *p);
            lay.plane_px(h, z)
        })
        .collect();
    area.draw(&DashedPathElement::new(
        vec![q[0], q[3]],
        6,
        5,
        grey(120).stroke_width(1),
    ))
    .map_err(draw_err)?;
    path(area, q.clone(), PALETTE[0].stroke_width(4))?;
    for (k, p) in q.iter().enumerate() {
        area.draw(&Circle::new(*p, 5, grey(30).filled()))
            .map_err(draw_err)?;
        text(area, ["S", "A", "E", "W"][k], 16, (p.0 + 7, p.1 - 20))?;
    }
    // Readouts.
    let tx = lay.text;
    let mut lines = vec![
        format!("sample {} / {}", i + 1, scene.samples.len()),
        format!("t = {:.3} s, φ = {:+.4} rad", s.t, s.phi),
    ];
    for j in [0usize, 4] {
        let end = (j + 4).min(7);
        let parts: Vec<String> = (j..end)
            .map(|k| format!("θ{} {:+.3}", k + 1, s.joints[k]))
            .collect();
        lines.push(parts.join("  "));
    }
    lines.push(format!("ω = {:.1} mm³", s.omega));
    lines.push(format!("σ_min(J) = {:.4}", s.sigma_min));
    lines.push(match (s.singular_phi, s.singular_distance) {
        (Some(p), Some(d)) => format!("nearest singular φ {p:+.3} rad (Δ {d:.3})"),
        _ => "no singular φ on this branch".to_string(),
    });
    if let Some(d) = &s.link_clearance {
        let least = (0..5).filter_map(|k| d[k].map(|x| (x, k))).fold(
            None::<(f64, usize)>,
            |b, x| match b {
                Some(b) if b.0 <= x.0 => Some(b),
                _ => Some(x),
            },
        );
        if let Some((x, k)) = least {
            let name = crate::collision::Link::ALL[k].name();
            lines.push(format!("least link clearance {x:.3} mm ({name})"));
        }
    }
    for (k, l) in lines.iter().enumerate() {
        text(area, l, 15, (tx.l, tx.t + 22 * k as i32))?;
    }
    Ok(())
}
