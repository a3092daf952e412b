// The viewer in a real browser: starts `sprung serve` on a free port, drives Debian's
// Chromium through playwright-core, and checks what a person would see and do.
//
// Usage: node web/tests/viewer.mjs [SPRUNG_BINARY] (default target/debug/sprung), from
// anywhere; writes web/tests/out/viewer.png. CHROMIUM overrides the browser's path.

import { spawn } from "node:child_process";
import { mkdirSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const root = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
const binary = resolve(process.argv[2] ?? join(root, "target/debug/sprung"));
const outDir = join(root, "web/tests/out");
mkdirSync(outDir, { recursive: true });

let passed = 0;
let failed = 0;
function check(name, ok, detail = "") {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? `: ${detail}` : ""}`);
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// The server, on a free port; its first line names the address.
const server = spawn(binary, ["serve", "scenes/cloth.toml", "--port", "0"], {
  cwd: root,
  stdio: ["ignore", "pipe", "inherit"],
});
const url = await new Promise((res, rej) => {
  let out = "";
  const timer = setTimeout(() => rej(new Error(`no address from sprung serve: ${out}`)), 20000);
  server.stdout.on("data", (d) => {
    out += d;
    const m = out.match(/http:\/\/[0-9.:]+\//);
    if (m) {
      clearTimeout(timer);
      res(m[0]);
    }
  });
  server.on("exit", (code) => rej(new Error(`sprung serve exited with ${code}: ${out}`)));
});

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist"],
});
let exitCode = 1;
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  await page.goto(url);
  const status = () => page.evaluate(() => ({ ...window.sprung.status }));
  const until = async (what, pred, ms = 10000) => {
    const end = Date.now() + ms;
    for (;;) {
      const s = await status();
      if (pred(s)) return s;
      if (Date.now() > end) throw new Error(`timed out waiting for ${what}: ${JSON.stringify(s)}`);
      await sleep(100);
    }
  };
  // The pictures are for a person to look at, not checks: a software renderer on a busy
  // machine may not finish one in time, which is said and does not fail the test.
  const shot = async (name) => {
    try {
      await page.screenshot({ path: join(outDir, name), timeout: 60000 });
    } catch (e) {
      console.log(`note: no ${name}: ${e.message.split("\n")[0]}`);
    }
  };
  await until("frames", (s) => s.frames > 10);

  // The frame counter on the page advances (it is redrawn with the picture, which a
  // software renderer on a busy machine may draw slowly: wait up to 10 s).
  const f0 = Number(await page.textContent("#frame"));
  let f1 = f0;
  for (let k = 0; k < 100 && f1 <= f0; k++) {
    await sleep(100);
    f1 = Number(await page.textContent("#frame"));
  }
  check("the frame counter advances", f1 > f0, `${f0} then ${f1}`);

  // The canvas is not blank: a good part of it differs from the background.
  const drawn = await page.evaluate(() => {
    const src = document.getElementById("view");
    const c = document.createElement("canvas");
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext("2d");
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let differ = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - 0x1d) + Math.abs(d[i + 1] - 0x23) + Math.abs(d[i + 2] - 0x30) > 40) differ++;
    }
    return differ / (d.length / 4);
  });
  check("the canvas shows the cloth", drawn > 0.02, `${(100 * drawn).toFixed(1)} % of pixels drawn`);

  // Let the cloth hang, then take the picture a newcomer sees.
  await sleep(1500);
  await shot("viewer.png");

  // Dragging a particle pulls it to the pointer. The last particle (a free corner) is
  // picked while paused, so that it is where the page says; then the simulation runs
  // (space) while the pointer is held 120 px right of and 120 px above where it was.
  await page.click("#play");
  await until("the pause", (s) => (s.flags & 1) !== 0);
  await sleep(300);
  const n = (await page.evaluate(() => window.sprung.positions().length)) / 3;
  const i = n - 1;
  const [sx, sy] = await page.evaluate((i) => window.sprung.project(i), i);
  const before = await page.evaluate((i) => window.sprung.positions().slice(3 * i, 3 * i + 3), i);
  await page.mouse.move(sx, sy);
  await page.mouse.down();
  for (let k = 1; k <= 12; k++) {
    await page.mouse.move(sx + 10 * k, sy - 10 * k);
    await sleep(20);
  }
  await page.keyboard.press(" ");
  await until("the run", (s) => (s.flags & 1) === 0);
  // Looked for once frames flow again (a paused server sends few), the pointer still held.
  const dragFlag = await until("the dragging flag", (s) => (s.flags & 8) !== 0, 5000).then(() => true, () => false);
  const [tx, ty] = [sx + 120, sy - 120];
  let onScreen = Infinity;
  let after = before;
  for (let k = 0; k < 50 && onScreen > 40; k++) {
    await sleep(100);
    const [ex, ey] = await page.evaluate((i) => window.sprung.project(i), i);
    onScreen = Math.hypot(ex - tx, ey - ty);
    after = await page.evaluate((i) => window.sprung.positions().slice(3 * i, 3 * i + 3), i);
  }
  await page.mouse.up();
  const moved = Math.hypot(after[0] - before[0], after[1] - before[1], after[2] - before[2]);
  check("dragging sets the flag", dragFlag);
  check(
    "dragging a particle moves it to the pointer",
    moved > 0.1 && onScreen < 60,
    `moved ${moved.toFixed(3)} m; ${onScreen.toFixed(0)} px from the pointer (started 170 px away)`,
  );
  await until("the drag to end", (s) => (s.flags & 8) === 0, 3000);

  // An explosion: a double click on the cloth puts energy in at once.
  const injected = async () => page.evaluate(() => {
    const s = window.sprung;
    return s.energy("injected");
  });
  const [cx, cy] = await page.evaluate((i) => window.sprung.project(i), Math.floor(n / 2));
  const inj0 = await injected();
  await page.mouse.dblclick(cx, cy);
  await sleep(600);
  const inj1 = await injected();
  check("a double click sets off an explosion", inj1 - inj0 > 0.05, `injected ${inj0.toFixed(4)} J then ${inj1.toFixed(4)} J`);

  // Switching the integrator rebuilds the world with it.
  await page.selectOption("#integrator", "rk4");
  const s = await until("rk4", (s) => s.integrator === "rk4");
  await sleep(700);
  const s2 = await status();
  check(
    "switching the integrator works",
    s2.integrator === "rk4" && s2.frames > s.frames + 3 && s2.steps > 0,
    `${s2.integrator}, ${s2.frames - s.frames} frames in 0.7 s, ${s2.steps} steps since the switch`,
  );

  // Forward Euler at a large dt blows up: the warning shows.
  await page.selectOption("#integrator", "euler");
  await until("euler", (s) => s.integrator === "euler");
  await page.fill("#dt", "0.004");
  await page.dispatchEvent("#dt", "change");
  const blown = await until("the blow-up at dt 0.004", (s) => s.unstableDt === 0.004, 10000).then(
    (s) => s.unstable,
    () => "",
  );
  const warning = blown !== "" && (await page.isVisible("#warning"));
  check("a blow-up shows the warning", warning, blown);
  if (warning) await shot("blowup.png");
  // Reset goes back to the scene file's own settings, and it runs again.
  await page.click("#warning-reset");
  const r = await until("the reset", (s) => s.unstable === "" && s.integrator === "symplectic_euler", 5000);
  await sleep(500);
  const r2 = await status();
  check("reset recovers", r2.frame > r.frame && (r2.flags & 2) === 0, `frames ${r.frame} then ${r2.frame}`);
  check("no error on the page", pageErrors.length === 0, pageErrors.join("; "));
  exitCode = failed === 0 ? 0 : 1;
} catch (e) {
  console.log(`FAIL ${e.message}`);
  failed++;
} finally {
  await browser.close();
  server.kill("SIGTERM");
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(exitCode);
