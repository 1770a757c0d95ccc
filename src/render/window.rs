//! `snowdrift view`: the live window (winit), with reload on save (notify).
//!
//! Each frame steps the simulation once, draws it with the headless
//! [`super::Renderer`] (colliders, then sprites) and copies the picture onto the
//! window's surface ([`super::blit`]): the window shows exactly what
//! `snowdrift run --png` writes, and a screenshot is that picture read back.
//!
//! Keys and mouse: drag to orbit, scroll to zoom, double-click to reset the
//! view; space pauses, `R` restarts, `S` saves a screenshot, `Esc` or `Q`
//! quits. When the file changes the effect is recompiled and restarted
//! ([`super::reload::Reloader`]); a file with errors keeps the last good
//! effect running and its diagnostics are printed.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use super::blit::Blit;
use super::camera::Orbit;
use super::playback::{Pacing, Playback};
use super::reload::{Reload, Reloader};
use super::{Camera, DrawPath, RenderOptions, view};
use crate::codegen::Compiled;
use crate::io::write_atomic;
use crate::runtime::Gpu;

/// What `snowdrift view` was asked for.
#[derive(Clone, Debug)]
pub struct ViewOptions {
    /// The effect file.
    pub path: PathBuf,
    /// The window's inner size in pixels.
    pub size: (u32, u32),
    /// `--background`: linear RGB, each 0..1.
    pub background: [f32; 3],
    /// `--camera`: the eye, and the target when given.
    pub camera: Option<(Vec3, Option<Vec3>)>,
    /// `--seed`: replaces the effect's seed (also after each reload).
    pub seed: Option<u32>,
    /// Run this many frames, then exit (after the screenshot, if any).
    pub frames: Option<u32>,
    /// Where `--frames` saves the last frame.
    pub screenshot: Option<PathBuf>,
    /// Reload the effect when its file changes.
    pub watch: bool,
}

/// Opens the window and runs until it is closed (or `frames` have run):
/// blocks the calling thread in winit's event loop, which must be the main
/// thread on most platforms. Each frame steps, draws and presents, waiting
/// for the GPU where the blocking helpers do (`Simulation::step`).
pub fn run(options: ViewOptions) -> Result<(), String> {
    let mut reloader = Reloader::new(&options.path, options.seed);
    match reloader.load_read(std::fs::read_to_string(&options.path)) {
        Reload::Compiled { warnings, .. } => eprint!("{warnings}"),
        Reload::Failed { diagnostics } => {
            eprint!("{diagnostics}");
            return Err("the effect has errors (see above)".into());
        }
        Reload::Unchanged => {}
    }
    let event_loop = EventLoop::<Event>::with_user_event()
        .build()
        .map_err(|e| format!("cannot open a window: {e} (no display? try `xvfb-run -a`)"))?;
    let proxy = event_loop.create_proxy();
    let mut app = App {
        options,
        reloader,
        live: None,
        error: None,
        reload_at: None,
        watching: Vec::new(),
        watcher: None,
        proxy,
    };
    app.rewatch();
    event_loop
        .run_app(&mut app)
        .map_err(|e| format!("the window's event loop failed: {e}"))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Events from outside the window.
#[derive(Debug)]
enum Event {
    /// The effect file (or its directory entry) changed.
    FileChanged,
}

/// Watches the directories of `paths` (editors often save by renaming a
/// new file over the old one) for changes to one of their names: the
/// effect file and the files it names.
fn watch(
    paths: &[PathBuf],
    proxy: EventLoopProxy<Event>,
) -> notify::Result<notify::RecommendedWatcher> {
    use notify::Watcher as _;
    let dir_of = |path: &Path| {
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf()
    };
    let names: Vec<_> = paths
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_os_string()))
        .collect();
    let mut watcher = notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
        let Ok(ev) = res else { return };
        let ours = ev
            .paths
            .iter()
            .any(|p| p.file_name().is_some_and(|n| names.iter().any(|m| m == n)));
        if ours && !matches!(ev.kind, notify::EventKind::Access(_)) {
            let _ = proxy.send_event(Event::FileChanged);
        }
    })?;
    let mut dirs: Vec<PathBuf> = paths.iter().map(|p| dir_of(p)).collect();
    dirs.sort();
    dirs.dedup();
    for dir in dirs {
        watcher.watch(&dir, notify::RecursiveMode::NonRecursive)?;
    }
    Ok(watcher)
}

