//! The window's blit (`shaders/blit.wgsl` after its binding from the
//! registry): copies a drawn picture onto a surface pixel for pixel,
//! whatever the surface's format. Validated by naga through
//! [`super::hand`], like every shader handed to wgpu.

use super::desc::Stage;
use super::hand::{self, HandModule};
use super::registry::Resource;

/// The hand-written part of the source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/blit.wgsl");
/// The vertex entry point (a full-screen triangle).
pub const VERTEX: &str = "blit_vs";
/// The fragment entry point (one texel per pixel).
pub const FRAGMENT: &str = "blit_fs";

/// The whole source: the binding, then `shaders/blit.wgsl`.
pub fn source() -> String {
    format!("{}\n{SOURCE}", hand::declarations(&[Resource::BlitPicture]))
}

/// The validated module and its binding, or naga's message.
pub fn module() -> Result<HandModule, String> {
    hand::compile(
        "blit",
        source(),
        &[(VERTEX, Stage::Vertex), (FRAGMENT, Stage::Fragment)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_blit_shader_validates_and_binds_the_picture() {
        let m = module().expect("blit.wgsl validates");
        let bound: Vec<Resource> = m.bindings.iter().map(|b| b.resource).collect();
        assert_eq!(bound, [Resource::BlitPicture]);
    }
}
