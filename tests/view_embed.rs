//! `EffectRenderer`: an effect drawn into an app's own render pass with the
//! app's camera matrices and depth attachment draws what the headless
//! renderer draws (the app's target is HDR, tone-mapped here on the CPU by
//! the renderer's curve), and is depth-tested against the app's depth.

mod common;

use std::sync::mpsc;

use glam::Vec3;
use snowdrift::codegen::post::tone;
use snowdrift::render::{Camera, CameraMatrices, EffectRenderer, Image, RenderOptions, Renderer};
use snowdrift::runtime::Gpu;

const W: u32 = 160;
const H: u32 = 90;
const BG: [f32; 3] = [0.02, 0.02, 0.04];

/// An app's frame: its own colour (`Rgba16Float`) and depth targets, depth
/// cleared to `depth_clear`, the effect drawn into its pass; read back and
/// tone-mapped by [`tone`] to 8 bits.
fn app_frame(
    gpu: &Gpu,
    sprites: &EffectRenderer,
    sim: &snowdrift::runtime::Simulation,
    camera: &CameraMatrices,
    depth_clear: f32,
) -> Image {
    let device = &gpu.device();
    let target = |format, usage| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("app target"),
            size: wgpu::Extent3d {
                width: W,
                height: H,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = target(
        wgpu::TextureFormat::Rgba16Float,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth = target(
        wgpu::TextureFormat::Depth32Float,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    let color_view = color.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("app pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: BG[0] as f64,
                        g: BG[1] as f64,
                        b: BG[2] as f64,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(depth_clear),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        sprites.draw(&mut pass, sim, camera).expect("draw");
    }
    let row = (W * 8).div_ceil(256) * 256;
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("app readback"),
        size: (row * H) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: &color,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(H),
            },
        },
        wgpu::Extent3d {
            width: W,
            height: H,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue().submit([enc.finish()]);
    let (tx, rx) = mpsc::channel();
    buf.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r.is_ok());
    });
    gpu.wait().expect("wait");
    assert!(rx.recv().expect("map callback"), "the readback maps");
    let mut rgba = Vec::new();
    {
        let view = buf.get_mapped_range(..).expect("mapped");
        for r in view.chunks_exact(row as usize).take(H as usize) {
            for h in r[..W as usize * 8].chunks_exact(2) {
                let x = half_to_f32(u16::from_le_bytes([h[0], h[1]]));
                rgba.push((tone(x) * 255.0).round() as u8);
            }
        }
    }
    for p in rgba.chunks_exact_mut(4) {
        p[3] = 255;
    }
    Image::new(W, H, rgba).expect("size")
}

/// An IEEE half float (finite; the target holds nothing else).
fn half_to_f32(h: u16) -> f32 {
    let sign = if h >> 15 == 1 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f32;
    sign * match exp {
        0 => frac * 2f32.powi(-24),
        _ => (1.0 + frac / 1024.0) * 2f32.powi(exp - 15),
    }
}

#[test]
fn half_floats_decode() {
    assert_eq!(half_to_f32(0x3c00), 1.0);
    assert_eq!(half_to_f32(0xc000), -2.0);
    assert_eq!(half_to_f32(0x3555), 0.333_251_95);
    assert_eq!(half_to_f32(0x0001), 2f32.powi(-24));
}

#[test]
fn an_app_pass_draws_what_the_renderer_draws_and_tests_its_depth() {
    let gpu = common::gpu();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/fountain.ron"
    ))
    .expect("fountain.ron");
    let compiled = common::compile(&text);
    let mut sim = common::sim(&compiled);
    common::steps(&mut sim, 40, compiled.time_step);
    sim.finish().expect("finish");
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.2, 4.0),
        Vec3::new(0.0, 1.0, 0.0),
        W as f32 / H as f32,
    );

    let mut renderer = Renderer::new(
        gpu,
        &compiled,
        RenderOptions {
            width: W,
            height: H,
            background: BG,
            colliders: false,
        },
    )
    .expect("renderer");
    let reference = renderer.render(&mut sim, &camera).expect("render");
    assert!(reference.lit_pixels(8) > 100, "the fountain is in view");

    let sprites = EffectRenderer::new(
        gpu,
        &compiled,
        wgpu::TextureFormat::Rgba16Float,
        Some(wgpu::TextureFormat::Depth32Float),
    )
    .expect("effect renderer");
    assert!(
        !sprites.writes_depth(),
        "additive sprites do not write depth"
    );
    let matrices = CameraMatrices::of(&camera);
    let embedded = app_frame(gpu, &sprites, &sim, &matrices, 1.0);
    let d = embedded.compare(&reference, 2).expect("same size");
    assert!(
        d.fraction < 0.001,
        "the app's pass differs from the renderer: {d:?}"
    );

    // The app's depth says something nearer covers everything: no sprite.
    let hidden = app_frame(gpu, &sprites, &sim, &matrices, 0.0);
    assert_eq!(hidden.lit_pixels(2), 0, "sprites ignored the app's depth");
    gpu.check().expect("no GPU errors");
}
