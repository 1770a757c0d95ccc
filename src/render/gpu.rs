//! The offscreen renderer ([`Renderer`]): targets, pipelines, the draw
//! and the picture's readback. The other wgpu-facing files of `render` are
//! `splat.rs` (the compute splat), `embed.rs` (drawing into an app's pass),
//! `texture.rs`, `blit.rs` and `window.rs`; `camera.rs`, `view.rs`,
//! `scene.rs`, `image.rs` and `reload.rs` are pure Rust.
//!
//! What it uses of the runtime: the render pipeline built from the
//! description of the `Render` pass (`runtime::pipelines`), its group 0
//! over the simulation's buffers (`Simulation::render_bind_group`),
//! `draw_instances()` and `prepare_draw()`. Group 1 (the registry's `Camera`)
//! is the renderer's own.

use std::borrow::Cow;

use glam::Vec3;

use super::RenderError;
use super::camera::{Camera, CameraUniform, check_size_for_device};
use super::image::Image;
use super::post::{HDR_FORMAT, Post};
use super::scene;
use super::splat::{DrawPath, SplatPath};
use super::tiles::{TileStats, TilesPath};
use crate::codegen::Compiled;
use crate::codegen::solids;
use crate::runtime::pipelines::RenderPipeline;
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

struct Sprites {
    pipeline: RenderPipeline,
    camera_group: wgpu::BindGroup,
}

/// How one system of the effect is drawn.
struct SystemDraw {
    /// Its index among the simulation's systems.
    system: usize,
    sprites: Sprites,
    /// The compute splat, when this system is drawn by [`DrawPath::Splat`].
    splat: Option<SplatPath>,
    /// The tile compositor, when this system is drawn by [`DrawPath::Tiles`].
    tiles: Option<TilesPath>,
}

struct Solids {
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Each collider's indices and its placement (0: the identity, 1 + i:
    /// movable collider i), drawn as that instance.
    parts: Vec<(std::ops::Range<u32>, u32)>,
    /// The placements (`shaders/solids.wgsl`), rewritten each draw from
    /// the simulation's collider transforms.
    placements: wgpu::Buffer,
    /// Where the plane patches are centred and how large (the scene's).
    around: Vec3,
    extent: f32,
    /// The simulation's rebake count the buffers were made for.
    rebakes: u64,
}

