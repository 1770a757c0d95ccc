//! The running effect on the page's canvas (wasm32 only).
//!
//! The same frame loop as `snowdrift view`'s window ([`Playback`]): step
//! (when the readback the step decides with has arrived: the browser never
//! blocks, [`Pacing::Poll`]), draw with the headless renderer (colliders,
//! then sprites, tone map and bloom) and copy the picture onto the
//! canvas's WebGPU surface with the same [`Blit`]. The orbit camera is the
//! view's ([`Orbit`]), started from the effect's `view:` or, where it has
//! none, from the box of its emitters and colliders (the view's probe run
//! would block, which a page cannot).
//!
//! A load that compiles but cannot start (a capacity past the device, a
//! texture that does not decode) keeps the last good effect running, as
//! `view` does on save.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use serde::Serialize;
use snowdrift::Compiled;
use snowdrift::render::blit::{self, Blit};
use snowdrift::render::playback::{Pacing, Playback};
use snowdrift::render::{Camera, DrawPath, Orbit, RenderOptions, view};
use snowdrift::runtime::Gpu;
use wasm_bindgen::prelude::*;

use crate::check::{Report, check, to_json};

/// The effect running, and the file it is of.
struct Running {
    file: String,
    playback: Playback,
}

/// The page's name of a draw path: `auto` (what `view` uses), `quads`,
/// `splat` or `tiles`.
fn draw_path(name: &str) -> Result<DrawPath, String> {
    Ok(match name {
        "" | "auto" => DrawPath::Auto,
        "quads" => DrawPath::Quads,
        "splat" => DrawPath::Splat,
        "tiles" => DrawPath::Tiles,
        other => {
            return Err(format!(
                "no draw path `{other}` (auto, quads, splat or tiles)"
            ));
        }
    })
}

/// The canvas, its device and the effect on it.
#[wasm_bindgen]
pub struct Player {
    gpu: Gpu,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    blit: Blit,
    running: Option<Running>,
    /// When the running effect was loaded (ms, the page's clock), until
    /// its first frame is submitted.
    loaded_at: Option<f64>,
    /// Milliseconds from the load to the GPU finishing the first frame
    /// (an `f64`'s bits: wgpu's callback must be `Send`).
    first_frame_ms: Arc<AtomicU64>,
    /// Milliseconds from a frame's submission to the GPU finishing it, for
    /// the newest frame that has finished (bits, as above).
    gpu_ms: Arc<AtomicU64>,
    /// Frames submitted and not yet finished by the GPU.
    in_flight: Arc<AtomicU32>,
}

/// Frames the page lets the GPU queue. The browser does not hold `frame`
/// back when the GPU falls behind (a CPU adapter draws a big effect in
/// more than a display interval), so without a bound the queue grows and
/// every edit, drag and slider waits for the frames queued before it.
const MAX_FRAMES_IN_FLIGHT: u32 = 1;

/// What a frame reports to the page.
#[derive(Serialize)]
struct FrameStats {
    /// Whether the frame was drawn (false: the surface was not ready).
    drawn: bool,
    /// Steps run so far.
    steps: u32,
    /// Whether the last frame stepped (false: paused, or waiting for the
    /// readback a step decides with).
    stepped: bool,
    /// Live particles of every system together, as of the newest step
    /// whose counts have come back ([`snowdrift::runtime::Simulation::live`]).
    live: u64,
    /// Milliseconds from the last load to the GPU finishing its first
    /// frame (0 until it has).
    first_frame_ms: f64,
    /// Milliseconds from the submission of the newest finished frame to
    /// the GPU finishing it (its queue wait included).
    gpu_ms: f64,
}

/// What a load reports: the compile's report and whether it runs now.
#[derive(Serialize)]
struct LoadReport {
    #[serde(flatten)]
    report: Report,
    /// Whether the new effect replaced the running one.
    started: bool,
    /// Why a compiled effect could not start (the last good one runs).
    start_error: Option<String>,
    /// Milliseconds the compile took (RON to validated WGSL, in wasm).
    compile_ms: f64,
    /// Milliseconds making the simulation and the renderer took.
    start_ms: Option<f64>,
}

