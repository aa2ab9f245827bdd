// Load a `redres view` page in Debian's headless chromium with the network blocked and
// check it: no console error, no network request, drawn canvases, and a slider that
// changes the readouts and the drawn arm. A scene with a collision check must show its
// obstacles (the obstacle colour at their centres), five link capsules in the colours of
// their clearances, and the colour bar; a scene drawn in the world (base, tool or true
// chain) its base frame, its TCP, and exactly the scene's world points.
//
//   node check_view.mjs VIEW_HTML [SCREENSHOT_PNG]
//
// The browser is `which chromium` (never downloaded). Any failure, a failed browser start
// included, exits 1 with a line saying what failed.
import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { pathToFileURL } from "node:url";

const [htmlArg, shotArg] = process.argv.slice(2);
if (!htmlArg) {
  console.error("usage: node check_view.mjs VIEW_HTML [SCREENSHOT_PNG]");
  process.exit(2);
}
const pageUrl = pathToFileURL(path.resolve(htmlArg)).href;

function die(msg) {
  console.error("FAIL: " + msg);
  process.exit(1);
}

let exe;
try {
  exe = execFileSync("which", ["chromium"], { encoding: "utf8" }).trim();
} catch {
  die("chromium not found on PATH (apt-get install chromium; see .ci/view.sh)");
}
if (!exe) die("chromium not found on PATH");

