// The playground's pictures in docs/ (`node web/screenshots.mjs`, under
// `xvfb-run -a`, after `./scripts/test-browser.sh` or `./scripts/playground.sh
// --out DIR` with PLAYGROUND_DIR=DIR; the default is playground/ in cargo's
// target folder):
// the page running the default effect, a diagnostic, the WGSL tab, the
// params tab. Not a test: the pictures are looked at.
import { open, newPage, frames, ROOT } from "./tests/browser.mjs";
import { join } from "node:path";

const env = await open();
try {
  const page = await newPage(env.browser, env.url);
  const save = (name) => page.screenshot({ path: join(ROOT, "docs", `playground-${name}.png`) });
  await frames(page, 90);
  await save("running");
  await page.click('#tabs [data-tab="params"]');
  await frames(page, 5);
  await save("params");
  await page.click('#tabs [data-tab="wgsl"]');
  await frames(page, 5);
  await save("wgsl");
  await page.click('#tabs [data-tab="diagnostics"]');
  await page.evaluate(() => {
    const view = window.playground.editor();
    const text = view.state.doc.toString();
    const at = text.indexOf("Drag(0.1)");
    view.dispatch({ changes: { from: at, to: at + 9, insert: 'Drag("slow")' } });
  });
  await page.waitForFunction(() => document.querySelector("#diagnostics").textContent.length > 0);
  await frames(page, 20);
  await save("diagnostic");
  for (const [file, name] of [["pipelines/fireworks.ron", "fireworks"], ["pipelines/snow.ron", "snow"]]) {
    await page.select("#examples", file);
    await page.waitForFunction((f) => window.playground.running?.file === f, {}, file);
    await frames(page, name === "snow" ? 20 : 150, 300_000);
    await save(name);
  }
} finally {
  await env.close();
}
