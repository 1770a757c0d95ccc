//! An app with its own window, device, camera, depth buffer and mesh (a
//! spinning cube with its own small shader) that draws a snowdrift effect
//! into its frame, depth-tested against the cube, by the same paths as
//! `snowdrift run` (the fountain by the compute splat).
//!
//! `cargo run --example embed_winit [EFFECT.ron] [--frames N [--screenshot PATH]]`
//!
//! What snowdrift needs from the app: its `wgpu::Device` and `Queue`
//! (`Gpu::from_device`), its target (`AppTarget`: size, colour format,
//! depth texture; `EffectRenderer::new`, `resize`), and, each frame, its
//! render pass (`EffectRenderer::draw`), then its encoder and views after
//! that pass (`EffectRenderer::composite`), and its camera matrices.

use std::borrow::Cow;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use glam::{Mat4, Vec3};
use snowdrift::render::{AppTarget, CameraMatrices, EffectRenderer, EmbedOptions};
use snowdrift::runtime::{Gpu, Simulation};
use wgpu::util::DeviceExt as _;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The app's own shader: a lit mesh. Validated by naga like snowdrift's.
const CUBE_WGSL: &str = r#"
struct Scene {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
}
@group(0) @binding(0) var<uniform> scene: Scene;

struct VertexOut {
    @builtin(position) position: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn cube_vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>) -> VertexOut {
    var out: VertexOut;
    out.position = scene.view_proj * scene.model * vec4<f32>(p, 1.0);
    out.normal = (scene.model * vec4<f32>(n, 0.0)).xyz;
    return out;
}

@fragment
fn cube_fs(in: VertexOut) -> @location(0) vec4<f32> {
    let light = normalize(vec3<f32>(0.4, 1.0, 0.6));
    let d = max(dot(normalize(in.normal), light), 0.0);
    return vec4<f32>(vec3<f32>(0.85, 0.4, 0.2) * (0.25 + 0.75 * d), 1.0);
}
"#;

fn cube_module() -> Result<naga::Module, String> {
    let module =
        naga::front::wgsl::parse_str(CUBE_WGSL).map_err(|e| e.emit_to_string(CUBE_WGSL))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(CUBE_WGSL))?;
    Ok(module)
}

/// A unit cube: 24 vertices (position, normal), 36 indices, outward faces.
fn cube() -> (Vec<[f32; 6]>, Vec<u16>) {
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0; 3];
            n[axis] = sign;
            let n = Vec3::from_array(n);
            let u = Vec3::from_array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]][axis]);
            let v = n.cross(u);
            let base = vertices.len() as u16;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let p = (n + u * a + v * b) * 0.5;
                vertices.push([p.x, p.y, p.z, n.x, n.y, n.z]);
            }
            // Counter-clockwise seen from outside.
            let ccw = u.cross(v).dot(n) > 0.0;
            let quad: [u16; 6] = if ccw {
                [0, 1, 2, 0, 2, 3]
            } else {
                [0, 2, 1, 0, 3, 2]
            };
            indices.extend(quad.iter().map(|i| base + i));
        }
    }
    (vertices, indices)
}

