// What the browser tests share: the built page served on 127.0.0.1,
// Debian's chromium driven by puppeteer-core, screenshots as pixels, and
// the native `snowdrift` to compare with.
import { execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, writeFileSync, readFileSync, readdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import puppeteer from "puppeteer-core";
import { PNG } from "pngjs";
import { serve } from "../serve.mjs";

// Paths in the environment (PLAYGROUND_DIR, SNOWDRIFT) are relative to the
// repository root; without them, the page and the binary are looked for
// where the scripts build them, in cargo's target folder (CARGO_TARGET_DIR,
// if set).
export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "../..");

let target;
/** The folder cargo builds into, as `cargo metadata` reports it. */
export function targetDir() {
  target ??= JSON.parse(
    execFileSync("cargo", ["metadata", "--format-version", "1", "--no-deps"], {
      cwd: ROOT,
      encoding: "utf8",
      stdio: ["ignore", "pipe", "inherit"],
    }),
  ).target_directory;
  return target;
}

export const DIST = process.env.PLAYGROUND_DIR
  ? resolve(ROOT, process.env.PLAYGROUND_DIR)
  : join(targetDir(), "playground");
export const SNOWDRIFT = process.env.SNOWDRIFT
  ? resolve(ROOT, process.env.SNOWDRIFT)
  : join(targetDir(), "debug", "snowdrift");
export const CHROMIUM = process.env.CHROMIUM ?? "/usr/bin/chromium";

// Checked on this machine kind: a WebGPU canvas is drawn and captured by
// screenshots only with all of these, under `xvfb-run -a` (the adapter is
// SwiftShader). With fewer, compute works and the canvas captures blank.
export const WEBGPU_FLAGS = [
  "--headless=new",
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
  "--enable-unsafe-webgpu",
  "--ignore-gpu-blocklist",
  "--enable-gpu",
  "--enable-features=Vulkan",
  "--use-vulkan=swiftshader",
];

export const VIEWPORT = { width: 1280, height: 800 };

/** The page served, and a browser. `close()` ends both. */
export async function open({ flags = WEBGPU_FLAGS, protocolTimeout = 120_000 } = {}) {
  const server = await serve(DIST, 0);
  const url = `http://127.0.0.1:${server.address().port}/`;
  const browser = await puppeteer.launch({
    executablePath: CHROMIUM,
    headless: false, // `--headless=new` is in the flags, as checked
    args: [...flags, "--no-sandbox", `--window-size=${VIEWPORT.width},${VIEWPORT.height}`],
    defaultViewport: VIEWPORT,
    // A wait for the page is one call: the longest wait is bounded by it.
    protocolTimeout,
  });
  return {
    url,
    browser,
    async close() {
      await browser.close();
      server.close();
    },
  };
}

