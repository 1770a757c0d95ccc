//! Copies a drawn picture onto a window's surface (`shaders/blit.wgsl`,
//! through [`crate::codegen::blit`]), pixel for pixel, whatever the
//! surface's format: the live window shows exactly the picture the
//! headless renderer draws, so a screenshot is that picture read back.
//! Also the surface's configuration and the acquiring of its frames, which
//! the window and the browser page share.

use crate::codegen::blit::{FRAGMENT, VERTEX};
use crate::codegen::registry::Resource;
use crate::runtime::Gpu;
use crate::runtime::pipelines;

/// A pipeline of one full-screen triangle (`entries`: the vertex and
/// fragment entry points of `module`) writing `format` without blending or
/// depth: the blit's and the post-processing passes'.
pub(crate) fn fullscreen_pipeline(
    gpu: &Gpu,
    label: &str,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    (vertex, fragment): (&str, &str),
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    gpu.device()
        .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(label),
            layout: Some(layout),
            vertex: wgpu::VertexState {
                module,
                entry_point: Some(vertex),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module,
                entry_point: Some(fragment),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
}

/// Records one render pass that clears `target` and draws the full-screen
/// triangle of `pipeline` with `group` as group 0.
pub(crate) fn draw_fullscreen(
    encoder: &mut wgpu::CommandEncoder,
    label: &str,
    target: &wgpu::TextureView,
    pipeline: &wgpu::RenderPipeline,
    group: &wgpu::BindGroup,
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.draw(0..3, 0..1);
}

/// The configuration of a surface (a window's, a canvas's) of `width` x
/// `height` that shows the picture as `snowdrift run --png` writes it: a
/// format without sRGB encoding (the picture is linear RGBA8 written as is;
/// BGRA8 or RGBA8 first), opaque, FIFO, two frames of latency. Fails when
/// the surface offers no format (`caps` empty). Pure.
pub fn surface_config(
    caps: &wgpu::SurfaceCapabilities,
    width: u32,
    height: u32,
) -> Result<wgpu::SurfaceConfiguration, String> {
    let format = [
        wgpu::TextureFormat::Bgra8Unorm,
        wgpu::TextureFormat::Rgba8Unorm,
    ]
    .into_iter()
    .find(|f| caps.formats.contains(f))
    .or_else(|| caps.formats.iter().copied().find(|f| !f.is_srgb()))
    .or_else(|| caps.formats.first().copied())
    .ok_or("the surface offers no format to draw with")?;
    let alpha_mode = if caps.alpha_modes.contains(&wgpu::CompositeAlphaMode::Opaque) {
        wgpu::CompositeAlphaMode::Opaque
    } else {
        caps.alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto)
    };
    Ok(wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width: width.max(1),
        height: height.max(1),
        desired_maximum_frame_latency: 2,
        present_mode: wgpu::PresentMode::Fifo,
        alpha_mode,
        view_formats: vec![],
    })
}

/// The next frame of `surface` to draw into: `Ok(None)` when there is
/// none this time (it timed out, the window is hidden, or the surface was
/// outdated or lost and has been configured again with `config`: draw on
/// the next frame), an error when the surface failed validation.
pub fn acquire(
    gpu: &Gpu,
    surface: &wgpu::Surface<'_>,
    config: &wgpu::SurfaceConfiguration,
) -> Result<Option<wgpu::SurfaceTexture>, String> {
    match surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
            Ok(Some(t))
        }
        wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => Ok(None),
        wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
            surface.configure(gpu.device(), config);
            Ok(None)
        }
        wgpu::CurrentSurfaceTexture::Validation => Err(gpu
            .check()
            .err()
            .map_or("the surface failed validation".into(), |e| e.to_string())),
    }
}

/// The copy's pipeline for one target format.
pub struct Blit {
    pipeline: wgpu::RenderPipeline,
    module: crate::codegen::hand::HandModule,
    layout: wgpu::BindGroupLayout,
}

impl Blit {
    /// The copy's shader module, layout and render pipeline for targets of
    /// `target` format; submits nothing. Fails with naga's or wgpu's
    /// message.
    pub fn new(gpu: &Gpu, target: wgpu::TextureFormat) -> Result<Blit, String> {
        let hand = crate::codegen::blit::module()?;
        let module = pipelines::shader_module(gpu, hand.name, &hand.validated.module);
        let layouts = pipelines::bind_group_layouts(gpu, hand.name, &hand.bindings);
        let pipeline_layout = pipelines::pipeline_layout(gpu, hand.name, &layouts);
        let layout = layouts
            .into_iter()
            .next()
            .ok_or("the blit shader binds nothing")?;
        let pipeline = fullscreen_pipeline(
            gpu,
            "blit",
            &pipeline_layout,
            &module,
            (VERTEX, FRAGMENT),
            target,
        );
        gpu.check().map_err(|e| e.to_string())?;
        Ok(Blit {
            pipeline,
            module: hand,
            layout,
        })
    }

    /// Records the copy of `picture` onto `target` (same size) as a render
    /// pass that clears `target` first. Creates a bind group per call;
    /// submits nothing.
    pub fn record(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        picture: &wgpu::TextureView,
        target: &wgpu::TextureView,
    ) -> Result<(), String> {
        let m = &self.module;
        let group = pipelines::bind_group_of(gpu, m.name, &m.bindings, 0, &self.layout, |r| {
            (r == Resource::BlitPicture).then_some(wgpu::BindingResource::TextureView(picture))
        })
        .map_err(|e| e.to_string())?;
        draw_fullscreen(encoder, "blit", target, &self.pipeline, &group);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_surface_gets_a_linear_format_and_opaque_alpha() {
        use wgpu::TextureFormat as F;
        let caps =
            |formats: Vec<F>, alpha: Vec<wgpu::CompositeAlphaMode>| wgpu::SurfaceCapabilities {
                formats,
                alpha_modes: alpha,
                ..Default::default()
            };
        let opaque = vec![wgpu::CompositeAlphaMode::Opaque];
        let c = super::surface_config(&caps(vec![F::Bgra8UnormSrgb, F::Rgba8Unorm], opaque), 0, 7)
            .unwrap();
        assert_eq!((c.format, c.width, c.height), (F::Rgba8Unorm, 1, 7));
        assert_eq!(c.alpha_mode, wgpu::CompositeAlphaMode::Opaque);
        // No RGBA8/BGRA8: the first without sRGB encoding, else the first.
        let premultiplied = vec![wgpu::CompositeAlphaMode::PreMultiplied];
        let c = super::surface_config(&caps(vec![F::Rgba16Float], premultiplied.clone()), 4, 4)
            .unwrap();
        assert_eq!((c.format, c.alpha_mode), (F::Rgba16Float, premultiplied[0]));
        let c = super::surface_config(&caps(vec![F::Bgra8UnormSrgb], vec![]), 4, 4).unwrap();
        assert_eq!(
            (c.format, c.alpha_mode),
            (F::Bgra8UnormSrgb, wgpu::CompositeAlphaMode::Auto)
        );
        let e = super::surface_config(&caps(vec![], vec![]), 4, 4).unwrap_err();
        assert!(e.contains("no format"), "{e}");
    }
}
