// The playground in a real browser: Debian's chromium, headless, on
// SwiftShader's WebGPU (`./scripts/test.sh` runs it under `xvfb-run -a`
// after building the page with `./scripts/playground.sh --out`).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import {
  open, newPage, frames, shot, lit, changed, bbox, iou, built, snowdrift, scratch, nativePicture, ROOT,
} from "./browser.mjs";

let env;
before(async () => {
  env = await open();
});
after(async () => {
  await env?.close();
});

const FOUNTAIN = "pipelines/fountain.ron";

async function editorText(page) {
  return page.evaluate(() => window.playground.editor().state.doc.toString());
}

/** Replaces the editor's whole text as typing would (one transaction). */
async function typeText(page, text) {
  await page.evaluate((t) => {
    const view = window.playground.editor();
    view.dispatch({ changes: { from: 0, to: view.state.doc.length, insert: t } });
  }, text);
}

test("the default effect runs: the canvas changes and its lit pixels are where the native picture's are", async () => {
  const page = await newPage(env.browser, env.url);
  assert.equal(await page.evaluate(() => window.playground.file), FOUNTAIN);
  assert.ok(await page.evaluate(() => window.playground.player !== null), "no WebGPU player was made");
  await frames(page, 30);
  const a = await shot(page);
  await new Promise((r) => setTimeout(r, 1000));
  await frames(page, 5);
  const b = await shot(page);
  const moving = changed(a, b);
  const litA = lit(a);
  if (litA.count === 0 && moving.count === 0) {
    const drawn = await page.evaluate(() => window.playground.frames);
    assert.fail(
      `the canvas captured blank after ${drawn} frames drawn: chromium needs every flag of WEBGPU_FLAGS ` +
        "(without them WebGPU computes but the canvas's shared image cannot be captured)",
    );
  }
  assert.ok(moving.count > 200, `two screenshots a second apart differ in only ${moving.count} pixels`);
  // Where the native renderer draws the same effect at the same size and
  // camera, moving particles included: the changing pixels lie there.
  const steps = await page.evaluate(() => window.playground.stats.steps);
  const native1 = nativePicture(FOUNTAIN, Math.max(steps - 30, 10), a.width, a.height);
  const native2 = nativePicture(FOUNTAIN, Math.max(steps, 40), a.width, a.height);
  const nativeMoving = bbox(changed(native1, native2));
  const pageMoving = bbox(moving);
  assert.ok(nativeMoving && pageMoving, "nothing moved");
  const overlap = iou(nativeMoving, pageMoving);
  assert.ok(overlap > 0.5, `the moving pixels' box ${JSON.stringify(pageMoving)} is not the native one's ${JSON.stringify(nativeMoving)} (IoU ${overlap.toFixed(2)})`);
  // The jet rises above the ground: lit pixels in the upper half of the box.
  assert.ok(pageMoving.y0 < 0.45, `nothing moves in the upper part of the picture: ${JSON.stringify(pageMoving)}`);
  assert.deepEqual(page.errors, []);
  await page.close();
});

// What "it runs" means for each shipped effect: after SETTLE_FRAMES, the
// canvas has lit pixels (brighter than the renderer's background, (5, 5,
// 10), by `lit`'s 60 summed over RGB), and a screenshot APART_FRAMES later
// differs from it in many pixels. Measured on SwiftShader, 640x441 canvas
// (the counts are printed each run): a blank canvas lights 0 pixels, and
// every effect paused (drawn, not stepped) changes 0. The dimmest effect is
// the fireworks (its first rockets climbing): about 200 lit and 380
// changed; the others light thousands (fountain 39k, comets 3.7k, sparks
// 5.3k; snow, welding and the statue fountain 69k to 165k, scenery
// included) and change 4.7k to 10k. So the minimums are a few dozen
// pixels: above what a blank or frozen canvas gives, about 5x below the
// fireworks. Frames, not seconds: a frame is one step of the effect. Frames
// are slow on SwiftShader (snow's about 3 s each here), so the waits are a
// few frames at a time, each well within a page call's timeout.
const SETTLE_FRAMES = 20;
const APART_FRAMES = 10;
const MIN_LIT = 40;
const MIN_MOVING = 80;
const MORE_TRIES = 2;

async function framesBy5(page, n) {
  for (let done = 0; done < n; done += 5) await frames(page, Math.min(5, n - done), 120_000);
}