/** A fresh page at `url`, its errors kept in `page.errors`. */
export async function newPage(browser, url, { beforeLoad } = {}) {
  const page = await browser.newPage();
  page.errors = [];
  page.on("pageerror", (e) => page.errors.push(`page error: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") page.errors.push(`console error: ${m.text()}`);
  });
  if (beforeLoad) await page.evaluateOnNewDocument(beforeLoad);
  await page.goto(url, { waitUntil: "load" });
  await page.waitForFunction(() => window.playground?.ready || window.playground?.fatal, {
    timeout: 90_000,
  });
  const fatal = await page.evaluate(() => window.playground.fatal);
  if (fatal) throw new Error(`the page failed to start: ${fatal}`);
  return page;
}

/** Waits until the page has drawn `n` more frames. */
export async function frames(page, n, timeout = 60_000) {
  const start = await page.evaluate(() => window.playground.frames);
  await page.waitForFunction((k) => window.playground.frames >= k || window.playground.frameError, { timeout }, start + n);
  const err = await page.evaluate(() => window.playground.frameError);
  if (err) throw new Error(`a frame failed: ${err}`);
}

/** The canvas as pixels `{width, height, data}` (RGBA), without the stats drawn over it. */
export async function shot(page) {
  const canvas = await page.$("#canvas");
  await page.$eval("#stats", (e) => (e.style.visibility = "hidden"));
  const png = await canvas.screenshot({ type: "png" });
  await page.$eval("#stats", (e) => (e.style.visibility = ""));
  return PNG.sync.read(Buffer.from(png));
}

/** Pixels brighter than the background by more than `threshold` (0..255, summed over RGB). */
export function lit(img, threshold = 60) {
  const mask = new Uint8Array(img.width * img.height);
  let count = 0;
  for (let i = 0; i < mask.length; i++) {
    const [r, g, b] = img.data.subarray(4 * i, 4 * i + 3);
    if (r + g + b > threshold) {
      mask[i] = 1;
      count++;
    }
  }
  return { mask, count, width: img.width, height: img.height };
}

/** Pixels that differ between two pictures of one size by more than `threshold`. */
export function changed(a, b, threshold = 40) {
  const mask = new Uint8Array(a.width * a.height);
  let count = 0;
  for (let i = 0; i < mask.length; i++) {
    let d = 0;
    for (let c = 0; c < 3; c++) d += Math.abs(a.data[4 * i + c] - b.data[4 * i + c]);
    if (d > threshold) {
      mask[i] = 1;
      count++;
    }
  }
  return { mask, count, width: a.width, height: a.height };
}

/** The box `{x0, y0, x1, y1}` around a mask's set pixels, as fractions of the picture. */
export function bbox({ mask, width, height }) {
  let [x0, y0, x1, y1] = [width, height, -1, -1];
  for (let y = 0; y < height; y++) {
    for (let x = 0; x < width; x++) {
      if (!mask[y * width + x]) continue;
      x0 = Math.min(x0, x);
      y0 = Math.min(y0, y);
      x1 = Math.max(x1, x);
      y1 = Math.max(y1, y);
    }
  }
  if (x1 < 0) return null;
  return { x0: x0 / width, y0: y0 / height, x1: (x1 + 1) / width, y1: (y1 + 1) / height };
}

/** Intersection over union of two boxes. */
export function iou(a, b) {
  const w = Math.max(0, Math.min(a.x1, b.x1) - Math.max(a.x0, b.x0));
  const h = Math.max(0, Math.min(a.y1, b.y1) - Math.max(a.y0, b.y0));
  const area = (r) => (r.x1 - r.x0) * (r.y1 - r.y0);
  return (w * h) / (area(a) + area(b) - w * h);
}

/** A fresh folder under the system's temporary one. */
export function scratch(name) {
  return mkdtempSync(join(tmpdir(), `snowdrift-${name}-`));
}

/**
 * Runs the native `snowdrift` in `cwd` with `text` written to `file`
 * there first (when given). Returns `{status, stdout, stderr}`.
 */
export function snowdrift(args, { cwd = ROOT, file, text } = {}) {
  if (file) {
    mkdirSync(dirname(join(cwd, file)), { recursive: true });
    writeFileSync(join(cwd, file), text);
  }
  try {
    const stdout = execFileSync(SNOWDRIFT, args, { cwd, encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
    return { status: 0, stdout, stderr: "" };
  } catch (e) {
    if (e.status == null) throw e;
    return { status: e.status, stdout: e.stdout ?? "", stderr: e.stderr ?? "" };
  }
}

/** The files `snowdrift build FILE` writes, by name. */
export function built(file) {
  const out = scratch("build");
  const r = snowdrift(["build", file, "--out", out]);
  if (r.status !== 0) throw new Error(`snowdrift build ${file} failed:\n${r.stderr}`);
  const files = {};
  for (const name of readdirSync(out)) files[name] = readFileSync(join(out, name), "utf8");
  return files;
}

/** The native picture of `file` after `frames` steps at `size`, as pixels. */
export function nativePicture(file, frames, width, height, extra = []) {
  const out = scratch("png");
  const r = snowdrift([
    "run", file, "--frames", String(frames), "--png", out, "--frame-every", String(frames),
    "--size", `${width}x${height}`, ...extra,
  ]);
  if (r.status !== 0) throw new Error(`snowdrift run ${file} failed:\n${r.stderr}`);
  const pngs = readdirSync(out).filter((n) => n.endsWith(".png")).sort();
  return PNG.sync.read(readFileSync(join(out, pngs[pngs.length - 1])));
}
