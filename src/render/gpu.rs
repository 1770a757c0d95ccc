//! The offscreen renderer ([`Renderer`]): targets, pipelines, the draw
//! and the picture's readback. The other wgpu-facing files of `render`
//! are `frame.rs` (every system drawn into a target, shared with
//! `embed.rs`), `draw_path.rs` (the paths and what the compute paths share),
//! `splat.rs` and `tiles.rs` (the compute paths), `solids.rs` (the
//! colliders), `embed.rs` (drawing into an app's pass), `texture.rs`,
//! `post.rs`, `blit.rs` and `window.rs`; `camera.rs`, `view.rs`,
//! `scene.rs`, `image.rs` and `reload.rs` are pure Rust.
//!
//! What it uses of the runtime: the render pipeline built from the
//! description of each system's `Render` pass (`runtime::pipelines`), its
//! group 0 over the system's buffers (`RunningSystem::render_bind_group`),
//! `draw_instances()` and `prepare_draw()`. Group 1 (the registry's
//! `Camera`) is the renderer's own.

use super::RenderError;
use super::camera::{Camera, CameraUniform, check_size_for_device};
use super::draw_path::{Cuts, DrawPath, cleared_pass};
use super::frame::{DrawTarget, SystemDraws};
use super::image::Image;
use super::post::{HDR_FORMAT, Post};
use super::solids::Solids;
use super::tiles::TileForm;
use super::tiles::TileStats;
use crate::codegen::Compiled;
use crate::runtime::readback::Readback;
use crate::runtime::{Gpu, Simulation};

/// The picture's format: 8-bit RGBA, tone-mapped from the HDR target
/// ([`super::post::HDR_FORMAT`]), read back as is.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// The depth attachment's format (the splat path copies it to a buffer).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// How a picture is made: its size and background.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Width in pixels (at least 1).
    pub width: u32,
    /// Height in pixels (at least 1).
    pub height: u32,
    /// Linear RGB, each 0..1.
    pub background: [f32; 3],
    /// Draw the colliders as solids.
    pub colliders: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 360,
            background: [0.02, 0.02, 0.04],
            colliders: true,
        }
    }
}

/// Which path each system is drawn by: one for every system, or one
/// by system's name where it is given.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DrawPaths {
    /// The path of every system not named in `systems`.
    pub all: DrawPath,
    /// Paths by system name.
    pub systems: Vec<(String, DrawPath)>,
    /// The tile compositor's form, for every system it draws.
    pub tile_form: TileForm,
}

impl DrawPaths {
    /// `path` for system `name`, `self.all` for every other system.
    pub fn with(mut self, name: &str, path: DrawPath) -> DrawPaths {
        self.systems.retain(|(n, _)| n != name);
        self.systems.push((name.to_string(), path));
        self
    }

    /// The same paths, with the tile compositor in `form`.
    pub fn with_tile_form(mut self, form: TileForm) -> DrawPaths {
        self.tile_form = form;
        self
    }

    /// The path asked for system `name`.
    pub fn of(&self, name: &str) -> DrawPath {
        self.systems
            .iter()
            .find(|(n, _)| n == name)
            .map_or(self.all, |(_, p)| *p)
    }
}

impl From<DrawPath> for DrawPaths {
    fn from(all: DrawPath) -> DrawPaths {
        DrawPaths {
            all,
            systems: Vec::new(),
            tile_form: TileForm::Auto,
        }
    }
}

/// Draws one effect's sprites (and its colliders) offscreen and reads the
/// picture back.
pub struct Renderer {
    gpu: Gpu,
    options: RenderOptions,
    /// The HDR target, the picture and the tone map (and bloom) between.
    post: Post,
    depth_view: wgpu::TextureView,
    camera: wgpu::Buffer,
    /// Every system that renders, in file order.
    draws: SystemDraws,
    /// Every system's colliders, when drawn and there are any.
    solids: Option<Solids>,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Renderer {
    /// Targets and pipelines for `compiled` at `options`' size. Fails when
    /// the effect has no `render`, or the size exceeds the device.
    /// Allocates as [`Self::with_path`] does.
    pub fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        options: RenderOptions,
    ) -> Result<Renderer, RenderError> {
        Self::with_path(gpu, compiled, options, DrawPath::Auto)
    }