/// How long to wait after a change before reading the file, so that a save
/// written in pieces is read whole.
const DEBOUNCE: Duration = Duration::from_millis(120);

/// Two clicks closer than this (in time) are a double-click.
const DOUBLE_CLICK: Duration = Duration::from_millis(400);

struct App {
    options: ViewOptions,
    reloader: Reloader,
    live: Option<Live>,
    error: Option<String>,
    reload_at: Option<Instant>,
    /// The files watched now: the effect and the files its last compile
    /// read (`Reloader::asset_names`).
    watching: Vec<PathBuf>,
    watcher: Option<notify::RecommendedWatcher>,
    proxy: EventLoopProxy<Event>,
}

/// The window and everything drawn into it.
struct Live {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    window: Arc<Window>,
    gpu: Gpu,
    blit: Blit,
    effect: Playback,
    frames: u32,
    cursor: Option<PhysicalPosition<f64>>,
    dragging: bool,
    last_click: Option<Instant>,
    last_frame: Option<Instant>,
    frame_ms: f64,
    title_at: Instant,
    /// Live particles of every system after the last frame.
    live: u64,
}

impl App {
    fn render_options(&self, size: PhysicalSize<u32>) -> RenderOptions {
        RenderOptions {
            width: size.width.max(1),
            height: size.height.max(1),
            background: self.options.background,
            ..Default::default()
        }
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Live, String> {
        let (w, h) = self.options.size;
        let attributes = Window::default_attributes()
            .with_title(format!("snowdrift view: {}", self.options.path.display()))
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| format!("cannot open a window: {e}"))?,
        );
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::PRIMARY;
        let instance = wgpu::Instance::new(desc);
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| format!("cannot draw into the window: {e}"))?;
        let (gpu, adapter) = pollster::block_on(Gpu::request_for_surface(&instance, &surface))
            .map_err(|e| e.to_string())?;
        let size = window.inner_size();
        let config = super::blit::surface_config(
            &surface.get_capabilities(&adapter),
            size.width,
            size.height,
        )?;
        surface.configure(gpu.device(), &config);
        let blit = Blit::new(&gpu, config.format)?;
        let compiled = self
            .reloader
            .current()
            .cloned()
            .ok_or("internal error: no effect to show")?;
        let aspect = config.width as f32 / config.height as f32;
        let camera = self.initial_camera(&gpu, &compiled, aspect)?;
        let effect = Playback::new(
            &gpu,
            compiled,
            self.render_options(size),
            DrawPath::Auto.into(),
            Orbit::from_camera(&camera),
        )?;
        eprintln!("adapter: {}", gpu.adapter_name());
        Ok(Live {
            surface,
            config,
            window,
            gpu,
            blit,
            effect,
            frames: 0,
            live: 0,
            cursor: None,
            dragging: false,
            last_click: None,
            last_frame: None,
            frame_ms: 0.0,
            title_at: Instant::now(),
        })
    }

    fn initial_camera(
        &self,
        gpu: &Gpu,
        compiled: &Compiled,
        aspect: f32,
    ) -> Result<Camera, String> {
        let dt = compiled.time_step;
        let steps = self.options.frames.unwrap_or(view::PROBE_STEPS);
        let default = || {
            view::default_camera(gpu, compiled, &[], steps, dt, aspect).map_err(|e| e.to_string())
        };
        Ok(match self.options.camera {
            Some((eye, Some(target))) => Camera::look_at(eye, target, aspect),
            Some((eye, None)) => Camera::look_at(eye, default()?.target, aspect),
            None => default()?,
        })
    }

    /// Watches the effect file and the files it named last (with
    /// `--watch`), anew when that set changed.
    fn rewatch(&mut self) {
        if !self.options.watch {
            return;
        }
        let mut paths = vec![self.options.path.clone()];
        paths.extend(self.reloader.asset_names().map(PathBuf::from));
        if paths == self.watching && self.watcher.is_some() {
            return;
        }
        match watch(&paths, self.proxy.clone()) {
            Ok(w) => self.watcher = Some(w),
            Err(e) => eprintln!(
                "warning: not watching {} for changes: {e}",
                self.options.path.display()
            ),
        }
        self.watching = paths;
    }

    /// Looks at the file again; restarts with the new effect if it compiled.
    fn reload(&mut self) -> Result<(), String> {
        // The effect running now, put back as the reloader's current one if
        // the new one compiles but cannot start (a later window would
        // otherwise be made with an effect that never ran).
        let running = self.reloader.current().cloned();
        let outcome = self
            .reloader
            .load_read(std::fs::read_to_string(&self.options.path));
        self.rewatch();
        let Some(live) = &mut self.live else {
            return Ok(());
        };
        match outcome {
            Reload::Compiled { compiled, warnings } => {
                eprint!("{warnings}");
                let options = *live.effect.renderer().options();
                let paths = live.effect.paths().clone();
                let orbit = live.effect.orbit;
                match Playback::new(&live.gpu, *compiled, options, paths, orbit) {
                    Ok(r) => {
                        let paused = live.effect.paused;
                        live.effect = r;
                        live.effect.paused = paused;
                        eprintln!("reloaded {}", self.options.path.display());
                    }
                    Err(e) => {
                        self.reloader.restore(running);
                        eprintln!(
                            "{}: error: {e}; keeping the last good effect",
                            self.options.path.display()
                        )
                    }
                }
            }
            Reload::Failed { diagnostics } => {
                eprint!("{diagnostics}");
                eprintln!(
                    "{}: the effect has errors; keeping the last good effect running",
                    self.options.path.display()
                );
            }
            Reload::Unchanged => {}
        }
        Ok(())
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: String) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }
}

