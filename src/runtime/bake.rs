//! Baking mesh colliders into depth maps on the GPU (the paper's section 4).
//!
//! The mesh is rasterised with wgpu render passes into each map of its set
//! ([`crate::depthmap::MapSpec`]): orthographic maps with a depth test that
//! keeps the nearest fragment (front layer) or the farthest (back layer),
//! depth cubes as six perspective faces from the mesh's centre keeping the
//! nearest. The fragment shader (`shaders/depthmap.wgsl`, with
//! `shaders/octahedral.wgsl` in front of it) writes the distance and the
//! octahedral normal in the map's [`crate::depthmap::Format`]. The module
//! is assembled and validated in [`crate::codegen::bake`]; wgpu gets
//! naga's module.
//!
//! [`bake_textures`] keeps the maps on the GPU for the update pass;
//! [`request_read_back`] brings one to the CPU ([`BakedMap`]) for the CPU
//! lookup ([`crate::depthmap::lookup`]) and the PNG writer
//! ([`crate::depthmap::image`]) without waiting (`read_back` and `bake`,
//! native only, wait).
//! [`GpuLookup`] runs the update pass's lookup over points (tests and
//! benchmarks); [`NormalTable`] is the paper's normal-index texture.

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::readback::{Readback, staging_buffer};
use super::{Gpu, RuntimeError};
use crate::codegen::registry::{self, Resource};
use crate::depthmap::frame::{Frame, cube_face_clip};
use crate::depthmap::{BakedMap, Format, Layers, MapSpec};
use crate::mesh::Mesh;
use crate::structs::Bake;

mod lookup;
mod normal_table;
mod pipelines;
pub use lookup::GpuLookup;
pub use normal_table::NormalTable;
pub use pipelines::Baker;

/// A diagnostic of a module snowdrift generated: always a bug here.
pub(crate) fn internal(d: crate::diag::Diagnostic) -> RuntimeError {
    RuntimeError::Internal(d.message)
}

/// A map on the GPU: one 2D-array texture whose layers are the map's
/// textures (front, back; or the six cube faces; one for `Fixed16`).
#[derive(Debug)]
pub struct MapTexture {
    /// What the map is (ortho or cube, layers, resolution, format).
    pub spec: MapSpec,
    /// Where it sits around the mesh (fitted at each bake).
    pub frame: Frame,
    /// Its texels: one layer per texture of the map.
    pub texture: wgpu::Texture,
}

impl MapTexture {
    /// The 2D-array view the lookup binds (the update pass's and the
    /// lookup kernel's `depth_map_k`). Creates a view, no GPU memory.
    pub fn array_view(&self) -> wgpu::TextureView {
        self.texture.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        })
    }
}

/// The texture format of a map format (pure).
pub fn texture_format(format: Format) -> wgpu::TextureFormat {
    match format {
        Format::Float => wgpu::TextureFormat::Rgba32Float,
        Format::Fixed8 => wgpu::TextureFormat::Rgba8Uint,
        Format::Fixed16 => wgpu::TextureFormat::Rgba16Uint,
    }
}

/// One draw: which layer of the texture, which depth test, which channels.
struct Draw {
    layer: u32,
    uniform: Bake,
    farthest: bool,
    mask: wgpu::ColorWrites,
}

fn draws(spec: &MapSpec, frame: &Frame) -> Vec<Draw> {
    let m = frame.map_from_object();
    let uniform = |clip: Mat4, info: [f32; 4]| Bake {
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

/// The frame a spec gets around a mesh (pure).
pub fn frame_for(spec: &MapSpec, mesh: &Mesh) -> Frame {
    Frame::fit(spec, &mesh.positions)
}

/// Rasterises `mesh` into each map of `specs` on the GPU; the maps stay on
/// the GPU. A spec the device cannot hold is an error naming the limit.
/// Allocates the maps' textures and a [`Baker`] (shader, layouts,
/// pipelines) plus the bake's transient buffers; submits the bake once;
/// does not wait.
pub fn bake_textures(
    gpu: &Gpu,
    mesh: &Mesh,
    specs: &[MapSpec],
) -> Result<Vec<MapTexture>, RuntimeError> {
    bake_textures_with(gpu, &mut Baker::new(gpu)?, mesh, specs)
}

/// [`bake_textures`] with `baker`'s module and pipelines: allocates the
/// maps' textures (and any pipeline `baker` lacks) and submits once.
pub fn bake_textures_with(
    gpu: &Gpu,
    baker: &mut Baker,
    mesh: &Mesh,
    specs: &[MapSpec],
) -> Result<Vec<MapTexture>, RuntimeError> {
    let device = &gpu.device();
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
/// kept). Allocates a vertex buffer, a z-buffer per map and a uniform
/// buffer and bind group per draw, dropped once the GPU is done with them;
/// submits one command buffer; does not wait.
pub fn render_maps(
    gpu: &Gpu,
    baker: &mut Baker,
    mesh: &Mesh,
    maps: &mut [MapTexture],
) -> Result<(), RuntimeError> {
    let device = &gpu.device();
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
                    binding: registry::entry(Resource::Bake).binding,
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
    gpu.queue().submit([enc.finish()]);
    gpu.check()
}

/// Copies a map's texels to the CPU, waiting for them (tools and tests;
/// [`request_read_back`] does not wait). Blocks; allocates a staging
/// buffer of the map's size and submits the copy.
#[cfg(not(target_arch = "wasm32"))]
pub fn read_back(gpu: &Gpu, map: &MapTexture) -> Result<BakedMap, RuntimeError> {
    super::blocking::wait(gpu, &mut request_read_back(gpu, map))
}

/// Bakes every map and reads them back, waiting (`snowdrift bake`, tests).
/// Blocks; allocates as [`bake_textures`] does plus a staging buffer per
/// map.
#[cfg(not(target_arch = "wasm32"))]
pub fn bake(gpu: &Gpu, mesh: &Mesh, specs: &[MapSpec]) -> Result<Vec<BakedMap>, RuntimeError> {
    let mut pending: Vec<_> = bake_textures(gpu, mesh, specs)?
        .iter()
        .map(|m| request_read_back(gpu, m))
        .collect();
    pending
        .iter_mut()
        .map(|r| super::blocking::wait(gpu, r))
        .collect()
}

/// Asks for a map's texels on the CPU; never waits (take it with
/// [`Readback::try_take`], or `blocking::wait`). Allocates a staging
/// buffer of the map's size on the GPU and submits the copy.
pub fn request_read_back(gpu: &Gpu, map: &MapTexture) -> Readback<BakedMap> {
    let device = &gpu.device();
    let r = map.spec.resolution();
    let texel = map.spec.texel_bytes() as u32;
    let row = r * texel;
    let padded =
        row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let layers = map.spec.textures();
    let bytes = padded as u64 * r as u64 * layers as u64;
    let buffer = staging_buffer(gpu, "depth map readback", bytes);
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
    let (spec, frame) = (map.spec, map.frame);
    Readback::submit(gpu, enc, &buffer, bytes, move |raw| {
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
        BakedMap::from_textures(spec, frame, &textures)
    })
}
