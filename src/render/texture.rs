//! The sprite's `texture:`: decoded with the `image` crate (feature
//! `textures`, which `images` brings), uploaded once, and bound with its
//! sampler in group 1 beside the camera (the registry's `SpriteTexture`
//! and `SpriteSampler`).
//!
//! Lowering already read the file from the effect's asset source and
//! checked it starts with the PNG signature (an error at the string); the
//! bytes travel in the IR. What can still fail here (a corrupt PNG, a
//! build without `images`) is a [`RenderError::Texture`] that names the
//! file.

use crate::codegen::registry::Resource;
use crate::ir::SpriteTexture;
use crate::runtime::Gpu;
use crate::runtime::pipelines::RenderPipeline;

use super::RenderError;

/// Straight-alpha RGBA8 pixels of `texture`'s bytes (decoded on the CPU).
/// Returns width, height and the pixels.
#[cfg(feature = "textures")]
pub fn decode(texture: &SpriteTexture) -> Result<(u32, u32, Vec<u8>), RenderError> {
    let shown = &texture.name;
    let img = image::load_from_memory_with_format(&texture.bytes, image::ImageFormat::Png)
        .map_err(|e| {
            RenderError::Texture(format!(
                "cannot decode the sprite texture `{shown}`: {e} (give a PNG image, or remove `texture:`)"
            ))
        })?
        .into_rgba8();
    let (w, h) = img.dimensions();
    Ok((w, h, img.into_raw()))
}

/// Without the `textures` feature there is no decoder: a clear error.
#[cfg(not(feature = "textures"))]
pub fn decode(texture: &SpriteTexture) -> Result<(u32, u32, Vec<u8>), RenderError> {
    Err(RenderError::Texture(format!(
        "the sprite texture `{}` cannot be loaded: snowdrift was built without the `textures` feature",
        texture.name
    )))
}

/// A system's sprite pipeline for a target of `color` (and `depth`) format
/// and its group 1 over `camera` ([`sprite_group`]); `None` when the
/// system does not render. Builds the render pipeline the runtime makes
/// from the `Render` pass (shader module, layouts) and the group.
pub fn sprite_pipeline(
    gpu: &Gpu,
    system: &crate::codegen::CompiledSystem,
    color: wgpu::TextureFormat,
    depth: Option<crate::runtime::pipelines::DepthTarget>,
    camera: &wgpu::Buffer,
    soft: Option<&wgpu::TextureView>,
) -> Result<Option<(RenderPipeline, wgpu::BindGroup)>, RenderError> {
    let Some(pass) = system.pass_with_role(crate::codegen::desc::PassRole::Render) else {
        return Ok(None);
    };
    let pipeline = crate::runtime::pipelines::render_pipeline(gpu, pass, color, depth)
        .map_err(RenderError::runtime)?;
    let texture = system.ir.render.as_ref().and_then(|r| r.texture.as_ref());
    let group = sprite_group(gpu, texture, &pipeline, camera, soft)?;
    Ok(Some((pipeline, group)))
}

/// The sprite group (group 1): the camera, the scene's depth behind soft
/// sprites (`soft`), and the texture with its sampler when the system has
/// one. Creates the bind group; with a texture, also
/// decodes it, allocates the texture and a sampler, and uploads the pixels
/// through the queue (at the next submission). Fails with
/// [`RenderError::Texture`] when it cannot be decoded or is larger than the
/// device's largest texture.
pub fn sprite_group(
    gpu: &Gpu,
    texture: Option<&SpriteTexture>,
    pipeline: &RenderPipeline,
    camera: &wgpu::Buffer,
    soft: Option<&wgpu::TextureView>,
) -> Result<wgpu::BindGroup, RenderError> {
    let device = &gpu.device();
    let no_camera =
        || RenderError::Gpu("internal error: the sprite shader binds no camera (group 1)".into());
    let shared = |r: Resource| match r {
        Resource::Camera => Some(camera.as_entire_binding()),
        Resource::SoftDepth => soft.map(wgpu::BindingResource::TextureView),
        _ => None,
    };
    let Some(texture) = texture else {
        return pipeline
            .group(gpu, 1, shared)
            .map_err(RenderError::runtime)?
            .ok_or_else(no_camera);
    };
    let (w, h, rgba) = decode(texture)?;
    let max = device.limits().max_texture_dimension_2d;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(RenderError::Texture(format!(
            "the sprite texture `{}` is {w}x{h}; it must be 1 to {max} pixels a side",
            texture.name
        )));
    }
    use wgpu::util::DeviceExt as _;
    let tex = device.create_texture_with_data(
        gpu.queue(),
        &wgpu::TextureDescriptor {
            label: Some("sprite texture"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // Linear: the colour target is linear too.
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &rgba,
    );
    let view = tex.create_view(&Default::default());
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("sprite sampler"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    });
    pipeline
        .group(gpu, 1, |r| match r {
            Resource::SpriteTexture => Some(wgpu::BindingResource::TextureView(&view)),
            Resource::SpriteSampler => Some(wgpu::BindingResource::Sampler(&sampler)),
            r => shared(r),
        })
        .map_err(RenderError::runtime)?
        .ok_or_else(no_camera)
}
