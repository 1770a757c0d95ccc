//! The toolkit every wgpu object of a compiled pass is made with: the one
//! shader module ([`shader_module`]: a module naga validated, never text
//! parsed again), compute pipelines ([`ComputePipeline`]) and render
//! pipelines ([`render_pipeline`]) of a compiled pass, bind group layouts
//! from each binding's kind (buffer, texture, storage texture, sampler)
//! and stages, and bind groups over whatever resolves the registry's
//! roles ([`bind_group`]). The simulation, the renderer's draw paths, the
//! bake and the benchmark all make theirs here.

use std::borrow::Cow;

use super::RuntimeError;
use super::device::Gpu;
use super::resources::Buffers;
use super::schedule::State;
use crate::codegen::CompiledPass;
use crate::codegen::desc::{
    Access, BindingDesc, BindingKind, PassDesc, PassKind, RenderState, Resource, SampleType, Stage,
    StorageFormat, TextureAccess, TextureDimension, Topology,
};
use crate::ir::Blend;

/// A compute pipeline of a compiled pass, with its bind group layouts.
pub struct ComputePipeline {
    /// The pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Its bind group layouts, by group number.
    pub layouts: Vec<wgpu::BindGroupLayout>,
    /// Threads per workgroup along x (naga's `@workgroup_size`).
    pub workgroup: u32,
    /// The pass it runs.
    pub desc: PassDesc,
}

impl ComputePipeline {
    /// The pipeline of `pass`, a compute pass. Creates a shader module,
    /// layouts and the pipeline; submits nothing.
    pub fn new(gpu: &Gpu, pass: &CompiledPass) -> Result<ComputePipeline, RuntimeError> {
        let d = &pass.desc;
        let PassKind::Compute {
            entry_point,
            workgroup_size,
            ..
        } = &d.kind
        else {
            return Err(RuntimeError::Internal(format!(
                "pass `{}` is not a compute pass",
                d.name
            )));
        };
        let module = shader_module(gpu, &d.name, &pass.validated.module);
        let layouts = bind_group_layouts(gpu, &d.name, &d.bindings);
        let layout = pipeline_layout(gpu, &d.name, &layouts);
        let pipeline = gpu
            .device()
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(&d.name),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(entry_point),
                compilation_options: Default::default(),
                cache: None,
            });
        Ok(ComputePipeline {
            pipeline,
            layouts,
            workgroup: workgroup_size[0].max(1),
            desc: d.clone(),
        })
    }

    /// Bind group `group` over what `resolve` gives for each binding's
    /// role ([`bind_group`]); `None` when the pass binds nothing there.
    pub fn group<'a>(
        &self,
        gpu: &Gpu,
        group: u32,
        resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<Option<wgpu::BindGroup>, RuntimeError> {
        group_of(gpu, &self.desc, &self.layouts, group, resolve)
    }
}

/// A simulation's compute pass ready to dispatch: its pipeline and group 0
/// over the system's buffers for either current state.
pub struct ComputePass {
    /// The pass's pipeline.
    pub pipeline: wgpu::ComputePipeline,
    /// Bind group 0 by which state buffer is current.
    pub groups: [wgpu::BindGroup; 2],
    /// Threads per workgroup along x.
    pub workgroup: u32,
}

/// A render pipeline and its bind group layouts (index = group number), for
/// a renderer to bind the simulation's group 0 and its own per-view group 1.
pub struct RenderPipeline {
    /// The pipeline.
    pub pipeline: wgpu::RenderPipeline,
    /// Its bind group layouts, by group number.
    pub layouts: Vec<wgpu::BindGroupLayout>,
    /// The draw state codegen described (blend, depth, vertices per
    /// instance).
    pub state: RenderState,
    /// The pass it draws.
    pub desc: PassDesc,
}

impl RenderPipeline {
    /// Bind group `group` over what `resolve` gives for each binding's
    /// role ([`bind_group`]); `None` when the pass binds nothing there.
    pub fn group<'a>(
        &self,
        gpu: &Gpu,
        group: u32,
        resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<Option<wgpu::BindGroup>, RuntimeError> {
        group_of(gpu, &self.desc, &self.layouts, group, resolve)
    }

    /// Every group `0..layouts.len()` over `resolve` (a group the pass
    /// declares but does not use is empty).
    pub fn groups<'a>(
        &self,
        gpu: &Gpu,
        resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<Vec<wgpu::BindGroup>, RuntimeError> {
        (0..self.layouts.len() as u32)
            .map(|g| bind_group(gpu, &self.desc, g, &self.layouts[g as usize], &resolve))
            .collect()
    }
}

fn view_dimension(d: TextureDimension) -> wgpu::TextureViewDimension {
    match d {
        TextureDimension::D2 => wgpu::TextureViewDimension::D2,
        TextureDimension::D2Array => wgpu::TextureViewDimension::D2Array,
        TextureDimension::Cube => wgpu::TextureViewDimension::Cube,
    }
}