impl Live {
    fn resize(&mut self, size: PhysicalSize<u32>) -> Result<(), String> {
        let (w, h) = (size.width.max(1), size.height.max(1));
        if (w, h) == (self.config.width, self.config.height) {
            return Ok(());
        }
        self.config.width = w;
        self.config.height = h;
        self.surface.configure(self.gpu.device(), &self.config);
        self.effect.resize(&self.gpu, w, h)
    }

    fn restart(&mut self) -> Result<(), String> {
        self.effect.restart(&self.gpu)
    }

    /// Steps (unless paused), draws and presents one frame
    /// ([`Playback::frame`], waiting for each step's readback as `run`
    /// does). Whether a frame was presented.
    fn frame(&mut self) -> Result<bool, String> {
        let Some(texture) = super::blit::acquire(&self.gpu, &self.surface, &self.config)? else {
            return Ok(false);
        };
        let window = self.window.clone();
        let report = self
            .effect
            .frame(&self.gpu, &self.blit, texture, Pacing::Wait, || {
                window.pre_present_notify()
            })?;
        self.live = report.live;
        self.frames += 1;
        let now = Instant::now();
        if let Some(prev) = self.last_frame {
            let ms = (now - prev).as_secs_f64() * 1e3;
            self.frame_ms = if self.frame_ms == 0.0 {
                ms
            } else {
                self.frame_ms * 0.9 + ms * 0.1
            };
        }
        self.last_frame = Some(now);
        if now - self.title_at > Duration::from_millis(250) || self.frames == 1 {
            self.title_at = now;
            self.window.set_title(&self.title());
        }
        Ok(true)
    }

    /// The window's title: the effect, the live particles of every system
    /// together ([`crate::runtime::Simulation::live`]), the frame time.
    fn title(&self) -> String {
        title(
            &self.effect.compiled().name,
            self.live,
            self.frame_ms,
            self.effect.paused,
        )
    }

    /// The end of a `--frames` run: waits for the last step's counts, then
    /// shows and prints the title with them (the count of every system
    /// after the last step, as `run`'s last line).
    fn finish(&mut self) -> Result<(), String> {
        self.live = self.effect.finish()?;
        let title = self.title();
        self.window.set_title(&title);
        println!("{title}");
        Ok(())
    }

