// The playground page: the editor on the left, the running effect on the
// right. Everything snowdrift decides (diagnostics, WGSL, the simulation,
// the picture) comes from the Rust module (`web/src`); this file wires the
// DOM to it. Every answer from Rust is JSON text.
import init, { Player, check, examples } from "./pkg/snowdrift_web.js";
import { EditorView, basicSetup } from "codemirror";
import { keymap } from "@codemirror/view";
import { indentWithTab } from "@codemirror/commands";
import { lintGutter, setDiagnostics } from "@codemirror/lint";
import { oneDark } from "@codemirror/theme-one-dark";
import { ron } from "./ron.js";
import { encodeShare, decodeShare } from "./share.js";

// Milliseconds from the last keystroke to the compile.
const DEBOUNCE_MS = 150;

const $ = (id) => document.getElementById(id);
const canvas = $("canvas");

// The page's state; `window.playground` shows it to the browser tests.
const state = {
  file: "pipelines/fountain.ron",
  capacity: 0,
  path: "auto",
  player: null,
  paused: false,
  // The last compile's report, and the last one that started.
  report: null,
  running: null,
  // Timing: the last compiles, frame intervals, the last edit to frame.
  compileMs: [],
  frameMs: [],
  gpuMs: [],
  lastFrameAt: 0,
  stats: null,
  // Set while a compile waits for its debounce.
  timer: 0,
  // Frames drawn since the page loaded, and errors the frame loop met.
  frames: 0,
  frameError: null,
  wantPng: false,
};
window.playground = state;

let editor;

