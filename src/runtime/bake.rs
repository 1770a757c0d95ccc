//! Baking mesh colliders into depth maps on the GPU (the paper's section 4).
//!
//! The mesh is rasterised with wgpu render passes into each map of its set
//! ([`crate::depthmap::MapSpec`]): orthographic maps with a depth test that
//! keeps the nearest fragment (front layer) or the farthest (back layer),
//! depth cubes as six perspective faces from the mesh's centre keeping the
//! nearest. The fragment shader (`shaders/depthmap.wgsl`, with
//! `shaders/octahedral.wgsl` in front of it) writes the distance and the
//! octahedral normal in the map's [`crate::depthmap::Format`]. The WGSL is
//! validated by naga before wgpu sees it, and wgpu gets naga's module.
//!
//! [`bake`] returns the maps read back to the CPU ([`BakedMap`]), which the
//! CPU lookup ([`crate::depthmap::lookup`]) and the PNG writer
//! ([`crate::depthmap::image`]) use; [`bake_textures`] keeps them on the
//! GPU for the update pass.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::{Gpu, RuntimeError};
use crate::depthmap::frame::{Frame, cube_face_clip};
use crate::depthmap::{BakedMap, Distance, Format, Layers, MapSpec, Normals};
use crate::mesh::Mesh;

mod pipelines;
pub use pipelines::Baker;

/// Parses and validates WGSL with naga, then hands naga's module to wgpu.
pub fn shader_module(
    gpu: &Gpu,
    label: &str,
    wgsl: &str,
) -> Result<wgpu::ShaderModule, RuntimeError> {
    let module = validate_wgsl(wgsl).map_err(|e| RuntimeError::Gpu(format!("{label}: {e}")))?;
    Ok(gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
        }))
}

/// naga's parse and validation of a WGSL source, errors rendered as text.
pub fn validate_wgsl(wgsl: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(wgsl))?;
    Ok(module)
}