const profile = fs.mkdtempSync(path.join(os.tmpdir(), "redres-view-chromium-"));
let context;
try {
  context = await chromium.launchPersistentContext(profile, {
    executablePath: exe,
    headless: true,
    offline: true,
    viewport: { width: 1400, height: 900 },
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
} catch (e) {
  fs.rmSync(profile, { recursive: true, force: true });
  die("the browser did not start: " + String(e.message).split("\n")[0]);
}

const errors = [];
const requests = [];
let failed = null;
try {
  // Every request but the page itself is counted and aborted.
  await context.route("**/*", (route) => {
    const url = route.request().url();
    if (url === pageUrl) return route.continue();
    requests.push(url);
    return route.abort();
  });
  context.on("request", (r) => {
    if (r.url() !== pageUrl && !requests.includes(r.url())) requests.push(r.url());
  });
  const page = context.pages()[0] || (await context.newPage());
  page.on("console", (m) => {
    if (m.type() === "error") errors.push("console: " + m.text());
  });
  page.on("pageerror", (e) => errors.push("page error: " + e.message));
  await page.goto(pageUrl, { waitUntil: "load" });
  await page.waitForTimeout(300);

  const check = (ok, msg) => {
    if (!ok) throw new Error(msg);
    console.log("ok: " + msg);
  };
  check(errors.length === 0, "no console error (" + (errors.join("; ") || "none") + ")");

  // Canvases: pixels other than the background (the top-left pixel).
  const drawn = await page.evaluate(() =>
    ["arm", "map"].map((id) => {
      const c = document.getElementById(id);
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i] !== d[0] || d[i + 1] !== d[1] || d[i + 2] !== d[2]) n++;
      }
      return [id, n, c.width * c.height];
    })
  );
  for (const [id, n, total] of drawn) {
    check(n > total / 100, `canvas #${id}: ${n} of ${total} pixels differ from the background`);
  }

  // What the page drew at sample 0 (window.redresView.drawn) against its scene, and the
  // pixels: obstacles, link capsules coloured by clearance, base and TCP.
  const geo = await page.evaluate(() => {
    const v = window.redresView;
    const c = document.getElementById("arm");
    const g = c.getContext("2d");
    const px = (p) => Array.from(g.getImageData(Math.round(p[0]), Math.round(p[1]), 1, 1).data.slice(0, 3));
    const d = v.drawn, sc = v.scene, s0 = sc.samples[0];
    const out = { collision: !!sc.collision, frames: !!sc.frames };
    if (sc.collision) {
      const all = g.getImageData(0, 0, c.width, c.height).data;
      const ob = v.colours.obstacle;
      let n = 0;
      for (let i = 0; i < all.length; i += 4) if (all[i] === ob[0] && all[i + 1] === ob[1] && all[i + 2] === ob[2]) n++;
      out.obstacles = [d.obstacles.length, sc.collision.obstacles.length, n];
      out.centres = sc.collision.obstacles.map((o) => {
        const g2 = o[Object.keys(o)[0]];
        return g2.center ? px(v.project(g2.center)) : null;
      });
      out.obstacleColour = ob;
      out.capsules = d.capsules.map((k) => {
        // Inside the capsule, off its centre line: the fill (alpha 0.8) over what is behind.
        const dx = k.b[0] - k.a[0], dy = k.b[1] - k.a[1], l = Math.hypot(dx, dy) || 1;
        const off = 0.6 * k.radius_px;
        const m = [(k.a[0] + k.b[0]) / 2 - (dy / l) * off, (k.a[1] + k.b[1]) / 2 + (dx / l) * off];
        return { link: k.link, clearance: k.clearance, rgb: k.rgb, radius_px: k.radius_px, pixel: px(m),
          want: s0.link_clearance ? s0.link_clearance[d.capsules.indexOf(k)] : null };
      });
      out.bar = d.bar || null;
    }
    if (sc.frames) {
      out.base = d.base;
      out.tcp = d.tcp;
      out.tcpPixel = d.tcp ? px(d.tcp) : null;
      out.same = JSON.stringify(d.points) === JSON.stringify(s0.world);
      out.tcpDistinct = Math.hypot(...[0, 1, 2].map((k) => s0.world[5][k] - s0.world[4][k])) > 0.5;
    }
    return out;
  });
  if (geo.collision) {
    const [drawnN, want, n] = geo.obstacles;
    check(drawnN === want && want > 0, `${drawnN} of ${want} obstacles drawn`);
    check(n > 20, `${n} pixels of the obstacle colour (${geo.obstacleColour.join(", ")})`);
    const hit = geo.centres.filter((p) => p && p.every((x, i) => x === geo.obstacleColour[i])).length;
    check(hit > 0, `obstacle colour at ${hit} of ${geo.centres.filter((p) => p).length} projected obstacle centres`);
    check(geo.capsules.length === 5, "5 link capsules drawn: " +
      geo.capsules.map((k) => k.link + " " + (k.clearance === null ? "?" : k.clearance.toFixed(2)) + " mm").join(", "));
    const known = geo.capsules.filter((k) => k.clearance !== null);
    check(known.every((k) => k.clearance === k.want), "each capsule's clearance is its sample's link clearance");
    // Colour order: a smaller clearance is redder (R − B of the scale decreases).
    const byD = known.slice().sort((a, b) => a.clearance - b.clearance);
    const rb = byD.map((k) => k.rgb[0] - k.rgb[2]);
    check(rb.every((x, i) => i === 0 || x <= rb[i - 1]), "capsules redder where the clearance is smaller (R−B " + rb.join(", ") + ")");
    const near = geo.capsules.filter((k) => k.radius_px >= 4).filter((k) => {
      const want = k.rgb.map((c) => 0.8 * c + 0.2 * 255);
      return Math.hypot(...k.pixel.map((x, i) => x - want[i])) < 45;
    });
    check(near.length >= 3, `${near.length} of 5 capsules show their colour inside (${geo.capsules.map((k) => k.pixel.join("/")).join("; ")})`);
    if (known.length > 0) check(geo.bar !== null, "the clearance colour bar is drawn (mm)");
  }
  if (geo.frames) {
    check(geo.base !== null, "the base frame is drawn at O (" + (geo.base || []).map((x) => x.toFixed(0)).join(", ") + ")");
    check(geo.same, "the drawn points are the scene's world points O, S, A, E, W, TCP");
    if (geo.tcpDistinct) {
      check(geo.tcp !== null && geo.tcpPixel.every((x) => x < 90), "the TCP is drawn (pixel " + (geo.tcpPixel || []).join(", ") + ")");
    }
  }

  const readouts = () => page.locator("#readouts").innerText();
  const armShot = () => page.locator("#arm").screenshot();
  const r0 = await readouts();
  const s0 = await armShot();
  // Move the slider as a user would: focus it and press End (last sample).
  await page.locator("#slider").focus();
  await page.keyboard.press("End");
  await page.waitForTimeout(200);
  const r1 = await readouts();
  const s1 = await armShot();
  const value = await page.locator("#slider").inputValue();
  const max = await page.locator("#slider").getAttribute("max");
  check(value === max && Number(max) > 0, `slider moved to the last sample (${value} of ${max})`);
  check(r0 !== r1, "the readouts changed:\n  before: " + r0.split("\n").slice(0, 3).join(" | ") +
    "\n  after:  " + r1.split("\n").slice(0, 3).join(" | "));
  check(!s0.equals(s1), `the drawn arm changed (${s0.length} / ${s1.length} byte screenshots differ)`);
  // Orbit (drag) and zoom (wheel) redraw the arm.
  const box = await page.locator("#arm").boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 80, box.y + box.height / 2 + 30, { steps: 5 });
  await page.mouse.up();
  const s2 = await armShot();
  check(!s2.equals(s1), "dragging the arm view orbits it");
  await page.mouse.wheel(0, -400);
  await page.waitForTimeout(100);
  const s3 = await armShot();
  check(!s3.equals(s2), "the wheel zooms the arm view");
  // Play from the start at 10x: the slider advances by itself; pause stops it.
  await page.locator("#speed").selectOption("10");
  await page.locator("#slider").focus();
  await page.keyboard.press("Home");
  await page.locator("#play").click();
  await page.waitForTimeout(600);
  await page.locator("#play").click();
  const played = Number(await page.locator("#slider").inputValue());
  check(played > 0 && played < Number(max), `play advanced the slider to sample ${played}`);
  // Half way, for the screenshot.
  await page.locator("#slider").evaluate((el) => {
    el.value = String(Math.round(Number(el.max) / 2));
    el.dispatchEvent(new Event("input"));
  });
  await page.waitForTimeout(200);
  check(errors.length === 0, "still no console error after the slider moved");
  check(requests.length === 0, "no network request (" + (requests.join(", ") || "none") + ")");
  if (shotArg) {
    await page.screenshot({ path: shotArg, fullPage: true });
    console.log("ok: screenshot " + shotArg);
  }
} catch (e) {
  failed = e.message;
} finally {
  await context.close();
  fs.rmSync(profile, { recursive: true, force: true });
}
if (failed) die(failed + (errors.length ? " [errors: " + errors.join("; ") + "]" : ""));
console.log("view check passed: " + htmlArg);