/// The wgpu binding type of a binding's kind (pure).
pub fn binding_type(kind: BindingKind) -> wgpu::BindingType {
    match kind {
        BindingKind::Buffer { access } => wgpu::BindingType::Buffer {
            ty: match access {
                Access::Uniform => wgpu::BufferBindingType::Uniform,
                Access::StorageRead => wgpu::BufferBindingType::Storage { read_only: true },
                Access::StorageReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
            },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        BindingKind::Texture { dimension, sample } => wgpu::BindingType::Texture {
            sample_type: match sample {
                SampleType::Float { filterable } => wgpu::TextureSampleType::Float { filterable },
                SampleType::Depth => wgpu::TextureSampleType::Depth,
                SampleType::Uint => wgpu::TextureSampleType::Uint,
            },
            view_dimension: view_dimension(dimension),
            multisampled: false,
        },
        BindingKind::StorageTexture {
            dimension,
            format,
            access,
        } => wgpu::BindingType::StorageTexture {
            access: match access {
                TextureAccess::ReadOnly => wgpu::StorageTextureAccess::ReadOnly,
                TextureAccess::WriteOnly => wgpu::StorageTextureAccess::WriteOnly,
                TextureAccess::ReadWrite => wgpu::StorageTextureAccess::ReadWrite,
            },
            format: match format {
                StorageFormat::Rgba8Unorm => wgpu::TextureFormat::Rgba8Unorm,
                StorageFormat::Rgba16Float => wgpu::TextureFormat::Rgba16Float,
                StorageFormat::Rgba32Float => wgpu::TextureFormat::Rgba32Float,
                StorageFormat::R32Float => wgpu::TextureFormat::R32Float,
                StorageFormat::R32Uint => wgpu::TextureFormat::R32Uint,
            },
            view_dimension: view_dimension(dimension),
        },
        BindingKind::Sampler {
            comparison,
            filtering,
        } => wgpu::BindingType::Sampler(if comparison {
            wgpu::SamplerBindingType::Comparison
        } else if filtering {
            wgpu::SamplerBindingType::Filtering
        } else {
            wgpu::SamplerBindingType::NonFiltering
        }),
    }
}

fn visibility(stages: &[Stage]) -> wgpu::ShaderStages {
    stages
        .iter()
        .fold(wgpu::ShaderStages::NONE, |v, s| match s {
            Stage::Compute => v | wgpu::ShaderStages::COMPUTE,
            Stage::Vertex => v | wgpu::ShaderStages::VERTEX,
            Stage::Fragment => v | wgpu::ShaderStages::FRAGMENT,
        })
}

/// The bind group layout entry of a binding: its number, the stages that
/// see it and its type (pure).
pub fn layout_entry(b: &BindingDesc) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: b.binding,
        visibility: visibility(&b.stages),
        ty: binding_type(b.kind),
        count: None,
    }
}

/// One layout per group `0..=max` of `bindings` (empty groups included),
/// labelled after `name`. Creates the layouts on the device; submits
/// nothing.
pub fn bind_group_layouts(
    gpu: &Gpu,
    name: &str,
    bindings: &[BindingDesc],
) -> Vec<wgpu::BindGroupLayout> {
    let groups = bindings.iter().map(|b| b.group + 1).max().unwrap_or(0);
    (0..groups)
        .map(|g| {
            let entries: Vec<_> = bindings
                .iter()
                .filter(|b| b.group == g)
                .map(layout_entry)
                .collect();
            gpu.device()
                .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some(&format!("{name} group {g}")),
                    entries: &entries,
                })
        })
        .collect()
}

/// Hands a module naga validated (in [`crate::codegen`]) to wgpu: the one
/// place a shader module is created.
pub fn shader_module(gpu: &Gpu, label: &str, module: &naga::Module) -> wgpu::ShaderModule {
    gpu.device()
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Naga(Cow::Owned(module.clone())),
        })
}

/// A pipeline layout of `layouts`, in group order.
pub fn pipeline_layout(
    gpu: &Gpu,
    name: &str,
    layouts: &[wgpu::BindGroupLayout],
) -> wgpu::PipelineLayout {
    let refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
    gpu.device()
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(name),
            bind_group_layouts: &refs,
            immediate_size: 0,
        })
}

/// Bind group `group` of a pipeline made from `d` with `layouts` (index =
/// group number); `None` when the pass binds nothing there.
fn group_of<'a>(
    gpu: &Gpu,
    d: &PassDesc,
    layouts: &[wgpu::BindGroupLayout],
    group: u32,
    resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
) -> Result<Option<wgpu::BindGroup>, RuntimeError> {
    match layouts.get(group as usize) {
        Some(layout) => bind_group(gpu, d, group, layout, resolve).map(Some),
        None => Ok(None),
    }
}

/// Bind group `group` of pass `d` over what `resolve` gives for each of its
/// bindings' roles: the one way a bind group is made from the registry's
/// description. A role `resolve` does not give is
/// [`RuntimeError::MissingResource`], naming the pass. Creates a bind
/// group; submits nothing.
pub fn bind_group<'a>(
    gpu: &Gpu,
    d: &PassDesc,
    group: u32,
    layout: &wgpu::BindGroupLayout,
    resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
) -> Result<wgpu::BindGroup, RuntimeError> {
    bind_group_of(gpu, &d.name, &d.bindings, group, layout, resolve)
}

