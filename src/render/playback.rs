//! One frame loop for every live view of an effect: `snowdrift view`'s
//! window and the browser playground's canvas both hold a [`Playback`]
//! and call [`Playback::frame`] once per frame: step (unless paused),
//! draw with the headless [`Renderer`], copy the picture onto the
//! surface's frame ([`Blit`]), present, and report the step count and
//! the live particles of every system. The views differ only in how a
//! step waits ([`Pacing`]) and in their own input and timers.

use super::blit::Blit;
use super::camera::Orbit;
use super::gpu::{DrawPaths, RenderOptions, Renderer};
use crate::codegen::Compiled;
use crate::runtime::{Gpu, Simulation};

/// How a frame's step waits for the readback it decides with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pacing {
    /// Wait for it (`Simulation::step`, native only): every frame steps,
    /// so frame `n` shows what `snowdrift run` writes after `n` steps.
    Wait,
    /// Never wait (`Simulation::try_step`): a frame whose readback has not
    /// arrived is drawn without a step (a browser must not block).
    Poll,
}

/// What a frame did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameReport {
    /// Whether the frame stepped (false: paused, or waiting for a
    /// readback).
    pub stepped: bool,
    /// Steps run so far.
    pub steps: u32,
    /// Live particles of every system together, each as of its newest
    /// step whose readback has arrived ([`Simulation::live`]).
    pub live: u64,
}

/// An effect playing in a view: its simulation, its renderer, the orbit
/// camera and whether it is paused.
pub struct Playback {
    compiled: Compiled,
    sim: Simulation,
    renderer: Renderer,
    paths: DrawPaths,
    /// The camera the view is seen through.
    pub orbit: Orbit,
    /// Frames draw without stepping while paused.
    pub paused: bool,
    /// The parameters set since the start, applied again on restart.
    params: Vec<(String, Vec<f32>)>,
}

impl Playback {
    /// `compiled` on `gpu`, drawn at `options` by `paths` and seen through
    /// `orbit`. Creates the simulation and the renderer (see their `new`);
    /// a message when either cannot start.
    pub fn new(
        gpu: &Gpu,
        compiled: Compiled,
        options: RenderOptions,
        paths: DrawPaths,
        orbit: Orbit,
    ) -> Result<Playback, String> {
        let sim = Simulation::new(gpu, &compiled).map_err(|e| e.to_string())?;
        let renderer = Renderer::with_path(gpu, &compiled, options, paths.clone())
            .map_err(|e| e.to_string())?;
        Ok(Playback {
            compiled,
            sim,
            renderer,
            paths,
            orbit,
            paused: false,
            params: Vec::new(),
        })
    }

    /// The effect playing.
    pub fn compiled(&self) -> &Compiled {
        &self.compiled
    }

    /// Its simulation.
    pub fn sim(&self) -> &Simulation {
        &self.sim
    }

    /// Its renderer.
    pub fn renderer(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// The draw paths asked for.
    pub fn paths(&self) -> &DrawPaths {
        &self.paths
    }

    /// Starts the effect over, with the parameters as last set: a new
    /// simulation.
    pub fn restart(&mut self, gpu: &Gpu) -> Result<(), String> {
        let mut sim = Simulation::new(gpu, &self.compiled).map_err(|e| e.to_string())?;
        for (name, value) in &self.params {
            sim.set_param(name, value).map_err(|e| e.to_string())?;
        }
        self.sim = sim;
        Ok(())
    }

    /// Sets a parameter (no recompile), kept for restarts.
    pub fn set_param(&mut self, name: &str, value: &[f32]) -> Result<(), String> {
        self.sim.set_param(name, value).map_err(|e| e.to_string())?;
        self.params.retain(|(n, _)| n != name);
        self.params.push((name.to_string(), value.to_vec()));
        Ok(())
    }

    /// Waits for every step's readbacks (`Simulation::finish`, native
    /// only) and gives the live particles of every system after the last
    /// step: what a view that ends reports.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn finish(&mut self) -> Result<u64, String> {
        self.sim.finish().map_err(|e| e.to_string())?;
        Ok(self.sim.live())
    }

    /// A renderer for targets of `width` x `height` (the options and paths
    /// kept); the simulation goes on.
    pub fn resize(&mut self, gpu: &Gpu, width: u32, height: u32) -> Result<(), String> {
        let options = RenderOptions {
            width: width.max(1),
            height: height.max(1),
            ..*self.renderer.options()
        };
        self.renderer = Renderer::with_path(gpu, &self.compiled, options, self.paths.clone())
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// One frame onto `frame` (a surface's, configured at the renderer's
    /// size): steps by the effect's time step unless paused (waiting as
    /// `pacing` says), draws the simulation through the orbit camera,
    /// copies the picture onto the frame, calls `before_present` (a
    /// window's notice) and presents. Two submissions (the draw, the
    /// copy); allocates the frame's bind groups.
    pub fn frame(
        &mut self,
        gpu: &Gpu,
        blit: &Blit,
        frame: wgpu::SurfaceTexture,
        pacing: Pacing,
        before_present: impl FnOnce(),
    ) -> Result<FrameReport, String> {
        let dt = self.compiled.time_step;
        let stepped = match (self.paused, pacing) {
            (true, _) => false,
            (false, Pacing::Poll) => self.sim.try_step(dt).map_err(|e| e.to_string())?,
            #[cfg(not(target_arch = "wasm32"))]
            (false, Pacing::Wait) => {
                self.sim.step(dt).map_err(|e| e.to_string())?;
                true
            }
            #[cfg(target_arch = "wasm32")]
            (false, Pacing::Wait) => {
                return Err("a browser cannot wait for the GPU: use Pacing::Poll".into());
            }
        };
        let options = self.renderer.options();
        let aspect = options.width as f32 / options.height as f32;
        let camera = self.orbit.camera(aspect);
        self.renderer
            .draw(&mut self.sim, &camera)
            .map_err(|e| e.to_string())?;
        let view = frame.texture.create_view(&Default::default());
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        blit.record(gpu, &mut enc, self.renderer.color_view(), &view)?;
        gpu.queue().submit([enc.finish()]);
        before_present();
        gpu.queue().present(frame);
        gpu.check().map_err(|e| e.to_string())?;
        Ok(FrameReport {
            stepped,
            steps: self.sim.steps(),
            live: self.sim.live(),
        })
    }
}