fn js_err(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&e.to_string())
}

/// The page's clock in milliseconds (`performance.now()`).
fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|w| w.performance())
        .map_or(0.0, |p| p.now())
}

#[wasm_bindgen]
impl Player {
    /// Opens WebGPU on `canvas`: an adapter that can present to it and a
    /// device with the adapter's limits. Fails with a message where the
    /// browser has no WebGPU adapter.
    pub async fn create(canvas: web_sys::HtmlCanvasElement) -> Result<Player, JsValue> {
        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::BROWSER_WEBGPU;
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
            .map_err(|e| js_err(format!("cannot draw into the canvas: {e}")))?;
        let (gpu, adapter) = Gpu::request_for_surface(&instance, &surface)
            .await
            .map_err(js_err)?;
        let config = snowdrift::render::blit::surface_config(
            &surface.get_capabilities(&adapter),
            width,
            height,
        )
        .map_err(js_err)?;
        surface.configure(gpu.device(), &config);
        let blit = Blit::new(&gpu, config.format).map_err(js_err)?;
        Ok(Player {
            gpu,
            surface,
            config,
            blit,
            running: None,
            loaded_at: None,
            first_frame_ms: Arc::new(AtomicU64::new(0)),
            gpu_ms: Arc::new(AtomicU64::new(0)),
            in_flight: Arc::new(AtomicU32::new(0)),
        })
    }

    /// The adapter's name, as `snowdrift` prints it.
    pub fn adapter(&self) -> String {
        self.gpu.adapter_name()
    }

    /// Compiles `text` as `file` and, when it compiles and starts, runs it
    /// in place of the running effect (the camera kept while the file is
    /// the same). `capacity` (0: the file's own) replaces the capacity;
    /// `path` is the draw path ([`draw_path`]: `auto` as in `view`).
    /// The report as JSON (`check`'s, with `started` and `start_error`).
    pub fn load(&mut self, file: &str, text: &str, capacity: u32, path: &str) -> String {
        let t0 = now_ms();
        let (report, compiled) = check(file, text, capacity);
        let t1 = now_ms();
        let mut out = LoadReport {
            report,
            started: false,
            start_error: None,
            compile_ms: t1 - t0,
            start_ms: None,
        };
        if let Some(compiled) = compiled {
            let started = draw_path(path).and_then(|p| self.start(file, compiled, p));
            out.start_ms = Some(now_ms() - t1);
            match started {
                Ok(()) => {
                    out.started = true;
                    self.loaded_at = Some(t0);
                }
                Err(e) => out.start_error = Some(e),
            }
        }
        to_json(&out)
    }

    fn start(&mut self, file: &str, compiled: Compiled, path: DrawPath) -> Result<(), String> {
        let options = RenderOptions {
            width: self.config.width,
            height: self.config.height,
            ..Default::default()
        };
        // The camera is kept while the file is the same.
        let kept = self
            .running
            .as_ref()
            .filter(|r| r.file == file)
            .map(|r| r.playback.orbit);
        let orbit = kept.unwrap_or_else(|| {
            let camera = view::authored_camera(&compiled, self.aspect()).unwrap_or_else(|| {
                Camera::framing(
                    &snowdrift::scene::framed_bounds(compiled.irs()),
                    self.aspect(),
                )
            });
            Orbit::from_camera(&camera)
        });
        let paused = self.running.as_ref().is_some_and(|r| r.playback.paused);
        let mut playback = Playback::new(&self.gpu, compiled, options, path.into(), orbit)?;
        playback.paused = paused;
        self.running = Some(Running {
            file: file.to_string(),
            playback,
        });
        self.first_frame_ms.store(0, Ordering::Relaxed);
        Ok(())
    }

    fn aspect(&self) -> f32 {
        self.config.width as f32 / self.config.height as f32
    }