/// Copies `bytes` of a `MAP_READ` buffer to the CPU, waiting for the GPU.
pub fn read_buffer(gpu: &Gpu, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, RuntimeError> {
    let state = Arc::new(AtomicU8::new(0));
    let s = state.clone();
    buffer.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
        s.store(if r.is_ok() { 1 } else { 2 }, Ordering::Release);
    });
    gpu.wait()?;
    let start = std::time::Instant::now();
    while state.load(Ordering::Acquire) == 0 {
        if start.elapsed() > std::time::Duration::from_secs(30) {
            break;
        }
        gpu.device
            .poll(wgpu::PollType::Poll)
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        std::thread::yield_now();
    }
    if state.load(Ordering::Acquire) != 1 {
        return Err(RuntimeError::Gpu("a readback did not map".into()));
    }
    let out = buffer
        .get_mapped_range(..bytes)
        .map_err(|e| RuntimeError::Gpu(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(out)
}

/// The bake shader: `octahedral.wgsl` then `depthmap.wgsl`.
pub fn bake_wgsl() -> String {
    format!(
        "{}\n{}",
        crate::depthmap::octahedral::WGSL,
        include_str!("../../shaders/depthmap.wgsl")
    )
}

/// A map on the GPU: one 2D-array texture whose layers are the map's
/// textures (front, back; or the six cube faces; one for `Fixed16`).
#[derive(Debug)]
pub struct MapTexture {
    pub spec: MapSpec,
    pub frame: Frame,
    pub texture: wgpu::Texture,
}

/// The texture format of a map format.
pub fn texture_format(format: Format) -> wgpu::TextureFormat {
    match format {
        Format::Float => wgpu::TextureFormat::Rgba32Float,
        Format::Fixed8 => wgpu::TextureFormat::Rgba8Uint,
        Format::Fixed16 => wgpu::TextureFormat::Rgba16Uint,
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BakeUniform {
    clip_from_object: [[f32; 4]; 4],
    map_from_object: [[f32; 4]; 4],
    info: [f32; 4],
}

/// One draw: which layer of the texture, which depth test, which channels.
struct Draw {
    layer: u32,
    uniform: BakeUniform,
    farthest: bool,
    mask: wgpu::ColorWrites,
}

fn draws(spec: &MapSpec, frame: &Frame) -> Vec<Draw> {
    let m = frame.map_from_object();
    let uniform = |clip: Mat4, info: [f32; 4]| BakeUniform {
        clip_from_object: clip.to_cols_array_2d(),
        map_from_object: m.to_cols_array_2d(),
        info,
    };
    match (*spec, *frame) {
        (MapSpec::Ortho { layers, format, .. }, Frame::Ortho { direction: d, .. }) => {
            let front = |layer, mask| Draw {
                layer,
                uniform: uniform(m, [d.x, d.y, d.z, 0.0]),
                farthest: false,
                mask,
            };
            let back = |layer, mask| Draw {
                layer,
                uniform: uniform(m, [d.x, d.y, d.z, 1.0]),
                farthest: true,
                mask,
            };
            let all = wgpu::ColorWrites::ALL;
            let rg = wgpu::ColorWrites::RED | wgpu::ColorWrites::GREEN;
            let ba = wgpu::ColorWrites::BLUE | wgpu::ColorWrites::ALPHA;
            match (layers, format) {
                (Layers::Front, _) => vec![front(0, all)],
                (Layers::Back, _) => vec![back(0, all)],
                (Layers::FrontBack, Format::Fixed16) => vec![front(0, rg), back(0, ba)],
                (Layers::FrontBack, _) => vec![front(0, all), back(1, all)],
            }
        }
        (MapSpec::Cube { .. }, Frame::Cube { centre: c, .. }) => (0..6)
            .map(|k| Draw {
                layer: k,
                uniform: uniform(cube_face_clip(k) * m, [c.x, c.y, c.z, 2.0]),
                farthest: false,
                mask: wgpu::ColorWrites::ALL,
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// The frame a spec gets around a mesh.
pub fn frame_for(spec: &MapSpec, mesh: &Mesh) -> Frame {
    Frame::fit(spec, &mesh.positions)
}

/// Rasterises `mesh` into each map of `specs` on the GPU; the maps stay on
/// the GPU. A spec the device cannot hold is an error naming the limit.
pub fn bake_textures(
    gpu: &Gpu,
    mesh: &Mesh,
    specs: &[MapSpec],
) -> Result<Vec<MapTexture>, RuntimeError> {
    bake_textures_with(gpu, &mut Baker::new(gpu)?, mesh, specs)
}

/// [`bake_textures`] with `baker`'s module and pipelines.
pub fn bake_textures_with(
    gpu: &Gpu,
    baker: &mut Baker,
    mesh: &Mesh,
    specs: &[MapSpec],
) -> Result<Vec<MapTexture>, RuntimeError> {
    let device = &gpu.device;
    let max = device.limits().max_texture_dimension_2d;
    for s in specs {
        s.check(max)
            .map_err(|e| RuntimeError::Limit(format!("depth map {s:?}: {e}")))?;
    }
    let mut maps: Vec<MapTexture> = specs
        .iter()
        .map(|spec| {
            let r = spec.resolution();
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("depth map"),
                size: wgpu::Extent3d {
                    width: r,
                    height: r,
                    depth_or_array_layers: spec.textures(),
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: texture_format(spec.format()),
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            MapTexture {
                spec: *spec,
                frame: frame_for(spec, mesh),
                texture,
            }
        })
        .collect();
    render_maps(gpu, baker, mesh, &mut maps)?;
    Ok(maps)
}

/// Rasterises `mesh` into maps that exist (a rebake: the textures, and so
/// every bind group holding them, stay; each frame is fitted to the mesh
/// again), with `baker`'s module and pipelines (made on first use, then
/// kept).
pub fn render_maps(
    gpu: &Gpu,
    baker: &mut Baker,
    mesh: &Mesh,
    maps: &mut [MapTexture],
) -> Result<(), RuntimeError> {
    let device = &gpu.device;
    let vertices = mesh.flat_vertices();
    let vbuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("depthmap bake vertices"),
        contents: bytemuck::cast_slice(&vertices),
        usage: wgpu::BufferUsages::VERTEX,
    });

    let mut enc = device.create_command_encoder(&Default::default());
    for map in maps.iter_mut() {
        map.frame = frame_for(&map.spec, mesh);
        let (spec, frame, texture) = (&map.spec, map.frame, &map.texture);
        let r = spec.resolution();
        let depth = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("depth map z-buffer"),
            size: wgpu::Extent3d {
                width: r,
                height: r,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        });
        let depth_view = depth.create_view(&Default::default());
        let mut cleared = vec![false; spec.textures() as usize];
        for draw in draws(spec, &frame) {
            let ubuf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthmap bake uniform"),
                contents: bytemuck::bytes_of(&draw.uniform),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("depthmap bake"),
                layout: &baker.bind_group_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                }],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2),
                base_array_layer: draw.layer,
                array_layer_count: Some(1),
                ..Default::default()
            });
            let clear = match spec.format() {
                Format::Float => wgpu::Color {
                    r: 0.0,
                    g: 0.0,
                    b: 0.0,
                    a: -1.0,
                },
                _ => wgpu::Color::TRANSPARENT,
            };
            let first = !std::mem::replace(&mut cleared[draw.layer as usize], true);
            let p = baker.pipeline(gpu, spec.format(), draw.farthest, draw.mask);
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("depthmap bake"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: if first {
                            wgpu::LoadOp::Clear(clear)
                        } else {
                            wgpu::LoadOp::Load
                        },
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(if draw.farthest { 0.0 } else { 1.0 }),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&p);
            pass.set_bind_group(0, &group, &[]);
            pass.set_vertex_buffer(0, vbuf.slice(..));
            pass.draw(0..vertices.len() as u32, 0..1);
        }
    }
    gpu.queue.submit([enc.finish()]);
    gpu.check()
}

