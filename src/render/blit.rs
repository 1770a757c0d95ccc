//! Copies a drawn picture onto a window's surface (`shaders/blit.wgsl`),
//! pixel for pixel, whatever the surface's format: the live window shows
//! exactly the picture the headless renderer draws, so a screenshot is
//! that picture read back.
//!
//! The shader is parsed and validated by naga here, like every shader the
//! renderer hands to wgpu.

use std::borrow::Cow;

use naga::valid::{Capabilities, ValidationFlags, Validator};

use crate::runtime::Gpu;

/// The WGSL source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/blit.wgsl");
/// The vertex entry point (a full-screen triangle).
pub const VERTEX: &str = "blit_vs";
/// The fragment entry point (one texel per pixel).
pub const FRAGMENT: &str = "blit_fs";

/// The validated module, or naga's message. Parses and validates on the
/// CPU on every call.
pub fn module() -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(SOURCE)
        .map_err(|e| e.emit_to_string_with_path(SOURCE, "shaders/blit.wgsl"))?;
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(SOURCE, "shaders/blit.wgsl"))?;
    Ok(module)
}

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

/// The copy's pipeline for one target format.
pub struct Blit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl Blit {
    /// The copy's shader module, layout and render pipeline for targets of
    /// `target` format; submits nothing. Fails with naga's or wgpu's
    /// message.
    pub fn new(gpu: &Gpu, target: wgpu::TextureFormat) -> Result<Blit, String> {
        let device = &gpu.device();
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit"),
            source: wgpu::ShaderSource::Naga(Cow::Owned(module()?)),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = fullscreen_pipeline(
            gpu,
            "blit",
            &pipeline_layout,
            &module,
            (VERTEX, FRAGMENT),
            target,
        );
        gpu.check().map_err(|e| e.to_string())?;
        Ok(Blit { pipeline, layout })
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
    ) {
        let group = gpu.device().create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(picture),
            }],
        });
        draw_fullscreen(encoder, "blit", target, &self.pipeline, &group);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_blit_shader_validates_with_its_entry_points() {
        let m = super::module().expect("blit.wgsl validates");
        for ep in [super::VERTEX, super::FRAGMENT] {
            assert!(m.entry_points.iter().any(|e| e.name == ep), "{ep}");
        }
    }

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
