// The playground's speed in headless chromium (SwiftShader's WebGPU):
// `xvfb-run -a node web/bench.mjs` after `./scripts/test-browser.sh` or
// `./scripts/playground.sh --out DIR` (then with PLAYGROUND_DIR=DIR; the
// default is playground/ in cargo's target folder). Prints Markdown tables
// and writes playground-bench.json in cargo's target folder (CARGO_TARGET_DIR,
// if set). Not a test (timings are reported, not
// asserted); compare with `snowdrift bench --tables compile,frames` on
// the same machine.
//
// - compile: RON text to validated WGSL, in wasm, per keystroke-triggered
//   build (an edit that keeps the effect valid), median of EDITS;
// - edit to first frame: from the compile's start to the GPU finishing the
//   new effect's first frame (the debounce not included), median;
// - frames: the interval between drawn frames and the time from a frame's
//   submission to the GPU finishing it, median over FRAMES frames, for
//   the fountain (splat) and snow (tiles, and quads) at 2^16 and 2^18
//   live particles (BENCH_FRAMES=0 leaves them out).
import { writeFileSync } from "node:fs";
import { join } from "node:path";
import { open, newPage, frames, targetDir } from "./tests/browser.mjs";

const EDITS = 15;
const FRAMES = 20;

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.floor(s.length / 2)] : NaN;
};

const env = await open({ protocolTimeout: 1_800_000 });
const out = { adapter: null, canvas: null, compile: [], frames: [] };
try {
  const page = await newPage(env.browser, env.url);
  out.adapter = await page.evaluate(() => window.playground.adapter);
  out.canvas = await page.evaluate(() => { const c = document.getElementById("canvas"); return [c.width, c.height]; });
  const files = await page.$$eval("#examples option", (os) => os.map((o) => o.value));
  // The compiler alone, in a page that draws nothing (no WebGPU): wasm's
  // speed without the GPU process's threads on the same cores.
  const quiet = await newPage(env.browser, env.url, { beforeLoad: () => delete Navigator.prototype.gpu });
  out.alone = await quiet.evaluate((files, n) => {
    const rows = [];
    const text = (file) => window.playground.examples.find((e) => e.file === file).text;
    // Warm: the engine's optimising tier takes over after the first calls.
    for (let k = 0; k < 3; k++) for (const file of files) window.playground.check(file, text(file));
    for (const file of files) {
      const ms = [];
      for (let k = 0; k < n; k++) {
        const t0 = performance.now();
        const r = window.playground.check(file, `${text(file)}\n// ${k}`);
        ms.push(performance.now() - t0);
        if (!r.ok) throw new Error(`${file} does not compile`);
      }
      ms.sort((a, b) => a - b);
      rows.push({ file, compile_ms: ms[ms.length >> 1] });
    }
    return rows;
  }, files, EDITS);
  await quiet.close();
  for (const r of out.alone) console.error(`${r.file}: compile alone ${r.compile_ms.toFixed(2)} ms`);
  for (const file of files) {
    await page.select("#examples", file);
    await page.waitForFunction((f) => window.playground.running?.file === f, { timeout: 60_000 }, file);
    await frames(page, 3, 120_000);
    const compile = [];
    const first = [];
    for (let k = 0; k < EDITS; k++) {
      // A comment at the end: a valid edit, so the effect restarts.
      await page.evaluate((k) => {
        const view = window.playground.editor();
        view.dispatch({ changes: { from: view.state.doc.length, insert: `\n// edit ${k}` } });
      }, k);
      await page.waitForFunction((k) => window.playground.reportText?.endsWith(`// edit ${k}`), { timeout: 30_000 }, k);
      await page.waitForFunction(() => window.playground.stats?.first_frame_ms > 0, { timeout: 120_000 });
      const r = await page.evaluate(() => ({
        compile: window.playground.report.compile_ms,
        first: window.playground.stats.first_frame_ms,
      }));
      compile.push(r.compile);
      first.push(r.first);
    }
    const capacity = await page.evaluate(() => window.playground.running.report.capacity);
    out.compile.push({ file, capacity, compile_ms: median(compile), first_frame_ms: median(first) });
    console.error(`${file}: compile ${median(compile).toFixed(2)} ms, edit to first frame ${median(first).toFixed(1)} ms`);
  }
  // Filled as `snowdrift bench`'s frame table fills them: births at the
  // capacity per second (an edit of the rate), measured once 95% are live.
  const rows = [
    ["pipelines/fountain.ron", "auto", String.raw`"rate": F32\([0-9.]+\)`, (c) => `"rate": F32(${c}.0)`],
    ["pipelines/snow.ron", "auto", String.raw`rate: [0-9.]+,`, (c) => `rate: ${c}.0,`],
    ["pipelines/snow.ron", "quads", String.raw`rate: [0-9.]+,`, (c) => `rate: ${c}.0,`],
  ];
  // BENCH_FRAMES=0: the compile tables alone.
  for (const [file, path, from, to] of process.env.BENCH_FRAMES === "0" ? [] : rows) {
    await page.select("#path", path);
    await page.select("#examples", file);
    for (const capacity of [65536, 262144]) {
      await page.select("#capacity", String(capacity));
      await page.evaluate((f, from, to) => {
        const text = window.playground.editor().state.doc.toString();
        const edited = text.replace(new RegExp(from), to);
        if (edited === text) throw new Error(`no ${from} in ${f}`);
        window.playground.setText(f, edited);
      }, file, from, to(capacity));
      await page.waitForFunction(
        (f, c) => window.playground.running?.file === f && window.playground.running.report.capacity === c,
        { timeout: 60_000 }, file, capacity,
      );
      await page.waitForFunction((c) => (window.playground.stats?.live ?? 0) >= 0.95 * c, { timeout: 900_000, polling: 500 }, capacity);
      await page.evaluate(() => {
        window.playground.frameMs = [];
        window.playground.gpuMs = [];
      });
      await frames(page, FRAMES, 600_000);
      const r = await page.evaluate(() => ({
        interval: [...window.playground.frameMs],
        gpu: [...window.playground.gpuMs],
        live: window.playground.stats.live,
      }));
      const row = { file, path, capacity, live: r.live, frame_ms: median(r.interval), gpu_ms: median(r.gpu) };
      out.frames.push(row);
      console.error(`${file} (${path}) at ${capacity}: ${row.frame_ms.toFixed(1)} ms a frame, ${row.gpu_ms.toFixed(1)} ms on the GPU, ${row.live} live`);
    }
    await page.select("#capacity", "0");
  }
} finally {
  await env.close();
}

writeFileSync(join(targetDir(), "playground-bench.json"), JSON.stringify(out, null, 2) + "\n");
console.log(`adapter: ${out.adapter}; canvas ${out.canvas.join("x")}\n`);
console.log("| effect | capacity | compile ms (wasm, page drawing nothing) | compile ms (wasm, effect running) | edit to first frame ms |");
console.log("|---|---:|---:|---:|---:|");
for (const r of out.compile) {
  const alone = out.alone.find((a) => a.file === r.file).compile_ms;
  console.log(`| ${r.file} | ${r.capacity} | ${alone.toFixed(2)} | ${r.compile_ms.toFixed(2)} | ${r.first_frame_ms.toFixed(1)} |`);
}
console.log("\n| effect | draw | capacity | live | frame interval ms | submit to done ms |");
console.log("|---|---|---:|---:|---:|---:|");
for (const r of out.frames) console.log(`| ${r.file} | ${r.path} | ${r.capacity} | ${r.live} | ${r.frame_ms.toFixed(1)} | ${r.gpu_ms.toFixed(1)} |`);
