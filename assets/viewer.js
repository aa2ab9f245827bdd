// The viewer `redres view` writes (inlined into view.html; no library, no URL).
// Reads the scene JSON embedded in <script id="redres-scene">: per sample the points
// O, S, A, E, W (mm), the frame-7 axes, θ1..θ7, ω, σ_min and the nearest singular φ; and
// the φ–ω map. Draws the arm in 3-D on a 2-D canvas (orthographic projection, orbit and
// zoom), the map with the chosen φ(t) and a cursor, and the readouts of the current sample.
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
    scene.geometry.join(", ") + " mm";

  // ---------------------------------------------------------------- 3-D arm
  const arm = document.getElementById("arm");
  const ac = arm.getContext("2d");
  const view = { az: -0.9, el: 0.45, zoom: 1.0 };

  // Bounding box of every point along the path: the camera's centre and scale.
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const s of S) {
    for (const p of s.points) {
      for (let k = 0; k < 3; k++) {
        lo[k] = Math.min(lo[k], p[k]);
        hi[k] = Math.max(hi[k], p[k]);
      }
    }
  }
  const centre = [0, 1, 2].map((k) => 0.5 * (lo[k] + hi[k]));
  let radius = 1e-9;
  for (const s of S) {
    for (const p of s.points) {
      radius = Math.max(radius, Math.hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]));
    }
  }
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
    const scale = (view.zoom * 0.46 * Math.min(arm.width, arm.height)) / radius;
    return [arm.width / 2 + scale * sx, arm.height / 2 - scale * sy];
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
    // Plane P of S, A, E, W: through the joint-1 axis and W.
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
      h0 -= 5; h1 += 5; v1 += 5;
      const corner = (h, v) => project([h * u[0], h * u[1], v]);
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
    // The whole wrist path, and the path so far.
    line(ac, S.map((x) => project(x.points[4])), "#bbbbbb", 1.5);
    line(ac, S.slice(0, cur + 1).map((x) => project(x.points[4])), "#d55e00", 2.5);
    // Shadow of the links on the ground.
    line(ac, s.points.map((p) => project([p[0], p[1], ground])), "rgba(0, 0, 0, 0.18)", 4);
    // Links and joints.
    const P = s.points.map(project);
    line(ac, P, "#0072b2", 6);
    line(ac, [P[1], P[4]], "#888888", 1.5, [5, 4]);
    const names = ["O", "S", "A", "E", "W"];
    ac.font = "bold 15px sans-serif";
    P.forEach((p, i) => {
      ac.beginPath();
      ac.arc(p[0], p[1], i === 0 ? 4 : 6, 0, 2 * Math.PI);
      ac.fillStyle = "#222222";
      ac.fill();
      ac.fillStyle = "#111111";
      ac.fillText(names[i], p[0] + 8, p[1] - 8);
    });
    // Frame 7 at W: x, y, z (the approach).
    const cols = ["#c62828", "#2e7d32", "#1565c0"];
    for (let k = 0; k < 3; k++) {
      const a = s.tool[k];
      const L = k === 2 ? 10 : 6;
      line(ac, [P[4], project([W[0] + L * a[0], W[1] + L * a[1], W[2] + L * a[2]])], cols[k], 2.5);
    }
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

  function drawReadouts() {
    const s = S[cur];
    const v = [String(cur + 1) + " / " + N, fmt(s.t, 3), fmt(s.phi, 4)]
      .concat(s.joints.map((q) => fmt(q, 4)))
      .concat([fmt(s.omega, 2), fmt(s.sigma_min, 4), fmt(s.singular_phi, 4), fmt(s.singular_distance, 4)]);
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
