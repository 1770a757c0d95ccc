//! The picture's post-processing on the GPU: the renderer draws into a
//! linear HDR target ([`HDR_FORMAT`]); [`Post::record`] turns it into the
//! 8-bit picture that is read back, written as PNG or GIF and shown by the
//! window, so all three are tone-mapped the same way.
//!
//! With the effect's `bloom:` the light above the threshold is taken at
//! half size (the bright pass), halved again until the blur's standard
//! deviation is at most [`MAX_SIGMA`] texels, blurred by a separable
//! Gaussian (two passes) and added back by the tone map, `strength` times.
//! The tone curve is [`crate::codegen::post::tone`]'s. Every pass is one
//! full-screen triangle of `shaders/post.wgsl` (validated by naga in
//! [`crate::codegen::post`]); each has its own uniform and bind group,
//! made once with the targets, so a frame allocates nothing.

use wgpu::util::DeviceExt as _;

use super::RenderError;
use super::blit::{draw_fullscreen, fullscreen_pipeline};
use super::gpu::COLOR_FORMAT;
use crate::codegen::post as shader;
use crate::codegen::registry::Resource;
use crate::ir::Bloom;
use crate::runtime::Gpu;
use crate::runtime::pipelines;
use crate::structs::Post as Uniform;

/// The format the sprites and colliders are drawn in: linear, half float,
/// so additive light can pass 1.0 and still bloom and roll off.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// The bloom's blur is done at the first halving where its standard
/// deviation is at most this many texels (so a pass reads at most 25
/// taps). A Gaussian of 2 to 4 texels upsampled bilinearly is still smooth;
/// at 8 the fireworks' bloom cost about 29 ms a frame at 640x360 on
/// lavapipe, at 4 about 7 ms.
pub const MAX_SIGMA: f32 = 4.0;
/// The most halvings (a picture 4096 times the blur's reach is blurred at
/// 1/4096 of its size).
const MAX_LEVELS: u32 = 12;

struct Pass {
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    target: wgpu::TextureView,
}

/// The HDR target, the picture, and the passes between them.
pub struct Post {
    hdr_view: wgpu::TextureView,
    picture: wgpu::Texture,
    picture_view: wgpu::TextureView,
    passes: Vec<Pass>,
}

/// A target's size at `level` halvings (at least 1 texel a side).
fn halved((w, h): (u32, u32), level: u32) -> (u32, u32) {
    (w.div_ceil(1 << level).max(1), h.div_ceil(1 << level).max(1))
}

/// How many halvings the bloom of `radius` (a fraction of `height`) needs,
/// and its standard deviation in texels there.
pub fn bloom_level(height: u32, radius: f32) -> (u32, f32) {
    let sigma = radius * height as f32;
    let mut level = 1;
    while level < MAX_LEVELS && sigma / (1 << level) as f32 > MAX_SIGMA {
        level += 1;
    }
    (level, sigma / (1 << level) as f32)
}

