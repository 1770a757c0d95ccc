//! The update pass's depth-map lookup run over points on the GPU, with the
//! kernel [`crate::codegen::bake::lookup_module`] generates (tests and
//! benchmarks).

use wgpu::util::DeviceExt;

use super::{Gpu, MapTexture, NormalTable, RuntimeError, internal};
use crate::codegen::registry::{self, MAX_DEPTH_MAPS, Resource};
use crate::depthmap::{Distance, Format, MapSpec, Normals};
use crate::runtime::pipelines::shader_module;
use crate::runtime::readback::{Readback, read_buffer};

/// The WGSL lookup run over points on the GPU (tests and benchmarks).
pub struct GpuLookup {
    pipeline: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    out: wgpu::Buffer,
    points: u32,
}

impl GpuLookup {
    /// The lookup the update pass does ([`crate::depthmap::lookup::DEFAULT_DISTANCE`]).
    /// Allocates as [`Self::with_options`] does.
    pub fn new(
        gpu: &Gpu,
        maps: &[MapTexture],
        points: &[glam::Vec3],
    ) -> Result<GpuLookup, RuntimeError> {
        Self::with_distance(gpu, maps, points, crate::depthmap::lookup::DEFAULT_DISTANCE)
    }

    /// The lookup measuring `distance`; allocates as [`Self::with_options`]
    /// does.
    pub fn with_distance(
        gpu: &Gpu,
        maps: &[MapTexture],
        points: &[glam::Vec3],
        distance: Distance,
    ) -> Result<GpuLookup, RuntimeError> {
        Self::with_options(gpu, maps, points, distance, Normals::Alu)
    }

