//! The collider shader (`shaders/solids.wgsl`, after the shared `Camera`
//! and `Solid` structs of [`crate::structs`] and its bindings from the
//! registry), validated by naga through [`super::hand`] so that the
//! module handed to wgpu is one naga accepted, like every shader codegen
//! writes.

use super::desc::Stage;
use super::hand::{self, HandModule};
use super::registry::Resource;
use crate::structs::{CameraUniform, GpuStruct, Solid};

/// The hand-written part of the source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/solids.wgsl");

/// Entry points.
pub const VERTEX: &str = "solid_vs";
/// The fragment entry point.
pub const FRAGMENT: &str = "solid_fs";

/// What the shader binds, in the registry's terms.
pub const BINDINGS: [Resource; 3] = [
    Resource::SolidUniform,
    Resource::SolidPlacements,
    Resource::Camera,
];

/// The whole source: the shared structs, the bindings, then
/// `shaders/solids.wgsl`.
pub fn source() -> String {
    format!(
        "{}\n{}\n{}\n{SOURCE}",
        CameraUniform::wgsl(),
        Solid::wgsl(),
        hand::declarations(&BINDINGS)
    )
}

/// The validated module and its bindings, or naga's message.
pub fn module() -> Result<HandModule, String> {
    hand::compile(
        "solids",
        source(),
        &[(VERTEX, Stage::Vertex), (FRAGMENT, Stage::Fragment)],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solid_shader_validates_with_its_entry_points() {
        let m = module().expect("solids.wgsl validates");
        for ep in [VERTEX, FRAGMENT] {
            let eps = &m.validated.module.entry_points;
            assert!(eps.iter().any(|e| e.name == ep), "{ep}");
        }
        // The camera where every pass has it: the registry's group 1.
        let camera = m.bindings.iter().find(|b| b.resource == Resource::Camera);
        assert_eq!(camera.map(|b| (b.group, b.binding)), Some((1, 0)));
    }
}