struct Cube {
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl Cube {
    fn new(device: &wgpu::Device, color: wgpu::TextureFormat) -> Result<Cube, String> {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("cube"),
            source: wgpu::ShaderSource::Naga(Cow::Owned(cube_module()?)),
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cube scene"),
            size: 128,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cube"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cube"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("cube"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("cube"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("cube_vs"),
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
                format: DEPTH,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("cube_fs"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: color,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let (v, i) = cube();
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cube vertices"),
            contents: bytemuck::cast_slice(&v),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cube indices"),
            contents: bytemuck::cast_slice(&i),
            usage: wgpu::BufferUsages::INDEX,
        });
        Ok(Cube {
            pipeline,
            uniform,
            group,
            vertices,
            indices,
            count: i.len() as u32,
        })
    }
}

/// Everything the app draws with.
struct Scene {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    depth: wgpu::Texture,
    cube: Cube,
    sim: Simulation,
    sprites: EffectRenderer,
    dt: f32,
    start: Instant,
    frames: u32,
}

/// The app's depth buffer. `COPY_SRC`: the compute paths copy it to test
/// their sprites against the app's meshes.
fn depth_texture(device: &wgpu::Device, w: u32, h: u32) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("app depth"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// What snowdrift draws into: the surface's format, the app's depth.
fn target<'a>(config: &wgpu::SurfaceConfiguration, depth: &'a wgpu::Texture) -> AppTarget<'a> {
    AppTarget {
        size: (config.width, config.height),
        color: config.format,
        depth: Some(depth),
        reversed_depth: false,
    }
}

impl Scene {
    fn new(event_loop: &ActiveEventLoop, compiled: &snowdrift::Compiled) -> Result<Scene, String> {
        let window = Arc::new(
            event_loop
                .create_window(
                    Window::default_attributes()
                        .with_title("snowdrift embedded in a winit app")
                        .with_inner_size(PhysicalSize::new(800u32, 600u32)),
                )
                .map_err(|e| e.to_string())?,
        );
        // The app's own instance, surface, adapter and device.
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| e.to_string())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| e.to_string())?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("app"),
            // Snowdrift's passes bind several storage buffers: ask for what
            // the adapter has.
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| e.to_string())?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or("the surface is not supported by the adapter")?;
        config.present_mode = wgpu::PresentMode::Fifo;
        // For `--screenshot`: the surface's texture copied out, if it can be.
        if surface
            .get_capabilities(&adapter)
            .usages
            .contains(wgpu::TextureUsages::COPY_SRC)
        {
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        surface.configure(&device, &config);

        // Snowdrift on the app's device: a simulation and its sprites for
        // the app's target formats.
        let gpu = Gpu::from_device(device.clone(), queue.clone());
        let sim = Simulation::new(&gpu, compiled).map_err(|e| e.to_string())?;
        let depth = depth_texture(&device, config.width, config.height);
        let sprites = EffectRenderer::new(
            &gpu,
            compiled,
            target(&config, &depth),
            &EmbedOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        let cube = Cube::new(&device, config.format)?;
        Ok(Scene {
            depth,
            window,
            surface,
            config,
            device,
            queue,
            cube,
            sim,
            sprites,
            dt: compiled.time_step,
            start: Instant::now(),
            frames: 0,
        })
    }

    /// Copies the frame out of the surface's texture and writes a PNG.
    fn save(&self, texture: &wgpu::Texture, path: &std::path::Path) -> Result<(), String> {
        if !self.config.usage.contains(wgpu::TextureUsages::COPY_SRC) {
            return Err("this surface cannot be copied from".into());
        }
        let (w, h) = (self.config.width, self.config.height);
        let row = (w * 4).div_ceil(256) * 256;
        let buf = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("screenshot"),
            size: (row * h) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            texture.size(),
        );
        self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        buf.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r.is_ok());
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| e.to_string())?;
        if !rx.recv().unwrap_or(false) {
            return Err("the screenshot did not map".into());
        }
        let bgra = matches!(
            self.config.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        {
            let view = buf.get_mapped_range(..).map_err(|e| e.to_string())?;
            for r in view.chunks_exact(row as usize).take(h as usize) {
                for p in r[..(w * 4) as usize].chunks_exact(4) {
                    let [a, b, c] = if bgra {
                        [p[2], p[1], p[0]]
                    } else {
                        [p[0], p[1], p[2]]
                    };
                    rgba.extend_from_slice(&[a, b, c, 255]);
                }
            }
        }
        let img =
            snowdrift::render::Image::new(w, h, rgba).ok_or("a readback of the wrong size")?;
        snowdrift::io::write_atomic(path, &img.to_png()?).map_err(|e| e.to_string())?;
        println!("saved {}", path.display());
        Ok(())
    }

    fn resize(&mut self, size: PhysicalSize<u32>) -> Result<(), String> {
        self.config.width = size.width.max(1);
        self.config.height = size.height.max(1);
        self.surface.configure(&self.device, &self.config);
        self.depth = depth_texture(&self.device, self.config.width, self.config.height);
        self.sprites
            .resize(target(&self.config, &self.depth))
            .map_err(|e| e.to_string())
    }

    fn frame(&mut self, screenshot: Option<&std::path::Path>) -> Result<(), String> {
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        self.sim.step(self.dt).map_err(|e| e.to_string())?;

        // The app's camera: a slow orbit around the fountain, looking at
        // the cube that the water falls past.
        let t = self.start.elapsed().as_secs_f32();
        let eye = Vec3::new(5.0 * (t * 0.2).sin(), 2.5, 5.0 * (t * 0.2).cos());
        let target = Vec3::new(0.0, 1.2, 0.0);
        let aspect = self.config.width as f32 / self.config.height as f32;
        let camera = CameraMatrices {
            view: glam::camera::rh::view::look_at_mat4(eye, target, Vec3::Y),
            proj: glam::camera::rh::proj::directx::perspective(
                45f32.to_radians(),
                aspect,
                0.05,
                100.0,
            ),
            eye,
        };
        let model = Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0))
            * Mat4::from_rotation_y(t)
            * Mat4::from_rotation_x(t * 0.7)
            * Mat4::from_scale(Vec3::splat(0.6));
        let mut scene = [0f32; 32];
        scene[..16].copy_from_slice(&(camera.proj * camera.view).to_cols_array());
        scene[16..].copy_from_slice(&model.to_cols_array());
        self.queue
            .write_buffer(&self.cube.uniform, 0, bytemuck::cast_slice(&scene));

        let view = texture.texture.create_view(&Default::default());
        let depth = self.depth.create_view(&Default::default());
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("app frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.02,
                            g: 0.02,
                            b: 0.05,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth,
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
            // The app's mesh first (it writes depth)...
            pass.set_pipeline(&self.cube.pipeline);
            pass.set_bind_group(0, &self.cube.group, &[]);
            pass.set_vertex_buffer(0, self.cube.vertices.slice(..));
            pass.set_index_buffer(self.cube.indices.slice(..), wgpu::IndexFormat::Uint16);
            pass.draw_indexed(0..self.cube.count, 0, 0..1);
            // ...then the effect's quads, in the same pass, hidden where the
            // cube is in front...
            self.sprites
                .draw(&mut pass, &self.sim, &camera)
                .map_err(|e| e.to_string())?;
        }
        // ...and after the pass its compute paths (the fountain's splat),
        // tested against the same depth, composited onto the same colour.
        self.sprites
            .composite(&mut encoder, &self.sim, &camera, &view, &depth)
            .map_err(|e| e.to_string())?;
        self.queue.submit([encoder.finish()]);
        if let Some(path) = screenshot {
            self.save(&texture.texture, path)?;
        }
        self.window.pre_present_notify();
        self.queue.present(texture);
        self.frames += 1;
        Ok(())
    }
}

