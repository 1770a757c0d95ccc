//! A test app that draws an effect into its own frame with
//! `EffectRenderer`: its own HDR colour target and depth texture, its own
//! clear, and for its tone map and bloom the renderer's `Post` (the app's
//! choice here, so that its picture can be compared with `snowdrift run
//! --png`'s). Read back as an RGBA8 picture.

use std::sync::mpsc;

use snowdrift::render::post::{HDR_FORMAT, Post};
use snowdrift::render::{AppTarget, CameraMatrices, EffectRenderer, Image};
use snowdrift::runtime::{Gpu, Simulation};

/// The renderer's default background, which the goldens are drawn on.
pub const BACKGROUND: [f32; 3] = [0.02, 0.02, 0.04];

pub struct TestApp {
    size: (u32, u32),
    post: Post,
    depth: wgpu::Texture,
    readback: wgpu::Buffer,
    row: u32,
    /// Its depth convention: reverse-Z (cleared to 0) when set.
    pub reversed_depth: bool,
    /// Draws the effect with `draw_over` after its own pass ends, instead
    /// of `draw` in its pass and `composite` after.
    pub draw_over: bool,
}

impl TestApp {
    /// Targets of `size`, tone-mapped with `bloom`.
    pub fn new(gpu: &Gpu, size: (u32, u32), bloom: Option<snowdrift::ir::Bloom>) -> TestApp {
        let post = Post::new(gpu, size, bloom).expect("the app's tone map");
        let depth = gpu.device().create_texture(&wgpu::TextureDescriptor {
            label: Some("app depth"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let row = (size.0 * 4).div_ceil(256) * 256;
        let readback = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("app readback"),
            size: row as u64 * size.1 as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        TestApp {
            size,
            post,
            depth,
            readback,
            row,
            reversed_depth: false,
            draw_over: false,
        }
    }

    /// What `EffectRenderer::new` is given.
    pub fn target(&self) -> AppTarget<'_> {
        AppTarget {
            size: self.size,
            color: HDR_FORMAT,
            depth: Some(&self.depth),
            reversed_depth: self.reversed_depth,
        }
    }

    /// One frame: the app's pass (clear, depth cleared to `depth_clear`,
    /// the effect's `draw`), the effect's `composite` (or, with
    /// `draw_over`, the pass alone, then the effect's `draw_over`), the
    /// tone map; one submission, then the picture read back (waits).
    pub fn frame(
        &self,
        gpu: &Gpu,
        effect: &mut EffectRenderer,
        sim: &Simulation,
        camera: &CameraMatrices,
        depth_clear: f32,
    ) -> Image {
        let device = gpu.device();
        let depth_view = self.depth.create_view(&Default::default());
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let [r, g, b] = BACKGROUND;
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("app pass"),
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
            if !self.draw_over {
                effect.draw(&mut pass, sim, camera).expect("draw");
            }
        }
        if self.draw_over {
            effect
                .draw_over(
                    &mut enc,
                    sim,
                    camera,
                    self.post.hdr_view(),
                    Some(&depth_view),
                )
                .expect("draw_over");
        } else {
            effect
                .composite(&mut enc, sim, camera, self.post.hdr_view(), &depth_view)
                .expect("composite");
        }
        self.post.record(&mut enc);
        let (w, h) = self.size;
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
                    bytes_per_row: Some(self.row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        gpu.queue().submit([enc.finish()]);
        let (tx, rx) = mpsc::channel();
        self.readback.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r.is_ok());
        });
        gpu.wait().expect("wait");
        assert!(rx.recv().expect("map callback"), "the readback maps");
        let mut rgba = Vec::with_capacity((w * h * 4) as usize);
        {
            let view = self.readback.get_mapped_range(..).expect("mapped");
            for r in view.chunks_exact(self.row as usize).take(h as usize) {
                rgba.extend_from_slice(&r[..w as usize * 4]);
            }
        }
        self.readback.unmap();
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 255;
        }
        gpu.check().expect("no GPU error in the app's frame");
        Image::new(w, h, rgba).expect("size")
    }
}
