// Share links: the effect's text, deflated (the browser's own
// CompressionStream, "deflate-raw") and base64url-encoded, in the URL's
// fragment, so it never reaches a server: `#file=pipelines/x.ron&fx=...`.

async function pipe(bytes, stream) {
  const out = new Blob([bytes]).stream().pipeThrough(stream);
  return new Uint8Array(await new Response(out).arrayBuffer());
}

function toBase64Url(bytes) {
  let s = "";
  for (let i = 0; i < bytes.length; i += 0x8000) {
    s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  }
  return btoa(s).replaceAll("+", "-").replaceAll("/", "_").replace(/=+$/, "");
}

function fromBase64Url(text) {
  const b64 = text.replaceAll("-", "+").replaceAll("_", "/");
  const s = atob(b64 + "===".slice((b64.length + 3) % 4));
  return Uint8Array.from(s, (c) => c.charCodeAt(0));
}

/** The fragment (without `#`) that holds `file` and `text`. */
export async function encodeShare(file, text) {
  const packed = await pipe(new TextEncoder().encode(text), new CompressionStream("deflate-raw"));
  return `file=${encodeURIComponent(file)}&fx=${toBase64Url(packed)}`;
}

/** `{file, text}` from a fragment, or null when it holds no effect. */
export async function decodeShare(fragment) {
  const params = new URLSearchParams(fragment.replace(/^#/, ""));
  const fx = params.get("fx");
  if (!fx) return null;
  const bytes = await pipe(fromBase64Url(fx), new DecompressionStream("deflate-raw"));
  return { file: params.get("file") || "pipelines/effect.ron", text: new TextDecoder().decode(bytes) };
}
