//! The renderer (feature `render`): an effect's sprites (and its
//! colliders) drawn offscreen into a linear HDR target and tone-mapped
//! (with the effect's bloom) into an RGBA8 picture, into an app's own
//! render pass, or into `snowdrift view`'s window.
//!
//! - [`camera`]: the command line's `--camera`/`--size`/`--background`;
//!   the camera, its uniform and the orbit camera are
//!   [`crate::scene`]'s.
//! - [`scene`]: a rough box around the scene and the colliders as meshes,
//!   from the IR.
//! - [`image`]: pictures read back, compared with a tolerance, written as
//!   PNG or GIF.
//! - [`gpu`]: the wgpu side, in one file: targets, pipelines, the draw and
//!   the readback.
//! - [`embed`]: an effect drawn into an app's own frame, by every path,
//!   with the app's camera, colour target and depth attachment; `frame`
//!   draws every system into a target for it and for [`gpu`].
//! - [`reload`]: what the live window does when the effect file changes
//!   (pure: text in, the effect to run or the diagnostics out).
//! - [`blit`]: the shader that copies a drawn picture onto a window.
//! - `window` (feature `window`): `snowdrift view`, the live window.
//! - [`texture`]: the sprite's `texture:`, decoded and bound.
//! - [`splat`]: the compute splat draw path's wgpu side ([`DrawPath`]).
//! - [`post`]: the HDR target, the bloom and the tone map to the 8-bit
//!   picture.
//!
//! Invariants: the renderer never parses RON; every shader it hands to
//! wgpu is a naga module that was validated first (the effect's `render`
//! pass from codegen, `shaders/solids.wgsl` through [`crate::codegen::solids::module`]),
//! passed as `wgpu::ShaderSource::Naga`. Sprites are pulled straight from
//! the particle state buffer by the vertex shader: six vertices per slot of
//! `Simulation::draw_instances()` (for a sorted effect, per position of the
//! sort's order buffer, read back to front), dead slots clipped away, no
//! CPU copy.
//!
//! Blending: `Additive` adds (order-free); `Alpha` composites premultiplied
//! colour "over", back to front through the sort's order buffer when the
//! effect has `sort:` (unsorted otherwise, and `check` warns).

pub mod blit;
pub mod camera;
pub mod draw_path;
pub mod embed;
mod frame;
pub mod gpu;
pub mod image;
pub mod playback;
pub mod post;
pub mod reload;
pub mod scene;
mod solids;
pub mod splat;
pub mod texture;
pub mod tiles;
pub mod view;
#[cfg(feature = "window")]
pub mod window;

pub use camera::{Aabb, Camera, Orbit};
pub use draw_path::DrawPath;
pub use embed::{AppTarget, CameraMatrices, EffectRenderer, EmbedOptions};
pub use gpu::{DrawPaths, RenderOptions, Renderer};
pub use image::Image;
pub use tiles::{TileForm, TileStats};

/// What can go wrong drawing.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The effect has no `render: Sprites(..)` pass: a renderer for it
    /// ([`Renderer::new`], [`EffectRenderer::new`]) has nothing to draw.
    #[error("the effect has no `render: Sprites(..)`, so there is nothing to draw")]
    NoSprites,
    /// The picture's size is 0 on a side or larger than the device's
    /// largest 2D texture ([`Renderer::new`]).
    #[error("{0}")]
    Size(String),
    /// A bug in snowdrift: a renderer shader (the solids') failed naga's
    /// validation.
    #[error("internal error: a renderer shader failed naga validation: {0}")]
    Shader(String),
    /// The runtime or wgpu failed (a [`crate::runtime::RuntimeError`]'s
    /// message: a GPU error, a lost device, a readback that did not map).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// The sprite's `texture:` could not be loaded (names the file).
    #[error("{0}")]
    Texture(String),
    /// [`DrawPath::Splat`] (or [`DrawPath::Tiles`]) was asked of a system
    /// that has no such passes (names the system and why).
    #[error("{0}")]
    Path(String),
}

impl RenderError {
    /// A runtime failure, as the renderer reports it.
    pub fn runtime(e: crate::runtime::RuntimeError) -> RenderError {
        RenderError::Gpu(e.to_string())
    }
}
