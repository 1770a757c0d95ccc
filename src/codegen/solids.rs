//! The collider shader (`shaders/solids.wgsl`, after the shared `Camera`
//! and `Solid` structs of [`crate::structs`]), parsed and validated by
//! naga here so that the module handed to wgpu is one naga accepted, like
//! every shader codegen writes.

use naga::valid::{Capabilities, ValidationFlags, Validator};

use crate::structs::{CameraUniform, GpuStruct, Solid};

/// The hand-written part of the source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/solids.wgsl");

/// Entry points.
pub const VERTEX: &str = "solid_vs";
/// The fragment entry point.
pub const FRAGMENT: &str = "solid_fs";

/// The whole source: the shared structs, then `shaders/solids.wgsl`.
pub fn source() -> String {
    format!("{}\n{}\n{SOURCE}", CameraUniform::wgsl(), Solid::wgsl())
}

/// The validated module, or naga's message.
pub fn module() -> Result<naga::Module, String> {
    let source = source();
    let module = naga::front::wgsl::parse_str(&source)
        .map_err(|e| e.emit_to_string_with_path(&source, "shaders/solids.wgsl"))?;
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(&source, "shaders/solids.wgsl"))?;
    Ok(module)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solid_shader_validates_with_its_entry_points() {
        let m = module().expect("solids.wgsl validates");
        for ep in [VERTEX, FRAGMENT] {
            assert!(m.entry_points.iter().any(|e| e.name == ep), "{ep}");
        }
    }
}
