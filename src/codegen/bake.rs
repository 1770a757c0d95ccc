//! The depth-map modules the runtime runs outside a particle step: the
//! bake (a mesh rasterised into depth maps, `shaders/depthmap.wgsl`) and
//! the lookup kernel (points looked up in baked maps, as the update pass
//! does; tests and benchmarks). Like every generated module they declare
//! their bindings from the [`super::registry`] and reach the runtime only
//! as naga modules validated here.

use super::registry::{self, Resource};
use super::validate::{Validated, validate};
use super::wgsl::Module;
use crate::depthmap::{Distance, Format, MapSpec, Normals};
use crate::diag::Diagnostic;
use crate::structs::GpuStruct;

/// The bake shader: `octahedral.wgsl`, the `Bake` struct
/// ([`crate::structs::Bake`]), `depthmap.wgsl`, then the uniform's
/// binding from the registry.
pub fn bake_wgsl() -> String {
    format!(
        "{}\n{}\n{}",
        crate::depthmap::octahedral::WGSL,
        crate::structs::Bake::wgsl(),
        include_str!("../../shaders/depthmap.wgsl")
    ) + &format!("\n{}\n", registry::declaration(Resource::Bake))
}

/// The bake shader, validated.
pub fn bake_module() -> Result<Validated, Diagnostic> {
    validate(&Module {
        pass: "depthmap_bake".into(),
        entry_point: "vs_main".into(),
        source: bake_wgsl(),
        regions: Vec::new(),
    })
}

/// The compute kernel that looks every point up in `specs`' maps with
/// `shaders/depthmap_lookup.wgsl` and writes (f, normal): how generated
/// update code composes the lookup, one block per map, with the update
/// pass's bindings (the `DmMap`s, map k's texture, the normal-index texture
/// with [`Normals::Table`]) and two of its own, the points and the output.
/// With no maps it only writes "outside" (the baseline of the lookup
/// benchmark).
pub fn lookup_kernel_wgsl(specs: &[MapSpec], distance: Distance, normals: Normals) -> String {
    use std::fmt::Write;
    let mut s = format!(
        "{}\n{}\n",
        crate::depthmap::octahedral::WGSL,
        crate::depthmap::lookup::LOOKUP_WGSL
    );
    let table = normals == Normals::Table;
    if table {
        s.push_str(crate::depthmap::normals::TABLE_WGSL);
        let _ = writeln!(s, "{}", registry::declaration(Resource::NormalTable));
    }
    for r in [
        Resource::DepthMapInfo,
        Resource::LookupPoints,
        Resource::LookupOut,
    ] {
        let _ = writeln!(s, "{}", registry::declaration(r));
    }
    for (k, spec) in specs.iter().enumerate() {
        let uint = spec.format() != Format::Float;
        let _ = writeln!(s, "{}", registry::depth_map_declaration(k as u32, uint));
    }
    s.push_str(
        "\n@compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {\n    \
         let i = id.x;\n    if i >= arrayLength(&lookup_points) { return; }\n    \
         let p = lookup_points[i].xyz;\n    var acc = dm_none();\n",
    );
    let info = registry::entry(Resource::DepthMapInfo).name;
    s.push_str(&crate::depthmap::lookup::maps_wgsl(
        specs,
        distance,
        table.then_some("dm_normal_table"),
        &|k| format!("{info}[{k}]"),
        &|k| registry::entry(Resource::DepthMap(k as u32)).name,
    ));
    if specs.is_empty() {
        s.push_str("    acc = dm_outside();\n");
    }
    s.push_str("    lookup_out[i] = vec4<f32>(acc.f, acc.n);\n}\n");
    s
}

/// The lookup kernel, validated.
pub fn lookup_module(
    specs: &[MapSpec],
    distance: Distance,
    normals: Normals,
) -> Result<Validated, Diagnostic> {
    validate(&Module {
        pass: "depthmap_lookup".into(),
        entry_point: "main".into(),
        source: lookup_kernel_wgsl(specs, distance, normals),
        regions: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bake_and_lookup_modules_validate() {
        bake_module().unwrap_or_else(|d| panic!("{}", d.message));
        let specs = [
            MapSpec::Cube {
                resolution: 16,
                format: Format::Float,
            },
            MapSpec::Ortho {
                direction: glam::Vec3::X,
                resolution: 16,
                layers: crate::depthmap::Layers::FrontBack,
                format: Format::Fixed16,
            },
        ];
        for normals in [Normals::Alu, Normals::Table] {
            lookup_module(&specs, crate::depthmap::lookup::DEFAULT_DISTANCE, normals)
                .unwrap_or_else(|d| panic!("{}", d.message));
        }
    }
}