test("every shipped effect runs in the browser, and the WGSL it shows is byte for byte what `snowdrift build` writes", async (t) => {
  const page = await newPage(env.browser, env.url);
  const examples = await page.$$eval("#examples option", (os) => os.map((o) => o.value));
  assert.ok(examples.length >= 7, `${examples}`);
  for (const file of examples) {
    await page.select("#examples", file);
    await page.waitForFunction((f) => window.playground.running?.file === f, { timeout: 30_000 }, file);
    // It runs: the browser's WGSL compiler took every module (a frame
    // fails with its message otherwise), and it draws something that moves.
    assert.equal(await page.evaluate(() => window.playground.report.start_error), null, file);
    await framesBy5(page, SETTLE_FRAMES);
    const a = await shot(page);
    // A slow effect (the smoke: soft, faint puffs drifting half a metre a
    // second) may change fewer pixels in APART_FRAMES than MIN_MOVING; it
    // gets up to MORE_TRIES further waits, each compared with `a` again. A
    // frozen picture changes 0 pixels however long it waits.
    let apart = 0;
    let b;
    let moving = 0;
    for (let tries = 0; tries <= MORE_TRIES && moving <= MIN_MOVING; tries++) {
      await framesBy5(page, APART_FRAMES);
      apart += APART_FRAMES;
      b = await shot(page);
      moving = changed(a, b).count;
    }
    const litA = lit(a).count;
    const litB = lit(b).count;
    t.diagnostic(`${file}: ${litA} then ${litB} lit pixels of ${a.width * a.height}, ${moving} changed in ${apart} frames`);
    assert.ok(Math.min(litA, litB) > MIN_LIT, `${file}: only ${litA} then ${litB} lit pixels: the canvas is (nearly) blank`);
    assert.ok(moving > MIN_MOVING, `${file}: two screenshots ${apart} frames apart differ in only ${moving} pixels: the picture is frozen`);
    const shown = {};
    const names = await page.$$eval("#wgsl-files option", (os) => os.map((o) => o.value));
    for (const name of names) {
      await page.select("#wgsl-files", name);
      shown[name] = await page.$eval("#wgsl", (e) => e.textContent);
    }
    const native = built(file);
    const nativeWgsl = Object.keys(native).filter((n) => n.endsWith(".wgsl")).sort();
    assert.deepEqual(Object.keys(shown).sort(), nativeWgsl, `${file}: the passes differ`);
    for (const name of nativeWgsl) assert.ok(shown[name] === native[name], `${file}: ${name} differs from snowdrift build's`);
    // The summary line is `snowdrift check`'s.
    const summary = await page.$eval("#summary", (e) => e.textContent);
    assert.equal(summary, snowdrift(["check", file]).stdout, `${file}: the summary differs`);
  }
  assert.deepEqual(page.errors, []);
  await page.close();
});

// The page's count is the window's and `--stats`' (`Simulation::live`):
// every system's live particles as of the newest step read back, which
// after S steps is step S - 3 (each step decides with the readback of the
// step two before it, taken in exactly then).
const THREE = "tests/effects/three_systems.ron";
const READBACK_DELAY = 2;

test("the page counts the particles of every system, as `snowdrift run --stats` does", async () => {
  const page = await newPage(env.browser, env.url);
  await frames(page, 2);
  await typeText(page, readFileSync(join(ROOT, THREE), "utf8"));
  await page.waitForFunction(
    () => window.playground.running?.text.includes('"three systems"') && window.playground.stats?.steps >= 40,
    { timeout: 240_000 },
  );
  await page.click("#pause");
  await frames(page, 3);
  const { steps, live } = await page.evaluate(() => window.playground.stats);
  await frames(page, 2);
  assert.equal(await page.evaluate(() => window.playground.stats.steps), steps, "paused, yet it stepped");
  const newest = steps - 1 - READBACK_DELAY;
  const r = snowdrift(["run", THREE, "--frames", String(steps), "--stats"]);
  assert.equal(r.status, 0, r.stderr);
  const rows = r.stdout.trim().split("\n").map((l) => l.split(","));
  const [header] = rows;
  const all = rows.find((row) => row[0] === "all" && row[header.indexOf("frame")] === String(newest));
  assert.ok(all, `no \`all\` row for frame ${newest}`);
  const perSystem = rows.filter((row) => row[0] !== "all" && row[header.indexOf("frame")] === String(newest));
  assert.equal(perSystem.length, 3, "a row per system");
  const sum = perSystem.reduce((n, row) => n + Number(row[header.indexOf("live")]), 0);
  assert.ok(perSystem.every((row) => Number(row[header.indexOf("live")]) > 0), JSON.stringify(perSystem));
  assert.equal(Number(all[header.indexOf("live")]), sum, "the `all` row is the sum of the systems'");
  assert.equal(live, sum, `the page's count after ${steps} steps`);
  assert.deepEqual(page.errors, []);
  await page.close();
});

