// The viewer `redres view` writes (inlined into view.html; no library, no URL).
// Reads the scene JSON embedded in <script id="redres-scene">: per sample the points
// O, S, A, E, W (mm), the frame-7 axes, θ1..θ7, ω, σ_min and the nearest singular φ; and
// the φ–ω map. On a robot with a base, a tool or a true chain, per sample also the world
// points O, S, A, E, W, TCP and the TCP frame, and the base frame; with a collision check
// the obstacles, link radii, min_clearance and per sample each link's clearance (and, when
// an obstacle moves, every obstacle where it is at the sample's time). It does
// no kinematics: it draws what the scene holds. Draws the arm in 3-D on a 2-D canvas
// (orthographic projection, orbit and zoom) with the obstacles and the link capsules
// coloured by clearance (colour bar in mm), the map with the chosen φ(t) and a cursor,
// and the readouts of the current sample. What the last drawing drew is kept in
// window.redresView.drawn (for the browser test).
"use strict";

(function () {
  const status = document.getElementById("status");

  function fail(msg) {
    status.textContent = "error: " + msg;
    status.className = "error";
    throw new Error("redres view: " + msg);
  }

  let scene;
  try {
    scene = JSON.parse(document.getElementById("redres-scene").textContent);
  } catch (e) {
    fail("no plan data embedded in this page (" + e.message + ")");
  }
  if (!scene || !Array.isArray(scene.samples) || scene.samples.length < 2 || !scene.map) {
    fail("no plan data embedded in this page");
  }

  const S = scene.samples;
  const N = S.length;
  // The points a sample is drawn with: O, S, A, E, W, TCP in the world (or, with the
  // model's frames, its points and W).
  const pts = (s) => s.world || s.points.concat([s.points[4]]);
  const col = scene.collision || null;
  const frames = scene.frames || null;
  const drawn = {};
  window.redresView = { scene: scene, drawn: drawn };
  // (project and the colours are added below, once defined.)
  const map = scene.map;
  const slider = document.getElementById("slider");
  const playBtn = document.getElementById("play");
  const speedSel = document.getElementById("speed");
  slider.max = String(N - 1);
  let cur = 0;

  const fmt = (x, d) => (x === null || x === undefined ? "none" : x.toFixed(d));
  const sign = (g) => (g > 0 ? "+1" : "−1");
  status.textContent = N + " samples, t = " + fmt(S[0].t, 2) + " … " + fmt(S[N - 1].t, 2) +
    " s, branch (" + scene.branch.map(sign).join(", ") + "), d1..d4 = " +
    scene.geometry.map((x) => +x.toFixed(3)).join(", ") + " mm" +
    (frames ? (frames.true_chain ? "; the calibrated robot's true chain" : "; base and tool frames") +
      " in the world" : "") +
    (col ? "; " + col.obstacles.length + " obstacles, min_clearance " + col.min_clearance + " mm" : "");
  if (col) {
    // Legend entries for the obstacles and the capsules.
    const lg = document.querySelector("#arm-panel .legend");
    const entry = (bg, text) => {
      const sw = document.createElement("span");
      sw.className = "sw box";
      sw.style.background = bg;
      lg.appendChild(sw);
      lg.appendChild(document.createTextNode(text));
    };
    entry("rgb(120, 96, 72)", "obstacle");
    entry("rgba(252, 141, 89, 0.8)", "link capsules, coloured by clearance (bar, mm)");
  }

  // ---------------------------------------------------------------- 3-D arm
  const arm = document.getElementById("arm");
  const ac = arm.getContext("2d");
  const view = { az: -0.9, el: 0.45, zoom: 1.0 };

  // Bounding box of every point along the path and of the obstacles: the camera's centre
  // and scale. Each point carries the radius of the solid around it (mm).
  const solid = [];
  for (const s of S) for (const p of pts(s)) solid.push([p, 0]);
  const shapeOf = (o) => { const k = Object.keys(o)[0]; return [k, o[k]]; };
  if (col) {
    // Moving obstacles: wherever a sample has them.
    const all = col.obstacles.concat(...S.map((s) => s.obstacles || []));
    for (const o of all) {
      const [k, g] = shapeOf(o);
      if (k === "Sphere") solid.push([g.center, g.radius]);
      else if (k === "Box") solid.push([g.center, Math.hypot(...g.half_extents)]);
      else if (k === "Capsule" || k === "Cylinder") { solid.push([g.a, g.radius]); solid.push([g.b, g.radius]); }
    }
  }
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const [p, r] of solid) {
    for (let k = 0; k < 3; k++) {
      lo[k] = Math.min(lo[k], p[k] - r);
      hi[k] = Math.max(hi[k], p[k] + r);
    }
  }
  const centre = [0, 1, 2].map((k) => 0.5 * (lo[k] + hi[k]));
  let radius = 1e-9;
  for (const [p, r] of solid) {
    radius = Math.max(radius, Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]) + r);
  }
  const grow = [0, 1, 2].map((k) => Math.max(0.1 * (hi[k] - lo[k]), 5));
  const blo = [0, 1, 2].map((k) => lo[k] - grow[k]);
  const bhi = [0, 1, 2].map((k) => hi[k] + grow[k]);
  // With a collision check the right strip holds the clearance colour bar.
  const viewW = () => (col ? arm.width - 90 : arm.width);
  const ground = Math.min(0, lo[2]);
  const gstep = 10;
  const gx0 = Math.floor(Math.min(lo[0], -gstep) / gstep) * gstep;
  const gx1 = Math.ceil(Math.max(hi[0], gstep) / gstep) * gstep;
  const gy0 = Math.floor(Math.min(lo[1], -gstep) / gstep) * gstep;
  const gy1 = Math.ceil(Math.max(hi[1], gstep) / gstep) * gstep;

  function project(p) {
    const ca = Math.cos(view.az), sa = Math.sin(view.az);
    const ce = Math.cos(view.el), se = Math.sin(view.el);
    const x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
    const sx = -sa * x + ca * y;
    const fwd = ca * x + sa * y;
    const sy = -se * fwd + ce * z;
    const scale = pxPerMm();
    return [viewW() / 2 + scale * sx, arm.height / 2 - scale * sy];
  }
  function pxPerMm() {
    return (view.zoom * 0.46 * Math.min(viewW(), arm.height)) / radius;
  }
  // A frame-0 point in the world (the base frame's pose).
  function toWorld(p) {
    if (!frames) return p;
    const [o, x, y, z] = frames.base;
    return [0, 1, 2].map((k) => o[k] + x[k] * p[0] + y[k] * p[1] + z[k] * p[2]);
  }

  // ------------------------------------------------ solids: outlines in the projection
  function hull(p) {
    p = p.slice().sort((a, b) => a[0] - b[0] || a[1] - b[1]);
    if (p.length < 3) return p;
    const cross = (o, a, b) => (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    const lower = [], upper = [];
    for (const q of p) {
      while (lower.length >= 2 && cross(lower[lower.length - 2], lower[lower.length - 1], q) <= 0) lower.pop();
      lower.push(q);
    }
    for (let i = p.length - 1; i >= 0; i--) {
      const q = p[i];
      while (upper.length >= 2 && cross(upper[upper.length - 2], upper[upper.length - 1], q) <= 0) upper.pop();
      upper.push(q);
    }
    lower.pop(); upper.pop();
    return lower.concat(upper);
  }
  const RIM = 48;
  function disc(c, r) {
    const out = [];
    for (let k = 0; k < RIM; k++) {
      const a = (2 * Math.PI * k) / RIM;
      out.push([c[0] + r * Math.cos(a), c[1] + r * Math.sin(a)]);
    }
    return out;
  }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const crs = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => { const n = Math.hypot(...a); return a.map((x) => x / n); };
  function rim(c, u, r) {
    const e1 = unit(crs(u, Math.abs(u[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0]));
    const e2 = crs(u, e1);
    const out = [];
    for (let k = 0; k < RIM; k++) {
      const a = (2 * Math.PI * k) / RIM, ca = Math.cos(a), sa = Math.sin(a);
      out.push([0, 1, 2].map((i) => c[i] + r * (ca * e1[i] + sa * e2[i])));
    }
    return out;
  }
  function capsuleOutline(a, b, r) {
    const rp = Math.max(r * pxPerMm(), 0.5);
    return hull(disc(project(a), rp).concat(disc(project(b), rp)));
  }
  // Rz(yaw)·Ry(pitch)·Rx(roll) applied to v.
  function rpyApply(rpy, v) {
    const [cr, sr, cp, sp, cy, sy] = [Math.cos(rpy[0]), Math.sin(rpy[0]), Math.cos(rpy[1]),
      Math.sin(rpy[1]), Math.cos(rpy[2]), Math.sin(rpy[2])];
    const x1 = [v[0], cr * v[1] - sr * v[2], sr * v[1] + cr * v[2]];
    const x2 = [cp * x1[0] + sp * x1[2], x1[1], -sp * x1[0] + cp * x1[2]];
    return [cy * x2[0] - sy * x2[1], sy * x2[0] + cy * x2[1], x2[2]];
  }
  function outline(o) {
    const [k, g] = shapeOf(o);
    if (k === "Sphere") return disc(project(g.center), g.radius * pxPerMm());
    if (k === "Capsule") return capsuleOutline(g.a, g.b, g.radius);
    if (k === "Box") {
      const c = [];
      for (let m = 0; m < 8; m++) {
        const h = g.half_extents;
        const v = rpyApply(g.rpy, [m & 1 ? h[0] : -h[0], m & 2 ? h[1] : -h[1], m & 4 ? h[2] : -h[2]]);
        c.push(project([g.center[0] + v[0], g.center[1] + v[1], g.center[2] + v[2]]));
      }
      return hull(c);
    }
    if (k === "Cylinder") {
      const u = unit(sub(g.b, g.a));
      return hull(rim(g.a, u, g.radius).concat(rim(g.b, u, g.radius)).map(project));
    }
    return null;
  }
  // A half-space's boundary plane within the box of everything drawn.
  function planePatch(g) {
    const corner = (m) => [m & 1 ? bhi[0] : blo[0], m & 2 ? bhi[1] : blo[1], m & 4 ? bhi[2] : blo[2]];
    const out = [];
    for (let a = 0; a < 8; a++) {
      for (const bit of [1, 2, 4]) {
        if (a & bit) continue;
        const p0 = corner(a), p1 = corner(a | bit);
        const s0 = dot(g.normal, sub(p0, g.point)), s1 = dot(g.normal, sub(p1, g.point));
        if (s0 === 0) out.push(project(p0));
        if (s0 !== 0 && s1 !== 0 && (s0 < 0) !== (s1 < 0)) {
          const f = s0 / (s0 - s1);
          out.push(project([0, 1, 2].map((i) => p0[i] + f * (p1[i] - p0[i]))));
        }
      }
    }
    return hull(out);
  }
  function fillPoly(ctx, poly, fill) {
    if (!poly || poly.length < 3) return;
    ctx.beginPath();
    poly.forEach((p, i) => (i === 0 ? ctx.moveTo(p[0], p[1]) : ctx.lineTo(p[0], p[1])));
    ctx.closePath();
    ctx.fillStyle = fill;
    ctx.fill();
    ctx.strokeStyle = "#3c3c3c";
    ctx.lineWidth = 1;
    ctx.stroke();
  }
  const OBSTACLE = [120, 96, 72];
  const UNCOLOURED = [170, 170, 170];
  // The clearance scale, low (red) to high (blue), as the GIF's.
  const RAMP = [[215, 48, 39], [252, 141, 89], [254, 224, 144], [145, 191, 219], [69, 117, 180]];
  function clearanceColour(d) {
    const [lo, hi] = col.scale;
    const f = Math.max(0, Math.min(1, (d - lo) / (hi - lo))) * (RAMP.length - 1);
    const i = Math.min(RAMP.length - 2, Math.floor(f));
    const w = f - i;
    return [0, 1, 2].map((k) => Math.round(RAMP[i][k] * (1 - w) + RAMP[i + 1][k] * w));
  }
  window.redresView.project = project;
  window.redresView.colours = { obstacle: OBSTACLE, uncoloured: UNCOLOURED, ramp: RAMP };
  const rgb = (c, a) => (a === undefined ? "rgb(" + c.join(",") + ")" : "rgba(" + c.join(",") + "," + a + ")");
  const LINKS = ["O-S", "S-A", "A-E", "E-W", "W-TCP"];
  function drawBar() {
    if (!col) return;
    const [lo, hi] = col.scale;
    const x0 = arm.width - 56, x1 = arm.width - 42, t = 70, b = arm.height - 60;
    line(ac, [[viewW(), 0], [viewW(), arm.height]], "#dddddd", 1);
    const yOf = (d) => b - ((d - lo) / (hi - lo)) * (b - t);
    for (let y = t; y < b; y++) {
      ac.fillStyle = rgb(clearanceColour(lo + ((b - y) / (b - t)) * (hi - lo)));
      ac.fillRect(x0, y, x1 - x0, 1);
    }
    ac.strokeStyle = "#000000";
    ac.lineWidth = 1;
    ac.strokeRect(x0, t, x1 - x0, b - t);
    ac.font = "12px sans-serif";
    ac.fillStyle = "#000000";
    ac.textAlign = "left";
    for (let k = 0; k <= 4; k++) {
      const d = lo + (k / 4) * (hi - lo);
      line(ac, [[x1, yOf(d)], [x1 + 4, yOf(d)]], "#000000", 1);
      ac.fillText(d.toFixed(1), x1 + 6, yOf(d) + 4);
    }
    const ym = yOf(col.min_clearance);
    line(ac, [[x0 - 6, ym], [x1, ym]], "#000000", 2);
    ac.textAlign = "right";
    ac.fillText("min", x0 - 8, ym + 4);
    ac.textAlign = "center";
    ac.fillText("link", (viewW() + arm.width) / 2, t - 36);
    ac.fillText("clearance", (viewW() + arm.width) / 2, t - 22);
    ac.fillText("(mm)", (viewW() + arm.width) / 2, t - 8);
    ac.textAlign = "left";
    drawn.bar = { x: x0, top: t, bottom: b, scale: [lo, hi] };
  }

  function line(ctx, pts, colour, width, dash) {
    ctx.beginPath();
    pts.forEach((p, i) => (i === 0 ? ctx.moveTo(p[0], p[1]) : ctx.lineTo(p[0], p[1])));
    ctx.strokeStyle = colour;
    ctx.lineWidth = width;
    ctx.setLineDash(dash || []);
    ctx.stroke();
    ctx.setLineDash([]);
  }

  function drawArm() {
    const s = S[cur];
    ac.fillStyle = "#ffffff";
    ac.fillRect(0, 0, arm.width, arm.height);
    // The 3-D drawing stays left of the colour bar's strip, whatever the orbit and zoom.
    ac.save();
    ac.beginPath();
    ac.rect(0, 0, viewW(), arm.height);
    ac.clip();
    // Ground grid (z = min(0, lowest point)) and base axes.
    for (let x = gx0; x <= gx1 + 1e-9; x += gstep) {
      line(ac, [project([x, gy0, ground]), project([x, gy1, ground])], "#e4e4e4", 1);
    }
    for (let y = gy0; y <= gy1 + 1e-9; y += gstep) {
      line(ac, [project([gx0, y, ground]), project([gx1, y, ground])], "#e4e4e4", 1);
    }
    const axes = [["x", [1, 0, 0], "#c62828"], ["y", [0, 1, 0], "#2e7d32"], ["z", [0, 0, 1], "#1565c0"]];
    ac.font = "13px sans-serif";
    for (const [name, d, col] of axes) {
      const e = [d[0] * 15, d[1] * 15, d[2] * 15];
      const q = project(e);
      line(ac, [project([0, 0, 0]), q], col, 2);
      ac.fillStyle = col;
      ac.fillText(name, q[0] + 3, q[1] - 3);
    }
    // Plane P of S, A, E, W: through the joint-1 axis and W (frame 0).
    const W = s.points[4];
    const r = Math.hypot(W[0], W[1]);
    if (r > 1e-9) {
      const u = [W[0] / r, W[1] / r];
      let h0 = 0, h1 = 0, v0 = ground, v1 = ground;
      for (const p of s.points) {
        const h = p[0] * u[0] + p[1] * u[1];
        h0 = Math.min(h0, h); h1 = Math.max(h1, h);
        v0 = Math.min(v0, p[2]); v1 = Math.max(v1, p[2]);
      }
      if (frames) v0 = s.points.reduce((z, p) => Math.min(z, p[2]), 0);
      h0 -= 5; h1 += 5; v1 += 5;
      const corner = (h, v) => project(toWorld([h * u[0], h * u[1], v]));
      const c = [corner(h0, v0), corner(h1, v0), corner(h1, v1), corner(h0, v1)];
      ac.beginPath();
      c.forEach((p, i) => (i === 0 ? ac.moveTo(p[0], p[1]) : ac.lineTo(p[0], p[1])));
      ac.closePath();
      ac.fillStyle = "rgba(0, 158, 115, 0.12)";
      ac.fill();
      ac.strokeStyle = "rgba(0, 158, 115, 0.5)";
      ac.lineWidth = 1;
      ac.stroke();
    }
    // The base frame at O, when the arm is drawn in the world.
    drawn.base = null;
    if (frames) {
      const [o, ...ax] = frames.base;
      ax.forEach((a, k) => line(ac, [project(o), project([o[0] + 12 * a[0], o[1] + 12 * a[1], o[2] + 12 * a[2]])],
        axes[k][2], 3));
      const q = project(o);
      ac.font = "13px sans-serif";
      ac.fillStyle = "#333333";
      ac.fillText("base", q[0] - 36, q[1] + 14);
      drawn.base = q;
    }
    // The obstacles (moving ones placed at this sample's time).
    drawn.obstacles = [];
    if (col) {
      for (const o of s.obstacles || col.obstacles) {
        const poly = outline(o);
        if (poly) fillPoly(ac, poly, rgb(OBSTACLE));
        else fillPoly(ac, planePatch(shapeOf(o)[1]), rgb(OBSTACLE, 0.2));
        drawn.obstacles.push(shapeOf(o)[0]);
      }
    }
    const D = pts(s);
    // The whole wrist path, and the path so far.
    line(ac, S.map((x) => project(pts(x)[4])), "#bbbbbb", 1.5);
    line(ac, S.slice(0, cur + 1).map((x) => project(pts(x)[4])), "#d55e00", 2.5);
    // Shadow of the links on the ground.
    line(ac, D.map((p) => project([p[0], p[1], ground])), "rgba(0, 0, 0, 0.18)", 4);
    // The link capsules, each in its clearance's colour.
    const P = D.map(project);
    drawn.capsules = [];
    if (col) {
      for (let k = 0; k < 5; k++) {
        const d = s.link_clearance ? s.link_clearance[k] : null;
        const c = d === null || d === undefined ? UNCOLOURED : clearanceColour(d);
        fillPoly(ac, capsuleOutline(D[k], D[k + 1], col.link_radii[k]), rgb(c, 0.8));
        drawn.capsules.push({ link: LINKS[k], clearance: d, rgb: c, a: P[k], b: P[k + 1],
          radius_px: col.link_radii[k] * pxPerMm() });
      }
    }
    // Links and joints.
    line(ac, P, "#0072b2", col ? 3 : 6);
    line(ac, [P[1], P[4]], "#888888", 1.5, [5, 4]);
    const names = ["O", "S", "A", "E", "W"];
    ac.font = "bold 15px sans-serif";
    P.slice(0, 5).forEach((p, i) => {
      ac.beginPath();
      ac.arc(p[0], p[1], i === 0 ? 4 : 6, 0, 2 * Math.PI);
      ac.fillStyle = "#222222";
      ac.fill();
      ac.fillStyle = "#111111";
      ac.fillText(names[i], p[0] + 8, p[1] - 8);
    });
    // The TCP (where it is not W) and its frame: x, y, z (frame 7 at W without a tool).
    const at = s.tcp_axes ? 5 : 4;
    const fr = s.tcp_axes || s.tool;
    drawn.points = D;
    const cols = ["#c62828", "#2e7d32", "#1565c0"];
    const O = D[at];
    for (let k = 0; k < 3; k++) {
      const a = fr[k];
      const L = k === 2 ? 10 : 6;
      line(ac, [P[at], project([O[0] + L * a[0], O[1] + L * a[1], O[2] + L * a[2]])], cols[k], 2.5);
    }
    drawn.tcp = null;
    if (at === 5 && Math.hypot(P[5][0] - P[4][0], P[5][1] - P[4][1]) > 0.5) {
      ac.beginPath();
      ac.arc(P[5][0], P[5][1], 5, 0, 2 * Math.PI);
      ac.fillStyle = "#222222";
      ac.fill();
      ac.fillText("TCP", P[5][0] + 8, P[5][1] + 16);
      drawn.tcp = P[5];
    }
    ac.restore();
    drawBar();
    ac.font = "13px sans-serif";
    ac.fillStyle = "#333333";
    ac.fillText("t = " + fmt(s.t, 2) + " s   φ = " + fmt(s.phi, 3) + " rad", 10, 18);
    ac.fillText("grid 10 mm on z = " + fmt(ground, 0) + " mm", 10, arm.height - 10);
  }

  // ---------------------------------------------------------------- φ–ω map
  const mc = document.getElementById("map");
  const mx = mc.getContext("2d");
  const box = { l: 62, r: mc.width - 96, t: 26, b: mc.height - 64 };
  const T0 = S[0].t, T1 = S[N - 1].t;
  const tx = (t) => box.l + ((t - T0) / (T1 - T0)) * (box.r - box.l);
  const py = (p) => box.b - ((p + Math.PI) / (2 * Math.PI)) * (box.b - box.t);

  // Viridis at 9 stops, linearly interpolated.
  const VIR = [[68, 1, 84], [71, 44, 122], [59, 81, 139], [44, 113, 142], [33, 144, 141],
    [39, 173, 129], [92, 200, 99], [170, 220, 50], [253, 231, 37]];
  function viridis(f) {
    const x = Math.max(0, Math.min(1, f)) * (VIR.length - 1);
    const i = Math.min(VIR.length - 2, Math.floor(x));
    const w = x - i;
    return [0, 1, 2].map((k) => Math.round(VIR[i][k] * (1 - w) + VIR[i + 1][k] * w));
  }

  const base = document.createElement("canvas");
  base.width = mc.width;
  base.height = mc.height;
  (function drawMapBase() {
    const g = base.getContext("2d");
    g.fillStyle = "#ffffff";
    g.fillRect(0, 0, base.width, base.height);
    const nc = map.times.length, nr = map.phis.length;
    const img = document.createElement("canvas");
    img.width = nc;
    img.height = nr;
    const ig = img.getContext("2d");
    const data = ig.createImageData(nc, nr);
    const wmax = map.omega_max > 0 ? map.omega_max : 1;
    for (let c = 0; c < nc; c++) {
      for (let r = 0; r < nr; r++) {
        const w = map.omega[c * nr + r];
        const rgb = w === null ? [230, 230, 230] : viridis(w / wmax);
        const o = 4 * ((nr - 1 - r) * nc + c);
        data.data[o] = rgb[0]; data.data[o + 1] = rgb[1]; data.data[o + 2] = rgb[2]; data.data[o + 3] = 255;
      }
    }
    ig.putImageData(data, 0, 0);
    g.imageSmoothingEnabled = false;
    g.drawImage(img, box.l, box.t, box.r - box.l, box.b - box.t);
    // Predicted singular φ of the branch.
    g.fillStyle = "#dc143c";
    for (const [t, p] of map.singular) {
      g.fillRect(tx(t) - 1.5, py(p) - 1.5, 3, 3);
    }
    // The chosen φ(t), broken where it wraps.
    const seg = [];
    let run = [];
    for (let i = 0; i < N; i++) {
      if (i > 0 && Math.abs(S[i].phi - S[i - 1].phi) > Math.PI) { seg.push(run); run = []; }
      run.push([tx(S[i].t), py(S[i].phi)]);
    }
    seg.push(run);
    for (const r of seg) { line(g, r, "#000000", 4); line(g, r, "#ffffff", 2); }
    // Frame, ticks, labels.
    g.strokeStyle = "#000000";
    g.lineWidth = 1;
    g.strokeRect(box.l, box.t, box.r - box.l, box.b - box.t);
    g.fillStyle = "#000000";
    g.font = "12px sans-serif";
    g.textAlign = "center";
    for (let k = 0; k <= 5; k++) {
      const t = T0 + (k / 5) * (T1 - T0);
      line(g, [[tx(t), box.b], [tx(t), box.b + 4]], "#000000", 1);
      g.fillText(t.toFixed(T1 - T0 >= 10 ? 0 : 1), tx(t), box.b + 16);
    }
    g.fillText("t (s)", (box.l + box.r) / 2, box.b + 32);
    g.textAlign = "right";
    for (let p = -3; p <= 3; p++) {
      line(g, [[box.l - 4, py(p)], [box.l, py(p)]], "#000000", 1);
      g.fillText(String(p), box.l - 7, py(p) + 4);
    }
    g.save();
    g.translate(16, (box.t + box.b) / 2);
    g.rotate(-Math.PI / 2);
    g.textAlign = "center";
    g.fillText("φ (rad)", 0, 0);
    g.restore();
    // Colour bar.
    const cx0 = box.r + 16, cx1 = box.r + 30;
    for (let y = box.t; y < box.b; y++) {
      const rgb = viridis((box.b - y) / (box.b - box.t));
      g.fillStyle = "rgb(" + rgb.join(",") + ")";
      g.fillRect(cx0, y, cx1 - cx0, 1);
    }
    g.strokeRect(cx0, box.t, cx1 - cx0, box.b - box.t);
    g.fillStyle = "#000000";
    g.textAlign = "left";
    for (let k = 0; k <= 4; k++) {
      const y = box.b - (k / 4) * (box.b - box.t);
      g.fillText(((k / 4) * wmax).toFixed(0), cx1 + 4, y + 4);
    }
    g.fillText("ω (mm³)", cx0 - 8, box.t - 10);
    const ly = box.b + 44;
    g.fillStyle = "#e6e6e6";
    g.fillRect(box.l, ly, 10, 10);
    g.strokeRect(box.l, ly, 10, 10);
    g.fillStyle = "#000000";
    g.fillText("no IK solution", box.l + 14, ly + 9);
    g.fillStyle = "#dc143c";
    g.fillRect(box.l + 120, ly + 2, 6, 6);
    g.fillStyle = "#000000";
    g.fillText("predicted singular φ", box.l + 130, ly + 9);
    line(g, [[box.l + 270, ly + 5], [box.l + 294, ly + 5]], "#000000", 4);
    line(g, [[box.l + 270, ly + 5], [box.l + 294, ly + 5]], "#ffffff", 2);
    g.fillStyle = "#000000";
    g.fillText("chosen φ(t)", box.l + 300, ly + 9);
  })();

  function drawMap() {
    const s = S[cur];
    mx.drawImage(base, 0, 0);
    line(mx, [[tx(s.t), box.t], [tx(s.t), box.b]], "#d55e00", 2);
    mx.beginPath();
    mx.arc(tx(s.t), py(s.phi), 6, 0, 2 * Math.PI);
    mx.strokeStyle = "#d55e00";
    mx.lineWidth = 3;
    mx.stroke();
  }

  // ---------------------------------------------------------------- readouts
  const tbody = document.querySelector("#readouts tbody");
  const rows = [];
  function addRow(key) {
    const tr = document.createElement("tr");
    const k = document.createElement("td");
    k.className = "k";
    k.textContent = key;
    const v = document.createElement("td");
    v.className = "v";
    tr.appendChild(k);
    tr.appendChild(v);
    tbody.appendChild(tr);
    rows.push(v);
  }
  ["sample", "t (s)", "φ (rad)"].forEach(addRow);
  for (let j = 1; j <= 7; j++) addRow("θ" + j + " (rad)");
  ["ω (mm³)", "σ_min(J)", "nearest singular φ (rad)", "distance to it (rad)"].forEach(addRow);
  if (frames) addRow("TCP x, y, z (mm, world)");
  if (col) LINKS.forEach((l) => addRow("clearance " + l + " (mm)"));

  function drawReadouts() {
    const s = S[cur];
    const v = [String(cur + 1) + " / " + N, fmt(s.t, 3), fmt(s.phi, 4)]
      .concat(s.joints.map((q) => fmt(q, 4)))
      .concat([fmt(s.omega, 2), fmt(s.sigma_min, 4), fmt(s.singular_phi, 4), fmt(s.singular_distance, 4)]);
    if (frames) v.push(pts(s)[5].map((x) => x.toFixed(3)).join(", "));
    if (col) {
      for (let k = 0; k < 5; k++) v.push(s.link_clearance ? fmt(s.link_clearance[k], 3) : "unknown");
    }
    v.forEach((x, i) => (rows[i].textContent = x));
  }

  function show(i) {
    cur = Math.max(0, Math.min(N - 1, i));
    slider.value = String(cur);
    drawArm();
    drawMap();
    drawReadouts();
  }

  // ---------------------------------------------------------------- interaction
  slider.addEventListener("input", () => show(Number(slider.value)));

  let playing = false, simT = 0, last = 0;
  function frame(now) {
    if (!playing) return;
    simT += ((now - last) / 1000) * Number(speedSel.value);
    last = now;
    let i = cur;
    while (i < N - 1 && S[i + 1].t <= simT) i++;
    show(i);
    if (i >= N - 1) { setPlaying(false); return; }
    requestAnimationFrame(frame);
  }
  function setPlaying(on) {
    playing = on;
    playBtn.textContent = on ? "pause" : "play";
    if (on) {
      if (cur >= N - 1) show(0);
      simT = S[cur].t;
      last = performance.now();
      requestAnimationFrame(frame);
    }
  }
  playBtn.addEventListener("click", () => setPlaying(!playing));

  let drag = null;
  arm.addEventListener("pointerdown", (e) => {
    drag = [e.clientX, e.clientY];
    arm.setPointerCapture(e.pointerId);
  });
  arm.addEventListener("pointermove", (e) => {
    if (!drag) return;
    view.az -= (e.clientX - drag[0]) * 0.01;
    view.el = Math.max(-1.5, Math.min(1.5, view.el + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    drawArm();
  });
  arm.addEventListener("pointerup", () => (drag = null));
  arm.addEventListener("wheel", (e) => {
    e.preventDefault();
    view.zoom = Math.max(0.2, Math.min(10, view.zoom * Math.exp(-e.deltaY * 0.001)));
    drawArm();
  }, { passive: false });

  show(0);
})();