function median(xs) {
  if (!xs.length) return 0;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

function keep(list, value, n = 120) {
  list.push(value);
  if (list.length > n) list.shift();
}

function basename(file) {
  return file.split("/").pop();
}

/// Compiles the editor's text; runs it when it compiles and starts. A
/// broken edit keeps the last good effect running and marks the error.
function compileNow() {
  state.timer = 0;
  const text = editor.state.doc.toString();
  const t0 = performance.now();
  let report;
  if (state.player) {
    report = JSON.parse(state.player.load(state.file, text, state.capacity, state.path));
  } else {
    report = JSON.parse(check(state.file, text, state.capacity));
    report.compile_ms = performance.now() - t0;
  }
  keep(state.compileMs, report.compile_ms, 50);
  state.report = report;
  state.reportText = text;
  showReport(report);
  if (report.ok && (report.started || !state.player)) {
    state.running = { file: state.file, text, report };
    state.frameMs = [];
    state.gpuMs = [];
    state.lastFrameAt = 0;
    // The new effect's stats come with its first frame.
    state.stats = null;
    showControls(report.controls);
    showWgsl(report.wgsl);
    $("summary").textContent = report.stdout;
  }
}

function scheduleCompile() {
  clearTimeout(state.timer);
  state.timer = setTimeout(compileNow, DEBOUNCE_MS);
}

function showReport(r) {
  const status = $("status");
  const diags = r.diagnostics.map((d) => ({
    from: Math.min(d.from, editor.state.doc.length),
    to: Math.min(Math.max(d.to, d.from + 1), editor.state.doc.length),
    severity: d.severity,
    message: `${d.line}:${d.col}: ${d.message}`,
  }));
  editor.dispatch(setDiagnostics(editor.state, diags));
  $("diagnostics").textContent = r.stderr + (r.start_error ? `${r.file}: error: ${r.start_error}\n` : "");
  if (!r.ok) {
    status.className = "error";
    status.textContent = state.running
      ? "the effect has errors; the last good effect keeps running"
      : "the effect has errors";
  } else if (r.start_error) {
    status.className = "error";
    status.textContent = "the effect compiled but cannot start; the last good effect keeps running";
  } else {
    status.className = "";
    status.textContent = state.player ? "running" : "compiled (no WebGPU: not running)";
  }
}

function showControls(controls) {
  const root = $("params");
  root.replaceChildren();
  if (!controls.length) {
    root.textContent = "The effect has no params.";
    return;
  }
  for (const c of controls) {
    const row = document.createElement("div");
    row.className = "param";
    row.dataset.param = c.name;
    const label = document.createElement("label");
    label.textContent = c.name;
    const inputs = document.createElement("div");
    const shown = document.createElement("span");
    const value = [...c.value];
    const send = () => {
      shown.textContent = value.map((v) => +v.toPrecision(4)).join(", ");
      if (!state.player) return;
      try {
        state.player.set_param(c.name, Float32Array.from(value));
      } catch (e) {
        $("diagnostics").textContent = `${state.file}: error: ${e}\n`;
      }
    };
    const slider = (k) => {
      const s = document.createElement("input");
      s.type = "range";
      s.min = c.min;
      s.max = c.max;
      s.step = c.step;
      s.value = value[k];
      s.dataset.component = k;
      s.addEventListener("input", () => {
        value[k] = parseFloat(s.value);
        send();
      });
      inputs.append(s);
    };
    if (c.kind === "color") {
      const pick = document.createElement("input");
      pick.type = "color";
      const hex = (v) => Math.round(Math.min(Math.max(v, 0), 1) * 255).toString(16).padStart(2, "0");
      pick.value = `#${hex(value[0])}${hex(value[1])}${hex(value[2])}`;
      pick.addEventListener("input", () => {
        for (let k = 0; k < 3; k++) value[k] = parseInt(pick.value.slice(1 + 2 * k, 3 + 2 * k), 16) / 255;
        send();
      });
      inputs.append(pick);
      slider(3);
    } else {
      value.forEach((_, k) => slider(k));
    }
    row.append(label, inputs, shown);
    root.append(row);
    shown.textContent = value.map((v) => +v.toPrecision(4)).join(", ");
  }
}

function showWgsl(files) {
  const select = $("wgsl-files");
  const was = select.value;
  select.replaceChildren(...files.map((f) => new Option(f.file, f.file)));
  state.wgsl = files;
  if (files.some((f) => f.file === was)) select.value = was;
  showWgslFile();
}

function showWgslFile() {
  const f = (state.wgsl || []).find((f) => f.file === $("wgsl-files").value);
  $("wgsl").textContent = f ? f.text : "";
}

function setText(file, text) {
  state.file = file;
  editor.dispatch({ changes: { from: 0, to: editor.state.doc.length, insert: text } });
  clearTimeout(state.timer);
  compileNow();
}

function showTiming() {
  const rows = [
    ["compile (RON to validated WGSL, wasm), median of last", `${median(state.compileMs).toFixed(1)} ms (${state.compileMs.length})`],
    ["start (simulation and renderer), last", state.report?.start_ms != null ? `${state.report.start_ms.toFixed(1)} ms` : "-"],
    ["edit to first frame done (after the debounce), last", state.stats?.first_frame_ms ? `${state.stats.first_frame_ms.toFixed(1)} ms` : "-"],
    ["debounce", `${DEBOUNCE_MS} ms`],
    ["frame interval, median of last 120", `${median(state.frameMs).toFixed(1)} ms`],
    ["frame submitted to done on the GPU, median of last 120", `${median(state.gpuMs).toFixed(1)} ms`],
    ["capacity", `${state.running?.report.capacity ?? "-"}`],
    ["adapter", state.adapter],
  ];
  $("timing").replaceChildren(
    ...rows.map(([k, v]) => {
      const tr = document.createElement("tr");
      tr.innerHTML = `<td></td><td></td>`;
      tr.children[0].textContent = k;
      tr.children[1].textContent = v;
      return tr;
    }),
  );
}

function frame(now) {
  requestAnimationFrame(frame);
  if (!state.player || !state.running) return;
  try {
    const stats = JSON.parse(state.player.frame());
    if (!stats.drawn) return;
    state.stats = stats;
    state.frames++;
    if (state.lastFrameAt) keep(state.frameMs, now - state.lastFrameAt);
    if (stats.gpu_ms) keep(state.gpuMs, stats.gpu_ms);
    state.lastFrameAt = now;
    if (state.wantPng) {
      // In the task that drew it, while the canvas still holds the frame.
      state.wantPng = false;
      canvas.toBlob((b) => b && download(b, basename(state.file).replace(/\.ron$/, ".png")));
    }
    if (state.frames % 10 === 0) {
      $("stats").textContent =
        `${stats.live.toLocaleString("en")} live · step ${stats.steps} · ` +
        `${median(state.frameMs).toFixed(1)} ms/frame${state.paused ? " · paused" : ""}`;
      showTiming();
    }
  } catch (e) {
    state.frameError = String(e);
    $("status").className = "error";
    $("status").textContent = `the frame failed: ${e}`;
  }
}

function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function resize() {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
  const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
    state.player?.resize(w, h);
  }
}