    /// Saves the picture the window shows as a PNG.
    fn screenshot(&mut self, path: &Path) -> Result<(), String> {
        let image = self
            .effect
            .renderer()
            .read_image()
            .map_err(|e| e.to_string())?;
        write_atomic(path, &image.to_png()?)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("saved {}", path.display());
        Ok(())
    }
}

impl ApplicationHandler<Event> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(live) => {
                live.window.request_redraw();
                self.live = Some(live);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, event: Event) {
        match event {
            Event::FileChanged => self.reload_at = Some(Instant::now() + DEBOUNCE),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(live) = &mut self.live else {
            return;
        };
        let mut result = Ok(());
        // Input redraws (a paused effect still follows the camera).
        let input = matches!(
            event,
            WindowEvent::KeyboardInput { .. }
                | WindowEvent::MouseInput { .. }
                | WindowEvent::CursorMoved { .. }
                | WindowEvent::MouseWheel { .. }
        );
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => result = live.resize(size),
            WindowEvent::RedrawRequested => match live.frame() {
                Ok(true) => {
                    if let Some(n) = self.options.frames
                        && live.frames >= n
                    {
                        if let Some(path) = &self.options.screenshot {
                            result = live.screenshot(path);
                        }
                        if result.is_ok() {
                            result = live.finish();
                        }
                        event_loop.exit();
                    }
                }
                Ok(false) => {}
                Err(e) => result = Err(e),
            },
            WindowEvent::KeyboardInput {
                event:
                    KeyEvent {
                        logical_key,
                        state: ElementState::Pressed,
                        repeat: false,
                        ..
                    },
                ..
            } => match logical_key.as_ref() {
                Key::Named(NamedKey::Space) => {
                    live.effect.paused = !live.effect.paused;
                    live.window.set_title(&live.title());
                }
                Key::Named(NamedKey::Escape) => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("q") => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("r") => result = live.restart(),
                Key::Character(c) if c.eq_ignore_ascii_case("s") => {
                    let path = PathBuf::from(format!(
                        "{}-{:05}.png",
                        crate::codegen::file_stem(&live.effect.compiled().name),
                        live.effect.sim().steps()
                    ));
                    result = live.screenshot(&path);
                }
                _ => {}
            },
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                live.dragging = state == ElementState::Pressed;
                if state == ElementState::Pressed {
                    let now = Instant::now();
                    if live.last_click.is_some_and(|t| now - t < DOUBLE_CLICK) {
                        live.effect.orbit.reset();
                        live.last_click = None;
                    } else {
                        live.last_click = Some(now);
                    }
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (true, Some(prev)) = (live.dragging, live.cursor) {
                    let height = live.config.height as f32;
                    live.effect.orbit.drag(
                        (position.x - prev.x) as f32,
                        (position.y - prev.y) as f32,
                        height,
                    );
                    // A drag is not the first half of a double-click.
                    live.last_click = None;
                }
                live.cursor = Some(position);
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                live.effect.orbit.scroll(lines);
            }
            _ => {}
        }
        if input {
            live.window.request_redraw();
        }
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if let Some(at) = self.reload_at
            && Instant::now() >= at
        {
            self.reload_at = None;
            if let Err(e) = self.reload() {
                self.fail(event_loop, e);
                return;
            }
        }
        if let Some(live) = &self.live {
            // Paused, a frame is drawn only for input (the camera moves).
            let paused = live.effect.paused;
            if !paused {
                live.window.request_redraw();
            }
            if paused {
                event_loop.set_control_flow(match self.reload_at {
                    Some(at) => ControlFlow::WaitUntil(at),
                    None => ControlFlow::Wait,
                });
            } else {
                event_loop.set_control_flow(ControlFlow::Poll);
            }
        }
    }
}

/// `snowdrift view`'s title for an effect with `live` particles in all its
/// systems, drawn at `frame_ms` a frame (pure).
fn title(effect: &str, live: u64, frame_ms: f64, paused: bool) -> String {
    format!(
        "snowdrift view: {effect} | {live} live | {frame_ms:.1} ms/frame{}",
        if paused { " | paused" } else { "" }
    )
}