    /// [`Self::new`] drawing each system by the path `paths` asks for it
    /// (a [`DrawPath`] for every system, or [`DrawPaths`] by name;
    /// [`DrawPath::Auto`]: the compute splat for additive systems, the tile
    /// compositor for ordered alpha, quads otherwise). A path a system
    /// does not have is an error naming the system ([`RenderError::Path`]).
    ///
    /// Allocates on the GPU: the HDR colour target, the 8-bit picture and
    /// the bloom's halved targets ([`super::post::Post::new`]), the depth
    /// target, a readback buffer of the picture (4 bytes a pixel, rows
    /// padded), the camera uniform, each system's sprite pipeline and
    /// group (with its sprite texture, decoded on the CPU and uploaded
    /// through the queue) and its compute path's pipelines and buffers, and
    /// the colliders' pipeline and meshes when drawn. Submits nothing;
    /// never waits.
    pub fn with_path(
        gpu: &Gpu,
        compiled: &Compiled,
        options: RenderOptions,
        paths: impl Into<DrawPaths>,
    ) -> Result<Renderer, RenderError> {
        let paths = paths.into();
        let device = &gpu.device();
        let (w, h) = (options.width, options.height);
        if w == 0 || h == 0 {
            return Err(RenderError::Size(format!(
                "--size {w}x{h}: width and height must be at least 1 pixel"
            )));
        }
        check_size_for_device((w, h), device.limits().max_texture_dimension_2d)
            .map_err(RenderError::Size)?;
        // The HDR target drawn into and the 8-bit picture it is tone-mapped to.
        let post = Post::new(gpu, (w, h), compiled.bloom)?;
        // Copied into a buffer for the compute paths' depth test.
        let depth = super::post::texture(
            gpu,
            "render depth",
            (w, h),
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let camera = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let solids = if options.colliders {
            Solids::new(gpu, compiled, &camera, HDR_FORMAT, DEPTH_FORMAT.into())?
        } else {
            None
        };
        // Each system that renders: its sprite pipeline and its compute
        // path where it is drawn so, over the colliders' depth.
        let target = DrawTarget {
            size: (w, h),
            color: HDR_FORMAT,
            depth: Some(DEPTH_FORMAT.into()),
            drawn_first: solids.is_some().then_some(&depth),
        };
        let draws = SystemDraws::new(gpu, compiled, &paths, target, &camera)?;

        let padded_row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render readback"),
            size: padded_row as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let depth_view = depth.create_view(&Default::default());
        gpu.check().map_err(RenderError::runtime)?;
        Ok(Renderer {
            gpu: gpu.clone(),
            options,
            post,
            depth_view,
            camera,
            draws,
            solids,
            readback,
            padded_row,
        })
    }

    /// How each system that renders is drawn, by name, in file order.
    pub fn paths(&self) -> Vec<(&str, DrawPath)> {
        self.draws.paths()
    }

    /// How system `name` is drawn; `None` when it does not render (or the
    /// effect has no such system).
    pub fn path(&self, name: &str) -> Option<DrawPath> {
        self.draws.path(name)
    }

    /// What the tile compositor counted in the last draw of system `name`
    /// (whether it fell back to the quads, its pairs and longest list);
    /// `None` where that system is drawn by another path. Blocks until the
    /// GPU is done with the draw.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn tile_stats(&self, name: &str) -> Option<Result<TileStats, RenderError>> {
        self.draws.tiles_of(name).map(|t| t.stats(&self.gpu))
    }

    /// [`Self::tile_stats`] without waiting: take it with
    /// [`Readback::try_take`] (before the next request).
    pub fn request_tile_stats(&self, name: &str) -> Option<Readback<TileStats>> {
        self.draws
            .tiles_of(name)
            .map(|t| t.request_stats(&self.gpu))
    }

    /// The size and background it draws with.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The picture ([`COLOR_FORMAT`], tone-mapped) the last draw wrote:
    /// what the live window shows (copied onto its surface).
    pub fn color_view(&self) -> &wgpu::TextureView {
        self.post.picture_view()
    }