/// A 2D target texture of one mip level (the renderer's targets).
pub(crate) fn texture(
    gpu: &Gpu,
    label: &str,
    (w, h): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device().create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn texel((w, h): (u32, u32)) -> [f32; 2] {
    [1.0 / w as f32, 1.0 / h as f32]
}

impl Post {
    /// The HDR target and the picture at `size`, and the passes for
    /// `bloom` (`None`: the tone map alone). Allocates the two targets, the
    /// bloom's halved targets (HDR, a quarter of the picture and less), a
    /// 48-byte uniform per pass, the pipelines and bind groups; submits
    /// nothing.
    pub fn new(gpu: &Gpu, size: (u32, u32), bloom: Option<Bloom>) -> Result<Post, RenderError> {
        let device = gpu.device();
        let hand = shader::module().map_err(RenderError::Shader)?;
        let module = pipelines::shader_module(gpu, hand.name, &hand.validated.module);
        let sampled = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let hdr = texture(gpu, "hdr", size, HDR_FORMAT, sampled);
        // COPY_SRC: read back; TEXTURE_BINDING: the window copies it.
        let picture = texture(
            gpu,
            "picture",
            size,
            COLOR_FORMAT,
            sampled | wgpu::TextureUsages::COPY_SRC,
        );
        let hdr_view = hdr.create_view(&Default::default());
        let picture_view = picture.create_view(&Default::default());

        // One layout for every pass, from the bindings naga read back.
        let layouts = pipelines::bind_group_layouts(gpu, hand.name, &hand.bindings);
        let layout = layouts
            .first()
            .ok_or_else(|| RenderError::Shader("the post shader binds nothing".into()))?;
        let pipeline_layout = pipelines::pipeline_layout(gpu, hand.name, &layouts);
        let pipeline = |entry: &str, format: wgpu::TextureFormat| {
            fullscreen_pipeline(
                gpu,
                entry,
                &pipeline_layout,
                &module,
                (shader::VERTEX, entry),
                format,
            )
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("post"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        // One pass: `entry` reads `source` (and `glow`) into `target`.
        let pass = |pipeline: &wgpu::RenderPipeline,
                    source: (&wgpu::TextureView, (u32, u32)),
                    glow: &wgpu::TextureView,
                    target: (wgpu::TextureView, (u32, u32)),
                    uniform: Uniform| {
            let uniform = Uniform {
                target_texel: texel(target.1),
                source_texel: texel(source.1),
                ..uniform
            };
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("post uniform"),
                contents: bytemuck::bytes_of(&uniform),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let group =
                pipelines::bind_group_of(gpu, hand.name, &hand.bindings, 0, layout, |r| match r {
                    Resource::PostSource => Some(wgpu::BindingResource::TextureView(source.0)),
                    Resource::PostSampler => Some(wgpu::BindingResource::Sampler(&sampler)),
                    Resource::PostUniform => Some(buffer.as_entire_binding()),
                    Resource::PostGlow => Some(wgpu::BindingResource::TextureView(glow)),
                    _ => None,
                })
                .map_err(RenderError::runtime)?;
            Ok::<_, RenderError>(Pass {
                pipeline: pipeline.clone(),
                group,
                target: target.0,
            })
        };
        let base = Uniform {
            target_texel: [0.0; 2],
            source_texel: [0.0; 2],
            direction: [0.0; 2],
            sigma: 0.0,
            threshold: 0.0,
            strength: 0.0,
            knee: shader::KNEE,
            pad0: 0.0,
            pad1: 0.0,
        };

        let mut passes = Vec::new();
        match bloom {
            None => {
                let tone = pipeline(shader::TONE_MAP, COLOR_FORMAT);
                passes.push(pass(
                    &tone,
                    (&hdr_view, size),
                    &hdr_view,
                    (picture_view.clone(), size),
                    base,
                )?);
            }
            Some(b) => {
                let (levels, sigma) = bloom_level(size.1, b.radius);
                let (bright, down, blur) = (
                    pipeline(shader::BRIGHT, HDR_FORMAT),
                    pipeline(shader::DOWN, HDR_FORMAT),
                    pipeline(shader::BLUR, HDR_FORMAT),
                );
                let views: Vec<(wgpu::TextureView, (u32, u32))> = (1..=levels)
                    .map(|l| {
                        let s = halved(size, l);
                        (
                            texture(gpu, "bloom level", s, HDR_FORMAT, sampled)
                                .create_view(&Default::default()),
                            s,
                        )
                    })
                    .collect();
                let bright_u = Uniform {
                    threshold: b.threshold,
                    ..base
                };
                passes.push(pass(
                    &bright,
                    (&hdr_view, size),
                    &hdr_view,
                    views[0].clone(),
                    bright_u,
                )?);
                for l in 1..views.len() {
                    let source = (&views[l - 1].0, views[l - 1].1);
                    passes.push(pass(&down, source, &hdr_view, views[l].clone(), base)?);
                }
                let (last, last_size) = views.last().expect("at least one level").clone();
                let across = texture(gpu, "bloom blur", last_size, HDR_FORMAT, sampled)
                    .create_view(&Default::default());
                let blur_u = |direction| Uniform {
                    direction,
                    sigma,
                    ..base
                };
                passes.push(pass(
                    &blur,
                    (&last, last_size),
                    &hdr_view,
                    (across.clone(), last_size),
                    blur_u([1.0, 0.0]),
                )?);
                passes.push(pass(
                    &blur,
                    (&across, last_size),
                    &hdr_view,
                    (last.clone(), last_size),
                    blur_u([0.0, 1.0]),
                )?);
                let tone = pipeline(shader::BLOOM_TONE_MAP, COLOR_FORMAT);
                let tone_u = Uniform {
                    strength: b.strength,
                    ..base
                };
                passes.push(pass(
                    &tone,
                    (&hdr_view, size),
                    &last,
                    (picture_view.clone(), size),
                    tone_u,
                )?);
            }
        }
        gpu.check().map_err(|e| RenderError::Gpu(e.to_string()))?;
        Ok(Post {
            hdr_view,
            picture,
            picture_view,
            passes,
        })
    }

    /// The HDR target the sprites and colliders are drawn into.
    pub fn hdr_view(&self) -> &wgpu::TextureView {
        &self.hdr_view
    }

    /// The 8-bit picture ([`COLOR_FORMAT`]) the last [`Self::record`] wrote.
    pub fn picture(&self) -> &wgpu::Texture {
        &self.picture
    }

    /// The picture's view.
    pub fn picture_view(&self) -> &wgpu::TextureView {
        &self.picture_view
    }

    /// Records the passes (bloom, then the tone map) into `encoder`, from
    /// the HDR target to the picture; submits nothing.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        for p in &self.passes {
            draw_fullscreen(encoder, "post", &p.target, &p.pipeline, &p.group);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blur_is_done_where_it_is_at_most_eight_texels() {
        // 0.02 of 360 px: 7.2 px, 3.6 texels at half size.
        let (l, s) = bloom_level(360, 0.02);
        assert_eq!(l, 1);
        assert!((s - 3.6).abs() < 1e-5);
        // 0.25 of 2160 px: 540 px, 4.2 at 1/128, 2.1 at 1/256.
        let (l, s) = bloom_level(2160, 0.25);
        assert_eq!(l, 8);
        assert!(s <= MAX_SIGMA && s > MAX_SIGMA / 2.0, "{s}");
        assert_eq!(halved((641, 1), 1), (321, 1));
    }
}
