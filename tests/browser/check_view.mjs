// Load a `redres view` page in Debian's headless chromium with the network blocked and
// check it: no console error, no network request, drawn canvases, and a slider that
// changes the readouts and the drawn arm.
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
