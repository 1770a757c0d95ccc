//! What a bake needs that does not depend on the mesh: the validated
//! shader module, its layouts, and one render pipeline per (format, nearest
//! or farthest layer, colour mask), made on first use and then kept. A
//! [`super::super::resources::DepthMaps`] holds one, so a rebake of a
//! deforming mesh (`Simulation::rebake`) only rasterises: it compiles no
//! shader and builds no pipeline.

use super::{Gpu, RuntimeError, internal, texture_format};
use crate::codegen::registry::{self, Resource};
use crate::depthmap::Format;
use crate::runtime::pipelines::shader_module;

/// A pipeline's key: the map's format, whether it keeps the farthest
/// fragment (a back layer), the colour write mask's bits.
type Key = (Format, bool, u32);

/// The bake's module, layouts and pipelines.
pub struct Baker {
    module: wgpu::ShaderModule,
    pub(super) bind_group_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    pipelines: Vec<(Key, wgpu::RenderPipeline)>,
}

impl Baker {
    /// The bake's shader (validated by naga) and layouts; no pipeline yet.
    /// Creates the shader module and layouts; submits nothing.
    pub fn new(gpu: &Gpu) -> Result<Baker, RuntimeError> {
        let device = &gpu.device();
        let validated = crate::codegen::bake::bake_module().map_err(internal)?;
        let module = shader_module(gpu, "depthmap bake", &validated.module);
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depthmap bake"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: registry::entry(Resource::Bake).binding,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depthmap bake"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        Ok(Baker {
            module,
            bind_group_layout,
            layout,
            pipelines: Vec::new(),
        })
    }

    /// How many pipelines have been made so far (each once).
    pub fn pipelines_made(&self) -> usize {
        self.pipelines.len()
    }

    /// The pipeline drawing into a `format` map, keeping the nearest or
    /// (`farthest`) the farthest fragment, writing the `mask` channels.
    pub(super) fn pipeline(
        &mut self,
        gpu: &Gpu,
        format: Format,
        farthest: bool,
        mask: wgpu::ColorWrites,
    ) -> wgpu::RenderPipeline {
        let key = (format, farthest, mask.bits());
        if let Some((_, p)) = self.pipelines.iter().find(|(k, _)| *k == key) {
            return p.clone();
        }
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
        let p = gpu
            .device()
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("depthmap bake"),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: 24,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(if farthest {
                        wgpu::CompareFunction::Greater
                    } else {
                        wgpu::CompareFunction::Less
                    }),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    // No entry point name ends in a digit: naga's WGSL
                    // writer (what wgpu hands a browser) would rename it.
                    entry_point: Some(match format {
                        Format::Float => "fs_float",
                        Format::Fixed8 => "fs_fixed_bytes",
                        Format::Fixed16 => "fs_fixed_shorts",
                    }),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: texture_format(format),
                        blend: None,
                        write_mask: mask,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
        self.pipelines.push((key, p.clone()));
        p
    }
}