function wireCanvas() {
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag || !state.player) return;
    const dpr = window.devicePixelRatio || 1;
    state.player.drag((e.clientX - drag.x) * dpr, (e.clientY - drag.y) * dpr);
    drag = { x: e.clientX, y: e.clientY };
  });
  canvas.addEventListener("pointerup", () => (drag = null));
  canvas.addEventListener("dblclick", () => state.player?.reset_view());
  canvas.addEventListener(
    "wheel",
    (e) => {
      e.preventDefault();
      state.player?.scroll(-e.deltaY / 100);
    },
    { passive: false },
  );
  canvas.addEventListener("keydown", (e) => {
    if (e.key === " ") {
      e.preventDefault();
      togglePause();
    } else if (e.key === "r" || e.key === "R") state.player?.restart();
  });
  new ResizeObserver(resize).observe(canvas);
}

function togglePause() {
  state.paused = !state.paused;
  state.player?.set_paused(state.paused);
  $("pause").textContent = state.paused ? "resume" : "pause";
}

function wireControls(list) {
  const select = $("examples");
  for (const e of list) select.append(new Option(e.name, e.file));
  select.addEventListener("change", () => {
    const e = list.find((e) => e.file === select.value);
    if (e) setText(e.file, e.text);
  });
  $("capacity").addEventListener("change", () => {
    state.capacity = parseInt($("capacity").value, 10);
    compileNow();
  });
  $("path").addEventListener("change", () => {
    state.path = $("path").value;
    compileNow();
  });
  $("pause").addEventListener("click", togglePause);
  $("restart").addEventListener("click", () => state.player?.restart());
  $("share").addEventListener("click", async () => {
    const fragment = await encodeShare(state.file, editor.state.doc.toString());
    const url = `${location.origin}${location.pathname}#${fragment}`;
    history.replaceState(null, "", `#${fragment}`);
    $("share-url").value = url;
    $("share-url").select();
    navigator.clipboard?.writeText(url).catch(() => {});
  });
  $("download-effect").addEventListener("click", () =>
    download(new Blob([editor.state.doc.toString()], { type: "text/plain" }), basename(state.file)),
  );
  $("download-png").addEventListener("click", () => (state.wantPng = true));
  $("wgsl-files").addEventListener("change", showWgslFile);
  for (const tab of document.querySelectorAll("#tabs button")) {
    tab.addEventListener("click", () => {
      for (const t of document.querySelectorAll("#tabs button")) {
        t.setAttribute("aria-selected", String(t === tab));
        $(`tab-${t.dataset.tab}`).hidden = t !== tab;
      }
    });
  }
}

/// The Player, or null with the reason shown where the browser has no
/// WebGPU (or no adapter for it).
async function openGpu() {
  const adapter = navigator.gpu ? await navigator.gpu.requestAdapter().catch(() => null) : null;
  const why = !navigator.gpu
    ? "navigator.gpu is not defined: WebGPU is off or not supported."
    : adapter === null
      ? "navigator.gpu.requestAdapter() gave no adapter."
      : null;
  // What the browser says of its adapter (wgpu's name for it is empty).
  const info = adapter?.info;
  state.adapter = info
    ? [info.vendor, info.architecture, info.device, info.description].filter(Boolean).join(" ") || "unnamed"
    : "none";
  if (why === null) {
    try {
      resize();
      return await Player.create(canvas);
    } catch (e) {
      $("no-webgpu-why").textContent = `Opening WebGPU failed: ${e}`;
    }
  } else {
    $("no-webgpu-why").textContent = why;
  }
  $("no-webgpu").hidden = false;
  return null;
}

async function main() {
  await init({ module_or_path: new URL("snowdrift_web_bg.wasm", import.meta.url) });
  const list = JSON.parse(examples());
  state.examples = list;
  const shared = await decodeShare(location.hash).catch(() => null);
  const first = shared ?? { file: list[0].file, text: list[0].text };
  state.file = first.file;
  editor = new EditorView({
    doc: first.text,
    extensions: [
      basicSetup,
      oneDark,
      keymap.of([indentWithTab]),
      ron,
      lintGutter(),
      EditorView.updateListener.of((u) => {
        if (u.docChanged) scheduleCompile();
      }),
    ],
    parent: $("editor"),
  });
  wireControls(list);
  if (list.some((e) => e.file === state.file)) $("examples").value = state.file;
  wireCanvas();
  state.player = await openGpu();
  compileNow();
  showTiming();
  requestAnimationFrame(frame);
  state.ready = true;
}

state.setText = (file, text) => setText(file, text);
// The compiler alone (no GPU), for the tests and the benchmark.
state.check = (file, text, capacity = 0) => JSON.parse(check(file, text, capacity));
state.editor = () => editor;
main().catch((e) => {
  state.fatal = String(e);
  $("status").className = "error";
  $("status").textContent = `the page failed to start: ${e}`;
});
