// The playground in a real browser: Debian's chromium, headless, on
// SwiftShader's WebGPU (`./scripts/test.sh` runs it under `xvfb-run -a`
// after building the page with `./scripts/playground.sh --out`).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import {
  open, newPage, frames, shot, lit, changed, bbox, iou, built, snowdrift, scratch, nativePicture,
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

test("every shipped effect runs in the browser, and the WGSL it shows is byte for byte what `snowdrift build` writes", async () => {
  const page = await newPage(env.browser, env.url);
  const examples = await page.$$eval("#examples option", (os) => os.map((o) => o.value));
  assert.ok(examples.length >= 7, `${examples}`);
  for (const file of examples) {
    await page.select("#examples", file);
    await page.waitForFunction((f) => window.playground.running?.file === f, { timeout: 30_000 }, file);
    // It runs: the browser's WGSL compiler took every module (a frame
    // fails with its message otherwise), and the first frames are drawn.
    assert.equal(await page.evaluate(() => window.playground.report.start_error), null, file);
    await frames(page, 2, 120_000);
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

test("a broken edit shows `snowdrift check`'s diagnostic within a second and the effect keeps running; fixing it restarts", async () => {
  const page = await newPage(env.browser, env.url);
  await frames(page, 20);
  const good = await editorText(page);
  const broken = good.replace("Drag(0.1)", 'Drag("slow")');
  assert.notEqual(broken, good);
  const t0 = Date.now();
  await typeText(page, broken);
  await page.waitForFunction(() => document.querySelector("#diagnostics").textContent.length > 0, { timeout: 5000 });
  const elapsed = Date.now() - t0;
  assert.ok(elapsed < 1000, `the diagnostic took ${elapsed} ms`);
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
