//! How a mesh collider's normals are decoded in the update pass
//! (`normals: Alu | Table` on the `Mesh` shape).
//!
//! `Fixed8` and `Fixed16` maps store each texel's normal as an 8+8-bit
//! octahedral code ([`super::octahedral`], [`OctBits::B16`]). [`Normals::Alu`]
//! decodes it with arithmetic (`oct_decode` in `shaders/octahedral.wgsl`);
//! [`Normals::Table`] reads it from the paper's normal-index texture: one
//! 256 x 256 texture whose texel (code & 255, code >> 8) holds the decoded
//! unit normal, written once at load from the CPU decoder ([`table`]), so
//! the CPU version is the source of truth for both. The table is
//! `Rgba32Float` (1 MiB): the f32 normal exactly as [`octahedral::decode`]
//! computes it. `Float` maps store the normal itself and read neither.

use super::octahedral::{self, OctBits};

/// How a collider's `Fixed8` and `Fixed16` normals are decoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Normals {
    /// Arithmetic in the shader (`oct_decode`): no texture.
    #[default]
    Alu,
    /// One `textureLoad` from the normal-index texture.
    Table,
}

/// The table's width and height: one texel per 8-bit component value.
pub const TABLE_SIZE: u32 = 256;

/// The WGSL that reads the table (`dm_normal_fixed8_table`,
/// `dm_normal_fixed16_table`); needs `shaders/depthmap_lookup.wgsl` in
/// front of it. Included only in modules that bind the table.
pub const TABLE_WGSL: &str = include_str!("../../shaders/depthmap_normal_table.wgsl");

/// The table's texels, rows from the top (y = code >> 8), x = code & 255:
/// (decoded normal, 0) of every 16-bit code.
pub fn table() -> Vec<[f32; 4]> {
    (0..TABLE_SIZE * TABLE_SIZE)
        .map(|code| {
            let n = octahedral::decode(code, OctBits::B16);
            [n.x, n.y, n.z, 0.0]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_cpu_decoder_at_its_index() {
        let t = table();
        assert_eq!(t.len(), 65536);
        for code in [0u32, 1, 255, 256, 0x7f7f, 0x8080, 0xabcd, 0xffff] {
            let n = octahedral::decode(code, OctBits::B16);
            let texel = t[((code >> 8) * TABLE_SIZE + (code & 255)) as usize];
            assert_eq!(texel, [n.x, n.y, n.z, 0.0], "code {code:#06x}");
            assert!((n.length() - 1.0).abs() < 1e-6, "code {code:#06x}: {n}");
        }
    }
}