    /// The lookup measuring `distance`, decoding fixed-point normals as
    /// `normals` says (with `Table`, from a [`NormalTable`] made here).
    /// Allocates a shader module, a compute pipeline, a bind group and
    /// buffers for the points (16 bytes each, in and out); submits nothing.
    /// Fails with [`RuntimeError::Limit`] past `MAX_DEPTH_MAPS` maps.
    pub fn with_options(
        gpu: &Gpu,
        maps: &[MapTexture],
        points: &[glam::Vec3],
        distance: Distance,
        normals: Normals,
    ) -> Result<GpuLookup, RuntimeError> {
        let dev = gpu.device();
        if maps.len() > MAX_DEPTH_MAPS as usize {
            return Err(RuntimeError::Limit(format!(
                "a lookup of {} maps: at most {MAX_DEPTH_MAPS}",
                maps.len()
            )));
        }
        let specs: Vec<MapSpec> = maps.iter().map(|m| m.spec).collect();
        let validated =
            crate::codegen::bake::lookup_module(&specs, distance, normals).map_err(internal)?;
        let module = shader_module(gpu, "depthmap lookup", &validated.module);
        let table = (normals == Normals::Table).then(|| NormalTable::new(gpu));
        let binding = |r| registry::entry(r).binding;
        let buffer_ty = |ty| wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let mut types = vec![
            (
                binding(Resource::DepthMapInfo),
                buffer_ty(wgpu::BufferBindingType::Uniform),
            ),
            (
                binding(Resource::LookupPoints),
                buffer_ty(wgpu::BufferBindingType::Storage { read_only: true }),
            ),
            (
                binding(Resource::LookupOut),
                buffer_ty(wgpu::BufferBindingType::Storage { read_only: false }),
            ),
        ];
        types.extend(specs.iter().enumerate().map(|(k, s)| {
            (
                binding(Resource::DepthMap(k as u32)),
                wgpu::BindingType::Texture {
                    sample_type: match s.format() {
                        Format::Float => wgpu::TextureSampleType::Float { filterable: false },
                        _ => wgpu::TextureSampleType::Uint,
                    },
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
            )
        }));
        if table.is_some() {
            types.push((binding(Resource::NormalTable), NormalTable::binding_type()));
        }
        let entries: Vec<_> = types
            .into_iter()
            .map(|(binding, ty)| wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty,
                count: None,
            })
            .collect();
        let bgl = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("depthmap lookup"),
            entries: &entries,
        });
        let layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("depthmap lookup"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("depthmap lookup"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        // The update pass's uniform: all `MAX_DEPTH_MAPS` entries.
        let mut uniforms = vec![bytemuck::Zeroable::zeroed(); MAX_DEPTH_MAPS as usize];
        for (u, m) in uniforms.iter_mut().zip(maps) {
            *u = crate::depthmap::lookup::MapUniform::of(m.spec.resolution(), &m.frame);
        }
        let init = |bytes: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthmap lookup"),
                contents: bytes,
                usage,
            })
        };
        let maps_buf = init(
            bytemuck::cast_slice::<crate::depthmap::lookup::MapUniform, u8>(&uniforms),
            wgpu::BufferUsages::UNIFORM,
        );
        let pts: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        let points_buf = init(bytemuck::cast_slice(&pts), wgpu::BufferUsages::STORAGE);
        let out = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("depthmap lookup"),
            size: (points.len().max(1) * 16) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let views: Vec<_> = maps.iter().map(super::MapTexture::array_view).collect();
        let mut group_entries = vec![
            wgpu::BindGroupEntry {
                binding: binding(Resource::DepthMapInfo),
                resource: maps_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: binding(Resource::LookupPoints),
                resource: points_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: binding(Resource::LookupOut),
                resource: out.as_entire_binding(),
            },
        ];
        for (k, v) in views.iter().enumerate() {
            group_entries.push(wgpu::BindGroupEntry {
                binding: binding(Resource::DepthMap(k as u32)),
                resource: wgpu::BindingResource::TextureView(v),
            });
        }
        if let Some(t) = &table {
            group_entries.push(wgpu::BindGroupEntry {
                binding: binding(Resource::NormalTable),
                resource: wgpu::BindingResource::TextureView(&t.view),
            });
        }
        let group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("depthmap lookup"),
            layout: &bgl,
            entries: &group_entries,
        });
        Ok(GpuLookup {
            pipeline,
            group,
            out,
            points: points.len() as u32,
        })
    }

    /// Records the lookup `times` times into `enc` (one compute pass each);
    /// submits nothing.
    pub fn encode(&self, enc: &mut wgpu::CommandEncoder, times: u32) {
        for _ in 0..times {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            pass.dispatch_workgroups(self.points.div_ceil(64), 1, 1);
        }
    }

    /// Runs once and asks for the samples (f = +inf for "outside, far");
    /// never waits. Submits the lookup, then the copy into a staging buffer
    /// of 16 bytes per point allocated per request.
    pub fn request_samples(&self, gpu: &Gpu) -> Readback<Vec<crate::depthmap::Sample>> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        self.encode(&mut enc, 1);
        gpu.queue().submit([enc.finish()]);
        let points = self.points as usize;
        read_buffer(
            gpu,
            "depthmap lookup readback",
            &self.out,
            0,
            points as u64 * 16,
            move |raw| {
                let v: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(raw);
                v.iter()
                    .take(points)
                    .map(|g| crate::depthmap::Sample {
                        f: if g[0] >= 1e30 { f32::INFINITY } else { g[0] },
                        normal: glam::Vec3::new(g[1], g[2], g[3]),
                    })
                    .collect()
            },
        )
    }

    /// Dispatches the lookup `times` times in one submission and waits
    /// for the whole GPU (`Gpu::wait`; the lookup benchmark).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn run(&self, gpu: &Gpu, times: u32) -> Result<(), RuntimeError> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        self.encode(&mut enc, times);
        gpu.queue().submit([enc.finish()]);
        gpu.wait()
    }

    /// Runs once and reads the samples back, waiting for them (blocks;
    /// allocates as [`Self::request_samples`] does).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn samples(&self, gpu: &Gpu) -> Result<Vec<crate::depthmap::Sample>, RuntimeError> {
        crate::runtime::blocking::wait(gpu, &mut self.request_samples(gpu))
    }
}