    /// Draws the simulation's current state (colliders, then each system's
    /// sprites) into the offscreen target and submits the work; no
    /// readback, never waits. Writes the globals, camera and collider
    /// placements through the queue, creates the frame's bind groups over
    /// the systems' buffers, and after a rebake uploads the colliders'
    /// meshes again (new vertex and index buffers). One submission.
    pub fn draw(&mut self, sim: &mut Simulation, camera: &Camera) -> Result<(), RenderError> {
        self.draw_cut(sim, camera, &mut Cuts::none())
    }

    /// [`Self::draw`], cut into parts at `cuts` (the benchmarks' per-pass
    /// table submits and times each part: `scene` (the clear, colliders and
    /// quads), each compute path's parts, `tone map`).
    pub(crate) fn draw_cut(
        &mut self,
        sim: &mut Simulation,
        camera: &Camera,
        cuts: &mut Cuts<'_>,
    ) -> Result<(), RenderError> {
        let device = &self.gpu.device();
        let systems = sim.systems();
        // Globals for now (a stateless system's closed form reads the time).
        sim.prepare_draw().map_err(RenderError::runtime)?;
        self.gpu
            .queue()
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(&camera.uniform()));
        if let Some(s) = &mut self.solids {
            s.update(&self.gpu, systems);
        }
        let groups = self.draws.groups(systems)?;
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = cleared_pass(
                &mut enc,
                "frame",
                self.post.hdr_view(),
                self.options.background,
                &self.depth_view,
            );
            if let Some(s) = &self.solids {
                s.draw(&mut pass);
            }
            self.draws.draw_quads(&mut pass, &groups);
        }
        cuts.cut("scene", &mut enc);
        let targets = (self.post.hdr_view(), &self.depth_view);
        self.draws.composite(
            &self.gpu, systems, &mut enc, &groups, targets, camera.eye, cuts,
        )?;
        self.post.record(&mut enc);
        cuts.cut("tone map", &mut enc);
        self.gpu.queue().submit([enc.finish()]);
        self.gpu.check().map_err(RenderError::runtime)
    }

    /// Blocks until the GPU is done with everything submitted (`Gpu::wait`),
    /// not only this renderer's work.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn wait(&self) -> Result<(), RenderError> {
        self.gpu.wait().map_err(|e| RenderError::Gpu(e.to_string()))
    }

    /// Asks for the last drawn picture; never waits (take it with
    /// [`Readback::try_take`]). The staging buffer is this renderer's, so
    /// the readback must be taken (or dropped) before the next request.
    /// Submits the copy; allocates nothing.
    pub fn request_image(&mut self) -> Readback<Option<Image>> {
        let (w, h) = (self.options.width, self.options.height);
        let mut enc = self
            .gpu
            .device()
            .create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: self.post.picture(),
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        let padded_row = self.padded_row as usize;
        let bytes = self.readback.size();
        Readback::submit(&self.gpu, enc, &self.readback, bytes, move |view| {
            let mut rgba = Vec::with_capacity(w as usize * h as usize * 4);
            for row in view.chunks_exact(padded_row).take(h as usize) {
                rgba.extend_from_slice(&row[..w as usize * 4]);
            }
            // The target is opaque: alpha is coverage bookkeeping, not output.
            for p in rgba.chunks_exact_mut(4) {
                p[3] = 255;
            }
            Image::new(w, h, rgba)
        })
    }

    /// Reads the last drawn picture back (waits for it): submits the copy
    /// into this renderer's readback buffer and blocks until it maps.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn read_image(&mut self) -> Result<Image, RenderError> {
        let gpu = self.gpu.clone();
        crate::runtime::blocking::wait(&gpu, &mut self.request_image())
            .map_err(RenderError::runtime)?
            .ok_or_else(|| RenderError::Gpu("a readback of the wrong size".into()))
    }

    /// [`Self::draw`] then [`Self::read_image`]: two submissions, then
    /// blocks until the picture is back.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn render(&mut self, sim: &mut Simulation, camera: &Camera) -> Result<Image, RenderError> {
        self.draw(sim, camera)?;
        self.read_image()
    }
}
