//! The colliders drawn as simply shaded solids ([`Solids`]), of every
//! system of the effect, before the sprites into the same colour and depth
//! targets, so sprites are depth-tested against them. The shader is
//! `shaders/solids.wgsl` through [`crate::codegen::solids`] (validated,
//! its bindings from the registry); a movable collider is drawn where the
//! app last placed it, a rebaked mesh collider with its new vertices.

use glam::Vec3;

use super::RenderError;
use super::scene;
use crate::codegen::Compiled;
use crate::codegen::registry::Resource;
use crate::runtime::pipelines;
use crate::runtime::{Gpu, RunningSystem};

/// Bytes of one placement (a `mat4x4<f32>`).
const PLACEMENT: u64 = 64;

/// The colliders' pipeline, mesh and placements.
pub(crate) struct Solids {
    pipeline: wgpu::RenderPipeline,
    groups: Vec<wgpu::BindGroup>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Each collider's indices and its placement (0: the identity, 1 + i:
    /// movable collider i of the effect, systems in order), drawn as that
    /// instance.
    parts: Vec<(std::ops::Range<u32>, u32)>,
    /// The placements (`SolidPlacements`), rewritten each draw from the
    /// systems' collider transforms.
    placements: wgpu::Buffer,
    /// Where the plane patches are centred and how large (the scene's).
    around: Vec3,
    extent: f32,
    /// Each system's rebake count the mesh was made for.
    rebakes: Vec<u64>,
}

impl Solids {
    /// The colliders of every system of `compiled`, drawn into targets of
    /// `color` and `depth` formats with `camera`; `None` when no system
    /// has a collider. Allocates the vertex, index, uniform and placement
    /// buffers and creates the pipeline and its groups; submits nothing.
    pub(crate) fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        camera: &wgpu::Buffer,
        color: wgpu::TextureFormat,
        depth: crate::runtime::pipelines::DepthTarget,
    ) -> Result<Option<Solids>, RenderError> {
        let mut bounds = scene::scene_bounds(compiled.irs());
        scene::drop_onto_planes(compiled.irs(), &mut bounds);
        let extent = (bounds.size().max_element() * 3.0).max(4.0);
        let around = bounds.center();
        let irs: Vec<_> = compiled.irs().collect();
        let mesh = scene::effect_collider_mesh(&irs, around, extent, &|_, _| None);
        if mesh.indices.is_empty() {
            return Ok(None);
        }
        let device = gpu.device();
        use wgpu::util::DeviceExt as _;
        let hand = crate::codegen::solids::module().map_err(RenderError::Shader)?;
        let module = pipelines::shader_module(gpu, hand.name, &hand.validated.module);
        let light = compiled.light;
        let [x, y, z] = light.direction;
        let uniform = crate::structs::Solid {
            color: [0.55, 0.56, 0.6, light.ambient],
            light: [x, y, z, 0.0],
        };
        let solid = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("solid"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        // The identity, then one placement per movable collider.
        let movable: u64 = irs.iter().map(|fx| fx.movable_colliders.len() as u64).sum();
        let placements = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("solid placements"),
            size: (1 + movable) * PLACEMENT,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layouts = pipelines::bind_group_layouts(gpu, hand.name, &hand.bindings);
        let groups = (0..layouts.len() as u32)
            .map(|g| {
                pipelines::bind_group_of(
                    gpu,
                    hand.name,
                    &hand.bindings,
                    g,
                    &layouts[g as usize],
                    |r| match r {
                        Resource::Camera => Some(camera.as_entire_binding()),
                        Resource::SolidUniform => Some(solid.as_entire_binding()),
                        Resource::SolidPlacements => Some(placements.as_entire_binding()),
                        _ => None,
                    },
                )
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(RenderError::runtime)?;
        let pipeline_layout = pipelines::pipeline_layout(gpu, hand.name, &layouts);
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("solids"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(crate::codegen::solids::VERTEX),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<[f32; 6]>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: depth.format,
                depth_write_enabled: Some(true),
                // Nearer, in the target's convention.
                depth_compare: Some(if depth.reversed {
                    wgpu::CompareFunction::Greater
                } else {
                    wgpu::CompareFunction::Less
                }),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(crate::codegen::solids::FRAGMENT),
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
            groups,
            vertices: empty(wgpu::BufferUsages::VERTEX),
            indices: empty(wgpu::BufferUsages::INDEX),
            parts: Vec::new(),
            placements,
            around,
            extent,
            rebakes: vec![0; irs.len()],
        };
        solids.set_mesh(gpu, &mesh);
        Ok(Some(solids))
    }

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

    /// Follows the systems: the mesh again after a rebake (new vertex and
    /// index buffers), and the movable colliders where the app last placed
    /// them (written through the queue).
    pub(crate) fn update(&mut self, gpu: &Gpu, systems: &[RunningSystem]) {
        let rebakes: Vec<u64> = systems.iter().map(RunningSystem::rebakes).collect();
        if rebakes != self.rebakes {
            let irs: Vec<_> = systems.iter().map(|s| &s.compiled().ir).collect();
            let mesh = scene::effect_collider_mesh(&irs, self.around, self.extent, &|i, k| {
                systems[i].rebaked_mesh(k).cloned()
            });
            self.set_mesh(gpu, &mesh);
            self.rebakes = rebakes;
        }
        let placements: Vec<glam::Mat4> = std::iter::once(glam::Mat4::IDENTITY)
            .chain(
                systems
                    .iter()
                    .flat_map(|s| s.collider_transforms().iter().copied()),
            )
            .take((self.placements.size() / PLACEMENT) as usize)
            .collect();
        gpu.queue()
            .write_buffer(&self.placements, 0, bytemuck::cast_slice(&placements));
    }

    /// Records the colliders into `pass`.
    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        for (g, group) in self.groups.iter().enumerate() {
            pass.set_bind_group(g as u32, group, &[]);
        }
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (indices, placement) in &self.parts {
            pass.draw_indexed(indices.clone(), 0, *placement..*placement + 1);
        }
    }
}