/// Copies a map's texels to the CPU.
pub fn read_back(gpu: &Gpu, map: &MapTexture) -> Result<BakedMap, RuntimeError> {
    let device = &gpu.device;
    let r = map.spec.resolution();
    let texel = map.spec.texel_bytes() as u32;
    let row = r * texel;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let layers = map.spec.textures();
    let bytes = padded as u64 * r as u64 * layers as u64;
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("depth map readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &map.texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(r),
            },
        },
        wgpu::Extent3d {
            width: r,
            height: r,
            depth_or_array_layers: layers,
        },
    );
    gpu.queue.submit([enc.finish()]);
    let raw = read_buffer(gpu, &buffer, bytes)?;
    let textures: Vec<Vec<u8>> = raw
        .chunks_exact((padded * r) as usize)
        .map(|layer| {
            layer
                .chunks_exact(padded as usize)
                .flat_map(|line| &line[..row as usize])
                .copied()
                .collect()
        })
        .collect();
    Ok(BakedMap::from_textures(map.spec, map.frame, &textures))
}

/// Bakes every map and reads them back (tests, `snowdrift bake`).
pub fn bake(gpu: &Gpu, mesh: &Mesh, specs: &[MapSpec]) -> Result<Vec<BakedMap>, RuntimeError> {
    bake_textures(gpu, mesh, specs)?
        .iter()
        .map(|m| read_back(gpu, m))
        .collect()
}

/// The compute kernel that looks every point up in `specs`' maps with
/// `shaders/depthmap_lookup.wgsl` and writes (f, normal): how generated
/// update code composes the lookup, one block per map (binding 0: the
/// `DmMap`s, 1: points, 2: output, 3 + k: map k's texture). With no maps
/// it only writes "outside" (the baseline of the lookup benchmark). With
/// [`Normals::Table`] the normal-index texture is binding 3 + maps (named
/// `dm_normal_table`, as in the update pass) and fixed-point normals are
/// read from it.
pub fn lookup_kernel_wgsl(specs: &[MapSpec], distance: Distance, normals: Normals) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "{}\n{}\n",
        crate::depthmap::octahedral::WGSL,
        crate::depthmap::lookup::LOOKUP_WGSL
    );
    let table = normals == Normals::Table;
    if table {
        s.push_str(crate::depthmap::normals::TABLE_WGSL);
        let _ = writeln!(
            s,
            "@group(0) @binding({}) var dm_normal_table: texture_2d<f32>;",
            3 + specs.len()
        );
    }
    let n = specs.len().max(1);
    let _ = writeln!(
        s,
        "@group(0) @binding(0) var<storage, read> maps: array<DmMap, {n}>;"
    );
    s.push_str("@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;\n");
    s.push_str("@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;\n");
    for (k, spec) in specs.iter().enumerate() {
        let ty = match spec.format() {
            Format::Float => "f32",
            _ => "u32",
        };
        let _ = writeln!(
            s,
            "@group(0) @binding({}) var t{k}: texture_2d_array<{ty}>;",
            3 + k
        );
    }
    s.push_str(
        "\n@compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {\n    \
         let i = id.x;\n    if i >= arrayLength(&points) { return; }\n    let p = points[i].xyz;\n    \
         var acc = dm_none();\n",
    );
    s.push_str(&crate::depthmap::lookup::maps_wgsl(
        specs,
        distance,
        table.then_some("dm_normal_table"),
        &|k| format!("maps[{k}]"),
        &|k| format!("t{k}"),
    ));
    if specs.is_empty() {
        s.push_str("    acc = dm_outside();\n");
    }
    s.push_str("    out[i] = vec4<f32>(acc.f, acc.n);\n}\n");
    s
}

/// The paper's normal-index texture (`normals: Table`): 256 x 256
/// `Rgba32Float`, texel (code & 255, code >> 8) the CPU decoder's normal of
/// the 16-bit code ([`crate::depthmap::normals::table`]), uploaded once.
pub struct NormalTable {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
}

impl NormalTable {
    pub fn new(gpu: &Gpu) -> NormalTable {
        let size = crate::depthmap::normals::TABLE_SIZE;
        let texels = crate::depthmap::normals::table();
        let texture = gpu.device.create_texture_with_data(
            &gpu.queue,
            &wgpu::TextureDescriptor {
                label: Some("normal table"),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytemuck::cast_slice(&texels),
        );
        let view = texture.create_view(&Default::default());
        NormalTable { texture, view }
    }

    /// How a kernel binds it (what naga reports for `texture_2d<f32>` read
    /// with textureLoad, not filterable).
    pub fn binding_type() -> wgpu::BindingType {
        wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        }
    }
}