struct App {
    compiled: snowdrift::Compiled,
    frames: Option<u32>,
    screenshot: Option<std::path::PathBuf>,
    scene: Option<Scene>,
    error: Option<String>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.scene.is_none() {
            match Scene::new(event_loop, &self.compiled) {
                Ok(s) => self.scene = Some(s),
                Err(e) => {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(scene) = &mut self.scene else { return };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                if let Err(e) = scene.resize(size) {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::RedrawRequested => {
                let last = self.frames.is_some_and(|n| scene.frames + 1 >= n);
                let shot = self.screenshot.as_deref().filter(|_| last);
                if let Err(e) = scene.frame(shot) {
                    self.error = Some(e);
                    event_loop.exit();
                } else if self.frames.is_some_and(|n| scene.frames >= n) {
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.set_control_flow(ControlFlow::Poll);
        if let Some(scene) = &self.scene {
            scene.window.request_redraw();
        }
    }
}

fn main() -> ExitCode {
    let mut path = "pipelines/fountain.ron".to_string();
    let mut frames = None;
    let mut screenshot = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--frames" {
            frames = args.next().and_then(|n| n.parse::<u32>().ok());
        } else if a == "--screenshot" {
            screenshot = args.next().map(std::path::PathBuf::from);
        } else {
            path = a;
        }
    }
    match run(&path, frames, screenshot) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{path}: error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run(
    path: &str,
    frames: Option<u32>,
    screenshot: Option<std::path::PathBuf>,
) -> Result<(), String> {
    let file = snowdrift::SourceFile::read(path.as_ref()).map_err(|e| e.to_string())?;
    let compiled = snowdrift::compile(&file)
        .map_err(|d| snowdrift::diag::render_all(&d, &file))?
        .compiled;
    let event_loop = EventLoop::new().map_err(|e| e.to_string())?;
    let mut app = App {
        compiled,
        frames,
        screenshot,
        scene: None,
        error: None,
    };
    event_loop.run_app(&mut app).map_err(|e| e.to_string())?;
    match app.error {
        Some(e) => Err(e),
        None => {
            if let Some(s) = &app.scene {
                println!("drew {} frames", s.frames);
            }
            Ok(())
        }
    }
}