impl Solids {
    /// The colliders' vertices, indices and parts, made again from `mesh`.
    fn set_mesh(&mut self, gpu: &Gpu, mesh: &scene::Mesh) {
        use wgpu::util::DeviceExt as _;
        self.vertices = gpu
            .device()
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("solid vertices"),
                contents: bytemuck::cast_slice(&mesh.vertices),
                usage: wgpu::BufferUsages::VERTEX,
            });
        self.indices = gpu
            .device()
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("solid indices"),
                contents: bytemuck::cast_slice(&mesh.indices),
                usage: wgpu::BufferUsages::INDEX,
            });
        self.parts = mesh
            .parts
            .iter()
            .map(|p| (p.indices.clone(), p.movable.map_or(0, |m| m + 1)))
            .collect();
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
    draws: Vec<SystemDraw>,
    /// The colliders drawn, and the index of the system they are of.
    solids: Option<(Solids, usize)>,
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

    /// [`Self::new`] drawing sprites by `path` ([`DrawPath::Auto`]: the
    /// compute splat for additive effects, quads otherwise).
    ///
    /// Allocates on the GPU: the HDR colour target, the 8-bit picture and
    /// the bloom's halved targets ([`super::post::Post::new`]), the depth
    /// target, a readback buffer of the picture (4 bytes a pixel, rows
    /// padded), the camera
    /// uniform, the sprite pipeline and its group (with the sprite texture,
    /// decoded on the CPU and uploaded through the queue), the colliders'
    /// pipeline and meshes when drawn, and the splat path's pipelines and
    /// buffers (an accumulation buffer per pixel, a list of the capacity's
    /// slots). Submits nothing; never waits.
    pub fn with_path(
        gpu: &Gpu,
        compiled: &Compiled,
        options: RenderOptions,
        path: DrawPath,
    ) -> Result<Renderer, RenderError> {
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
        let post = Post::new(gpu, (w, h), compiled.ir.bloom)?;
        // Copied into a buffer for the compute splat's depth test.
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

        // Colliders: a fixed shader naga validated (solids.rs), of the
        // first system that has any.
        let mut solids = None;
        if options.colliders {
            for (i, c) in compiled.systems().enumerate() {
                let mut bounds = scene::scene_bounds(&c.ir);
                scene::drop_onto_planes(&c.ir, &mut bounds);
                let extent = (bounds.size().max_element() * 3.0).max(4.0);
                let mesh = scene::collider_mesh(&c.ir, bounds.center(), extent);
                if !mesh.indices.is_empty() {
                    let module = solids::module().map_err(RenderError::Shader)?;
                    let mut s = make_solids(gpu, &camera, module, &mesh);
                    (s.around, s.extent) = (bounds.center(), extent);
                    solids = Some((s, i));
                    break;
                }
            }
        }

        // Each system that renders: its sprite pipeline (the render pass's
        // validated module and the state codegen described, built by the
        // runtime) and its splat where it is drawn so. `path` is the first
        // system's; the others are splatted where they can be, unless
        // `path` asks for quads.
        let mut draws = Vec::new();
        for (i, c) in compiled.systems().enumerate() {
            let Some((rp, camera_group)) =
                super::texture::sprite_pipeline(gpu, c, HDR_FORMAT, Some(DEPTH_FORMAT), &camera)?
            else {
                continue;
            };
            let path = match (i, path) {
                (0, p) | (_, p @ DrawPath::Quads) => p.resolve(c)?,
                _ => DrawPath::Auto.resolve(c)?,
            };
            let splat = match path {
                DrawPath::Splat => Some(SplatPath::new(
                    gpu,
                    c,
                    (w, h),
                    HDR_FORMAT,
                    (DEPTH_FORMAT, &depth),
                    solids.is_some(),
                    &camera,
                )?),
                _ => None,
            };
            let tiles = match path {
                DrawPath::Tiles => Some(TilesPath::new(
                    gpu,
                    c,
                    (w, h),
                    HDR_FORMAT,
                    (DEPTH_FORMAT, &depth),
                    solids.is_some(),
                    &camera,
                )?),
                _ => None,
            };
            draws.push(SystemDraw {
                system: i,
                sprites: Sprites {
                    pipeline: rp,
                    camera_group,
                },
                splat,
                tiles,
            });
        }
        if draws.is_empty() {
            return Err(RenderError::NoSprites);
        }

        let padded_row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render readback"),
            size: padded_row as u64 * h as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let depth_view = depth.create_view(&Default::default());
        gpu.check().map_err(|e| RenderError::Gpu(e.to_string()))?;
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

    /// How this renderer draws sprites.
    pub fn path(&self) -> DrawPath {
        if self.draws[0].splat.is_some() {
            DrawPath::Splat
        } else if self.draws[0].tiles.is_some() {
            DrawPath::Tiles
        } else {
            DrawPath::Quads
        }
    }

    /// What the tile compositor counted in the last draw of the first
    /// system (whether it fell back to the quads, its pairs and longest
    /// list); `None` on another path. Blocks until the GPU is done with
    /// the draw.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn tile_stats(&self) -> Option<Result<TileStats, RenderError>> {
        self.draws[0].tiles.as_ref().map(|t| t.stats(&self.gpu))
    }

    /// [`Self::tile_stats`] without waiting: take it with
    /// [`Readback::try_take`] (before the next request).
    pub fn request_tile_stats(&self) -> Option<Readback<TileStats>> {
        self.draws[0]
            .tiles
            .as_ref()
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

    /// Draws the simulation's current state (colliders, then sprites) into
    /// the offscreen target and submits the work; no readback, never waits.
    /// Writes the globals, camera and collider placements through the
    /// queue, creates the frame's bind groups over the simulation's
    /// buffers, and after a [`Simulation::rebake`] uploads the colliders'
    /// meshes again (new vertex and index buffers). One submission.
    pub fn draw(&mut self, sim: &mut Simulation, camera: &Camera) -> Result<(), RenderError> {
        let device = &self.gpu.device();
        let systems: Vec<&Simulation> = sim.systems().collect();
        // Globals for now (a stateless effect's closed form reads the time).
        for sys in &systems {
            sys.prepare_draw()
                .map_err(|e| RenderError::Gpu(e.to_string()))?;
        }
        self.gpu
            .queue()
            .write_buffer(&self.camera, 0, bytemuck::bytes_of(&camera.uniform()));
        if let Some((s, i)) = &mut self.solids
            && let Some(sys) = systems.get(*i)
        {
            // A rebaked mesh collider with its new vertices.
            if s.rebakes != sys.rebakes() {
                let mesh =
                    scene::collider_mesh_with(&sys.compiled().ir, s.around, s.extent, &|k| {
                        sys.rebaked_mesh(k).cloned()
                    });
                s.set_mesh(&self.gpu, &mesh);
                s.rebakes = sys.rebakes();
            }
            // Movable colliders where the app last placed them.
            let placements: Vec<glam::Mat4> = std::iter::once(glam::Mat4::IDENTITY)
                .chain(sys.collider_transforms().iter().copied())
                .take((s.placements.size() / 64) as usize)
                .collect();
            self.gpu
                .queue()
                .write_buffer(&s.placements, 0, bytemuck::cast_slice(&placements));
        }
        // Group 0 of each system's quads over the buffer its last step
        // wrote (the registry's roles).
        let mut groups = Vec::new();
        for d in &self.draws {
            let sys = systems.get(d.system).ok_or_else(|| {
                RenderError::Gpu(format!(
                    "the simulation has {} systems; this renderer draws {}",
                    systems.len(),
                    d.system + 1
                ))
            })?;
            let group = sys
                .render_bind_group(&d.sprites.pipeline)
                .map_err(|e| RenderError::Gpu(e.to_string()))?
                .ok_or(RenderError::NoSprites)?;
            groups.push((group, sys.draw_instances()));
        }
        let [r, g, b] = self.options.background;
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: self.post.hdr_view(),
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: r as f64,
                            g: g as f64,
                            b: b as f64,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some((s, _)) = &self.solids {
                pass.set_pipeline(&s.pipeline);
                pass.set_bind_group(0, &s.group, &[]);
                pass.set_vertex_buffer(0, s.vertices.slice(..));
                pass.set_index_buffer(s.indices.slice(..), wgpu::IndexFormat::Uint32);
                for (indices, placement) in &s.parts {
                    pass.draw_indexed(indices.clone(), 0, *placement..*placement + 1);
                }
            }
            for (d, (group, instances)) in self.draws.iter().zip(&groups) {
                // The splat and tile paths draw sprites after this pass
                // (render/splat.rs, render/tiles.rs).
                if d.splat.is_none() && d.tiles.is_none() && *instances > 0 {
                    pass.set_pipeline(&d.sprites.pipeline.pipeline);
                    pass.set_bind_group(0, group, &[]);
                    pass.set_bind_group(1, &d.sprites.camera_group, &[]);
                    let per_instance = d.sprites.pipeline.state.vertices_per_instance;
                    pass.draw(0..per_instance, 0..*instances);
                }
            }
        }
        for d in &self.draws {
            if let (Some(s), Some(sys)) = (&d.splat, systems.get(d.system)) {
                s.set_weight_depth(&self.gpu, camera);
                let targets = (self.post.hdr_view(), &self.depth_view);
                s.encode(&self.gpu, sys, &mut enc, sys.draw_range(), targets)?;
            }
        }
        for (d, (group, _)) in self.draws.iter().zip(&groups) {
            if let (Some(t), Some(sys)) = (&d.tiles, systems.get(d.system)) {
                let targets = (self.post.hdr_view(), &self.depth_view);
                let quads = (&d.sprites.pipeline, group, &d.sprites.camera_group);
                t.encode(&self.gpu, sys, &mut enc, targets, quads)?;
            }
        }
        self.post.record(&mut enc);
        self.gpu.queue().submit([enc.finish()]);
        self.gpu
            .check()
            .map_err(|e| RenderError::Gpu(e.to_string()))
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
            .map_err(|e| RenderError::Gpu(e.to_string()))?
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

fn make_solids(
    gpu: &Gpu,
    camera: &wgpu::Buffer,
    module: naga::Module,
    mesh: &scene::Mesh,
) -> Solids {
    use wgpu::util::DeviceExt as _;
    let device = &gpu.device();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("solids"),
        source: wgpu::ShaderSource::Naga(Cow::Owned(module)),
    });
    let light = Vec3::new(0.4, 1.0, 0.6).normalize();
    let uniform = crate::structs::Solid {
        color: [0.55, 0.56, 0.6, 0.35],
        light: [light.x, light.y, light.z, 0.0],
    };
    let solid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("solid"),
        contents: bytemuck::bytes_of(&uniform),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let entry = |binding: u32, visibility| wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    // The identity, then one placement per movable collider.
    let movable = mesh.parts.iter().filter_map(|p| p.movable).max();
    let placements = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("solid placements"),
        size: (movable.map_or(1, |m| m as u64 + 2)) * 64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("solids"),
        entries: &[
            entry(0, wgpu::ShaderStages::VERTEX),
            entry(1, wgpu::ShaderStages::FRAGMENT),
            wgpu::BindGroupLayoutEntry {
                binding: 2,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Storage { read_only: true },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("solids"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: camera.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: solid.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: placements.as_entire_binding(),
            },
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("solids"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("solids"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some(solids::VERTEX),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 24,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(solids::FRAGMENT),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: HDR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    });
    let empty = |usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("solids"),
            size: 4,
            usage,
            mapped_at_creation: false,
        })
    };
    let mut solids = Solids {
        pipeline,
        group,
        vertices: empty(wgpu::BufferUsages::VERTEX),
        indices: empty(wgpu::BufferUsages::INDEX),
        parts: Vec::new(),
        placements,
        around: Vec3::ZERO,
        extent: 0.0,
        rebakes: 0,
    };
    solids.set_mesh(gpu, mesh);
    solids
}