// How long the diagnostic takes is not asserted (it varies with the machine);
// web/bench.mjs measures the compile behind it.
test("a broken edit shows `snowdrift check`'s diagnostic and the effect keeps running; fixing it restarts", async () => {
  const page = await newPage(env.browser, env.url);
  await frames(page, 20);
  const good = await editorText(page);
  const broken = good.replace("Drag(0.1)", 'Drag("slow")');
  assert.notEqual(broken, good);
  await typeText(page, broken);
  await page.waitForFunction(() => document.querySelector("#diagnostics").textContent.length > 0, { timeout: 5000 });
  const shown = await page.$eval("#diagnostics", (e) => e.textContent);
  const dir = scratch("check");
  const native = snowdrift(["check", FOUNTAIN], { cwd: dir, file: FOUNTAIN, text: broken });
  assert.equal(native.status, 1);
  assert.equal(shown, native.stderr);
  const [, line, col] = native.stderr.match(/^pipelines\/fountain\.ron:(\d+):(\d+): error:/);
  // The editor marks the place: CodeMirror's error range on that line.
  const marked = await page.evaluate(() => {
    const r = document.querySelector(".cm-lintRange-error");
    if (!r) return null;
    const view = window.playground.editor();
    const pos = view.posAtDOM(r);
    const l = view.state.doc.lineAt(pos);
    return { line: l.number, col: pos - l.from + 1 };
  });
  assert.deepEqual(marked, { line: Number(line), col: Number(col) });
  // The last good effect keeps running.
  const before = await page.evaluate(() => window.playground.stats.steps);
  await frames(page, 10);
  const later = await page.evaluate(() => window.playground.stats.steps);
  assert.ok(later > before, `steps ${before} then ${later}: the effect stopped`);
  const status = await page.$eval("#status", (e) => e.textContent);
  assert.match(status, /keeps running/);
  // Fixing it restarts the effect: the step count starts again.
  await typeText(page, good);
  await page.waitForFunction(() => document.querySelector("#diagnostics").textContent === "", { timeout: 5000 });
  await frames(page, 3);
  const restarted = await page.evaluate(() => window.playground.stats.steps);
  assert.ok(restarted < later, `steps ${later} then ${restarted}: the fixed effect did not restart`);
  assert.equal(await page.$eval("#status", (e) => e.textContent), "running");
  assert.deepEqual(page.errors, []);
  await page.close();
});

test("moving a parameter control changes the picture: more drops per second light more pixels", async () => {
  const page = await newPage(env.browser, env.url);
  // The rate slider, then its two ends: 0 drops per second, then twice the file's.
  const setRate = (v) =>
    page.evaluate((v) => {
      const s = document.querySelector('#params [data-param="rate"] input[type=range]');
      s.value = v;
      s.dispatchEvent(new Event("input"));
      return Number(s.max);
    }, v);
  const max = await setRate(0);
  assert.ok(max > 12000, `the rate slider ends at ${max}`);
  await page.evaluate(() => window.playground.player.restart());
  await frames(page, 40);
  const none = lit(await shot(page)).count;
  await setRate(max);
  await frames(page, 40);
  const many = lit(await shot(page)).count;
  assert.ok(many > none + 500, `lit pixels: ${none} at rate 0, ${many} at rate ${max}`);
  assert.deepEqual(page.errors, []);
  await page.close();
});

test("a share link opened in a fresh page gives back the same text", async () => {
  const page = await newPage(env.browser, env.url);
  const text = `// shared: é, 🎆, "quotes" and \\ backslashes\n${await editorText(page)}`;
  await typeText(page, text);
  await page.click("#share");
  await page.waitForFunction(() => document.querySelector("#share-url").value.includes("#"), { timeout: 5000 });
  const link = await page.$eval("#share-url", (e) => e.value);
  assert.ok(link.length < text.length, `the link (${link.length} characters) is not compressed`);
  await page.close();
  const fresh = await newPage(env.browser, link);
  assert.equal(await editorText(fresh), text);
  assert.equal(await fresh.evaluate(() => window.playground.file), FOUNTAIN);
  assert.deepEqual(fresh.errors, []);
  await fresh.close();
});

test("a browser without WebGPU shows the message, not an exception, and still checks the effect", async () => {
  const page = await newPage(env.browser, env.url, {
    beforeLoad: () => {
      delete Navigator.prototype.gpu;
    },
  });
  assert.equal(await page.evaluate(() => "gpu" in navigator), false);
  assert.equal(await page.$eval("#no-webgpu", (e) => e.hidden), false);
  const message = await page.$eval("#no-webgpu", (e) => e.innerText);
  assert.match(message, /no WebGPU/);
  assert.match(message, /Chrome/);
  assert.match(await page.$eval("#status", (e) => e.textContent), /no WebGPU/);
  assert.ok((await page.$eval("#summary", (e) => e.textContent)).startsWith("fountain:"));
  assert.deepEqual(page.errors, []);
  await page.close();
});