    /// Starts the running effect over (its parameters as last set).
    pub fn restart(&mut self) -> Result<(), JsValue> {
        match &mut self.running {
            Some(r) => r.playback.restart(&self.gpu).map_err(js_err),
            None => Ok(()),
        }
    }

    /// Sets a parameter of the running effect (no recompile): its
    /// components, as many as its type has.
    pub fn set_param(&mut self, name: &str, value: &[f32]) -> Result<(), JsValue> {
        let Some(r) = &mut self.running else {
            return Err(js_err("no effect is running"));
        };
        r.playback.set_param(name, value).map_err(js_err)
    }

    /// Pauses or resumes the simulation (the picture is still drawn).
    pub fn set_paused(&mut self, paused: bool) {
        if let Some(r) = &mut self.running {
            r.playback.paused = paused;
        }
    }

    /// A drag of `dx`, `dy` CSS pixels scaled to the canvas: the view's
    /// half a turn per canvas height.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        let height = self.config.height as f32;
        if let Some(r) = &mut self.running {
            r.playback.orbit.drag(dx, dy, height);
        }
    }

    /// Scroll `lines` toward the target (10% a line).
    pub fn scroll(&mut self, lines: f32) {
        if let Some(r) = &mut self.running {
            r.playback.orbit.scroll(lines);
        }
    }

    /// Back to the camera the effect started with.
    pub fn reset_view(&mut self) {
        if let Some(r) = &mut self.running {
            r.playback.orbit.reset();
        }
    }

    /// The canvas's drawing size changed: the surface and the renderer's
    /// targets follow.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), JsValue> {
        let (w, h) = (width.max(1), height.max(1));
        if (w, h) == (self.config.width, self.config.height) {
            return Ok(());
        }
        self.config.width = w;
        self.config.height = h;
        self.surface.configure(self.gpu.device(), &self.config);
        if let Some(r) = &mut self.running {
            r.playback.resize(&self.gpu, w, h).map_err(js_err)?;
        }
        Ok(())
    }

    /// Steps (unless paused or waiting for a readback), draws and presents
    /// one frame; the stats as JSON. Never waits for the GPU: while
    /// [`MAX_FRAMES_IN_FLIGHT`] frames are still on it, draws nothing
    /// (`"drawn": false`).
    pub fn frame(&mut self) -> Result<String, JsValue> {
        let Some(r) = &mut self.running else {
            return Err(js_err("no effect is running"));
        };
        if self.in_flight.load(Ordering::Relaxed) >= MAX_FRAMES_IN_FLIGHT {
            return Ok(to_json(
                &serde_json::json!({ "drawn": false, "busy": true }),
            ));
        }
        let Some(texture) =
            blit::acquire(&self.gpu, &self.surface, &self.config).map_err(js_err)?
        else {
            return Ok(to_json(&serde_json::json!({ "drawn": false })));
        };
        let report = r
            .playback
            .frame(&self.gpu, &self.blit, texture, Pacing::Poll, || {})
            .map_err(js_err)?;
        let (cell, in_flight, submitted) = (self.gpu_ms.clone(), self.in_flight.clone(), now_ms());
        in_flight.fetch_add(1, Ordering::Relaxed);
        self.gpu.queue().on_submitted_work_done(move || {
            cell.store((now_ms() - submitted).to_bits(), Ordering::Relaxed);
            in_flight.fetch_sub(1, Ordering::Relaxed);
        });
        if let Some(t0) = self.loaded_at.take() {
            let cell = self.first_frame_ms.clone();
            self.gpu.queue().on_submitted_work_done(move || {
                let ms = (now_ms() - t0).max(1e-3);
                cell.store(ms.to_bits(), Ordering::Relaxed);
            });
        }
        Ok(to_json(&FrameStats {
            drawn: true,
            steps: report.steps,
            stepped: report.stepped,
            live: report.live,
            first_frame_ms: f64::from_bits(self.first_frame_ms.load(Ordering::Relaxed)),
            gpu_ms: f64::from_bits(self.gpu_ms.load(Ordering::Relaxed)),
        }))
    }
}
