// A static file server for the built playground, on 127.0.0.1 only:
// `node web/serve.mjs DIR [PORT]` (0: any free port). Prints the address.
// Serves `.wasm` as application/wasm (what WebAssembly.instantiateStreaming
// needs) and nothing outside DIR.
import { createServer } from "node:http";
import { readFile } from "node:fs/promises";
import { extname, join, normalize, resolve } from "node:path";

const TYPES = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript; charset=utf-8",
  ".css": "text/css; charset=utf-8",
  ".wasm": "application/wasm",
  ".map": "application/json",
  ".png": "image/png",
};

/** Serves `dir` on 127.0.0.1:`port`; resolves to the server once listening. */
export function serve(dir, port = 0) {
  const root = resolve(dir);
  const server = createServer(async (req, res) => {
    const path = decodeURIComponent(new URL(req.url, "http://x").pathname);
    const file = normalize(join(root, path.endsWith("/") ? `${path}index.html` : path));
    if (!file.startsWith(root)) {
      res.writeHead(403).end();
      return;
    }
    try {
      const body = await readFile(file);
      res.writeHead(200, {
        "content-type": TYPES[extname(file)] ?? "application/octet-stream",
        "cache-control": "no-cache",
      });
      res.end(body);
    } catch {
      res.writeHead(404, { "content-type": "text/plain" }).end(`no such file: ${path}\n`);
    }
  });
  return new Promise((ok, fail) => {
    server.once("error", fail);
    server.listen(port, "127.0.0.1", () => ok(server));
  });
}

if (import.meta.url === `file://${process.argv[1]}`) {
  const [dir, port] = process.argv.slice(2);
  if (!dir) {
    console.error("usage: node web/serve.mjs DIR [PORT]");
    process.exit(2);
  }
  const server = await serve(dir, Number(port ?? 8080)).catch((e) => {
    console.error(`error: cannot serve on 127.0.0.1:${port ?? 8080}: ${e.message} (pick another with --port)`);
    process.exit(1);
  });
  console.log(`the playground is at http://127.0.0.1:${server.address().port}/ (Ctrl-C stops)`);
}