/// [`bind_group`] for bindings of a module that is no pass (the picture's
/// post-processing, the colliders' solids, the window's blit).
pub fn bind_group_of<'a>(
    gpu: &Gpu,
    name: &str,
    bindings: &[BindingDesc],
    group: u32,
    layout: &wgpu::BindGroupLayout,
    resolve: impl Fn(Resource) -> Option<wgpu::BindingResource<'a>>,
) -> Result<wgpu::BindGroup, RuntimeError> {
    let entries = bindings
        .iter()
        .filter(|b| b.group == group)
        .map(|b| {
            let resource = resolve(b.resource).ok_or_else(|| RuntimeError::MissingResource {
                pass: name.to_string(),
                resource: format!("{:?}", b.resource),
            })?;
            Ok(wgpu::BindGroupEntry {
                binding: b.binding,
                resource,
            })
        })
        .collect::<Result<Vec<_>, RuntimeError>>()?;
    Ok(gpu.device().create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(name),
        layout,
        entries: &entries,
    }))
}

/// A compute pass and its bind groups over the system's buffers.
/// Creates a shader module, layouts, the pipeline and two bind groups;
/// submits nothing.
pub fn compute_pass(
    gpu: &Gpu,
    buf: &Buffers,
    pass: &CompiledPass,
) -> Result<ComputePass, RuntimeError> {
    let p = ComputePipeline::new(gpu, pass)?;
    let over = |current: State| {
        p.group(gpu, 0, |r| buf.binding(r, current))?
            .ok_or_else(|| {
                RuntimeError::Internal(format!("compute pass `{}` binds nothing", p.desc.name))
            })
    };
    Ok(ComputePass {
        groups: [over(State::A)?, over(State::B)?],
        workgroup: p.workgroup,
        pipeline: p.pipeline,
    })
}

/// How sprites blend into the target; `None` for opaque ones.
fn blend_state(blend: Blend, premultiplied: bool) -> Option<wgpu::BlendState> {
    let src = if premultiplied {
        wgpu::BlendFactor::One
    } else {
        wgpu::BlendFactor::SrcAlpha
    };
    Some(match blend {
        Blend::Additive => wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: src,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        },
        Blend::Alpha if premultiplied => wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING,
        Blend::Alpha => wgpu::BlendState::ALPHA_BLENDING,
        Blend::Opaque => return None,
    })
}

/// A target's depth attachment, as a pipeline tests against it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DepthTarget {
    /// The attachment's format.
    pub format: wgpu::TextureFormat,
    /// Nearer is larger (reverse-Z: cleared to 0, tested `GreaterEqual`),
    /// as Bevy's cameras draw; `false`: nearer is smaller (cleared to 1,
    /// tested `LessEqual`), as snowdrift's own renderer does.
    pub reversed: bool,
}

impl From<wgpu::TextureFormat> for DepthTarget {
    /// The standard convention (nearer is smaller).
    fn from(format: wgpu::TextureFormat) -> DepthTarget {
        DepthTarget {
            format,
            reversed: false,
        }
    }
}

impl DepthTarget {
    /// The comparison that keeps what is nearer or as near.
    pub fn nearer_or_equal(&self) -> wgpu::CompareFunction {
        if self.reversed {
            wgpu::CompareFunction::GreaterEqual
        } else {
            wgpu::CompareFunction::LessEqual
        }
    }
}

/// The render pipeline of a `Render` pass for a target of `color` format
/// and, when the target has one, the depth attachment `depth`. Creates a
/// shader module, layouts and the pipeline on every call; submits nothing.
pub fn render_pipeline(
    gpu: &Gpu,
    pass: &CompiledPass,
    color: wgpu::TextureFormat,
    depth: Option<DepthTarget>,
) -> Result<RenderPipeline, RuntimeError> {
    let d = &pass.desc;
    let PassKind::Render(state) = &d.kind else {
        return Err(RuntimeError::Internal(format!(
            "pass `{}` is not a render pass",
            d.name
        )));
    };
    let module = shader_module(gpu, &d.name, &pass.validated.module);
    let layouts = bind_group_layouts(gpu, &d.name, &d.bindings);
    let layout = pipeline_layout(gpu, &d.name, &layouts);
    let topology = match state.topology {
        Topology::TriangleList => wgpu::PrimitiveTopology::TriangleList,
    };
    let pipeline = gpu
        .device()
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(&d.name),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(&state.vertex_entry),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState {
                topology,
                cull_mode: state.cull_back.then_some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: depth.map(|depth| wgpu::DepthStencilState {
                format: depth.format,
                depth_write_enabled: Some(state.depth_write),
                depth_compare: Some(if state.depth_test {
                    depth.nearer_or_equal()
                } else {
                    wgpu::CompareFunction::Always
                }),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(&state.fragment_entry),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: color,
                    blend: blend_state(state.blend, state.premultiplied),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
    gpu.check()?;
    Ok(RenderPipeline {
        pipeline,
        layouts,
        state: state.clone(),
        desc: d.clone(),
    })
}
