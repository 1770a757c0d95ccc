//! The collider shader (`shaders/solids.wgsl`), parsed and validated by
//! naga here so that the module handed to wgpu is one naga accepted, like
//! every shader codegen writes. (After the registry lands this belongs in
//! `codegen`, as a fixed module beside the generated ones.)

use naga::valid::{Capabilities, ValidationFlags, Validator};

/// The WGSL source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/solids.wgsl");

/// Entry points.
pub const VERTEX: &str = "solid_vs";
pub const FRAGMENT: &str = "solid_fs";

/// Bytes of the `Solid` uniform (colour + ambient, light direction).
pub const UNIFORM_SIZE: u64 = 32;

/// The validated module, or naga's message.
pub fn module() -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(SOURCE)
        .map_err(|e| e.emit_to_string_with_path(SOURCE, "shaders/solids.wgsl"))?;
    Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string_with_path(SOURCE, "shaders/solids.wgsl"))?;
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
        // The uniform is the size the renderer writes.
        let solid = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Solid"))
            .map(|(_, t)| t.inner.size(m.to_ctx()));
        assert_eq!(solid, Some(UNIFORM_SIZE as u32));
    }
}