/// The WGSL lookup run over points on the GPU (tests and benchmarks).
pub struct GpuLookup {
    pipeline: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    out: wgpu::Buffer,
    read: wgpu::Buffer,
    points: u32,
}

impl GpuLookup {
    /// The lookup the update pass does ([`crate::depthmap::lookup::DEFAULT_DISTANCE`]).
    pub fn new(
        gpu: &Gpu,
        maps: &[MapTexture],
        points: &[glam::Vec3],
    ) -> Result<GpuLookup, RuntimeError> {
        Self::with_distance(gpu, maps, points, crate::depthmap::lookup::DEFAULT_DISTANCE)
    }

    /// The lookup measuring `distance`.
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
    pub fn with_options(
        gpu: &Gpu,
        maps: &[MapTexture],
        points: &[glam::Vec3],
        distance: Distance,
        normals: Normals,
    ) -> Result<GpuLookup, RuntimeError> {
        let dev = &gpu.device;
        let specs: Vec<MapSpec> = maps.iter().map(|m| m.spec).collect();
        let module = shader_module(
            gpu,
            "depthmap lookup",
            &lookup_kernel_wgsl(&specs, distance, normals),
        )?;
        let table = (normals == Normals::Table).then(|| NormalTable::new(gpu));
        let storage = |read_only: bool| wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        };
        let mut types = vec![storage(true), storage(true), storage(false)];
        types.extend(specs.iter().map(|s| wgpu::BindingType::Texture {
            sample_type: match s.format() {
                Format::Float => wgpu::TextureSampleType::Float { filterable: false },
                _ => wgpu::TextureSampleType::Uint,
            },
            view_dimension: wgpu::TextureViewDimension::D2Array,
            multisampled: false,
        }));
        if table.is_some() {
            types.push(NormalTable::binding_type());
        }
        let entries: Vec<_> = types
            .into_iter()
            .enumerate()
            .map(|(i, ty)| wgpu::BindGroupLayoutEntry {
                binding: i as u32,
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
        let mut uniforms: Vec<_> = maps
            .iter()
            .map(|m| crate::depthmap::lookup::MapUniform::of(m.spec.resolution(), &m.frame))
            .collect();
        if uniforms.is_empty() {
            uniforms.push(bytemuck::Zeroable::zeroed());
        }
        let init = |bytes: &[u8]| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthmap lookup"),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let maps_buf = init(bytemuck::cast_slice(&uniforms));
        let pts: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
        let points_buf = init(bytemuck::cast_slice(&pts));
        let bytes = (points.len().max(1) * 16) as u64;
        let buffer = |usage| {
            dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some("depthmap lookup"),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        let out = buffer(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
        let read = buffer(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
        let views: Vec<_> = maps
            .iter()
            .map(|m| {
                m.texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2Array),
                    ..Default::default()
                })
            })
            .collect();
        let mut group_entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: maps_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: points_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: out.as_entire_binding(),
            },
        ];
        for (i, v) in views
            .iter()
            .chain(table.as_ref().map(|t| &t.view))
            .enumerate()
        {
            group_entries.push(wgpu::BindGroupEntry {
                binding: 3 + i as u32,
                resource: wgpu::BindingResource::TextureView(v),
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
            read,
            points: points.len() as u32,
        })
    }

    /// Dispatches the lookup `times` times in one submission and waits.
    pub fn run(&self, gpu: &Gpu, times: u32) -> Result<(), RuntimeError> {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        for _ in 0..times {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            pass.dispatch_workgroups(self.points.div_ceil(64), 1, 1);
        }
        gpu.queue.submit([enc.finish()]);
        gpu.wait()
    }

    /// Runs once and reads the samples back (f = +inf for "outside, far").
    pub fn samples(&self, gpu: &Gpu) -> Result<Vec<crate::depthmap::Sample>, RuntimeError> {
        self.run(gpu, 1)?;
        let bytes = self.points.max(1) as u64 * 16;
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(&self.out, 0, &self.read, 0, bytes);
        gpu.queue.submit([enc.finish()]);
        let raw = read_buffer(gpu, &self.read, bytes)?;
        let v: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&raw);
        Ok(v.iter()
            .take(self.points as usize)
            .map(|g| crate::depthmap::Sample {
                f: if g[0] >= 1e30 { f32::INFINITY } else { g[0] },
                normal: glam::Vec3::new(g[1], g[2], g[3]),
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn bake_shader_validates() {
        if let Err(e) = super::validate_wgsl(&super::bake_wgsl()) {
            panic!("{e}");
        }
    }
}
