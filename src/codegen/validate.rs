//! naga: every generated module is parsed and validated here, and what the
//! runtime needs (bindings and their kinds, workgroup sizes, uniform
//! layouts) is read back from the validated module rather than written
//! twice. Each global is mapped to its role through [`registry`]; one the
//! registry does not know is an internal error.

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};

use super::StateIo;
use super::desc::{
    Access, BindingDesc, BindingKind, SampleType, Stage, StorageFormat, StructDesc, TextureAccess,
    TextureDimension,
};
use super::registry;
use super::wgsl::Module;
use crate::diag::{Diagnostic, Span};

/// A module naga accepted, with its analysis.
#[derive(Clone, Debug)]
pub struct Validated {
    /// The parsed module (what the runtime gives wgpu as `ShaderSource::Naga`).
    pub module: naga::Module,
    /// The validator's analysis: which globals each entry point uses.
    pub info: ModuleInfo,
}

/// naga's refusal of a source: where (a byte range of the source, when
/// naga gives one) and its message, rendered against the source.
#[derive(Clone, Debug)]
pub struct NagaError {
    /// The first span naga's error names.
    pub at: Option<std::ops::Range<usize>>,
    /// naga's message with the source excerpt, the source named `path`.
    pub message: String,
}

/// Parses and validates WGSL text: the one place naga reads a source,
/// for every module (generated or written by hand). `path` names the
/// source in the message; `capabilities` are what the validator allows
/// (`Capabilities::default()` for everything handed to a device).
pub fn parse_and_validate(
    source: &str,
    path: &str,
    capabilities: Capabilities,
) -> Result<Validated, NagaError> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| NagaError {
        at: e.labels().next().and_then(|(s, _)| s.to_range()),
        message: e.emit_to_string_with_path(source, path),
    })?;
    let info = Validator::new(ValidationFlags::all(), capabilities)
        .validate(&module)
        .map_err(|e| NagaError {
            at: e.spans().next().and_then(|(s, _)| s.to_range()),
            message: e.emit_to_string_with_path(source, path),
        })?;
    Ok(Validated { module, info })
}

/// Parses and validates one generated module. A failure is a bug in
/// snowdrift; the diagnostic names the node whose code failed.
pub fn validate(m: &Module) -> Result<Validated, Diagnostic> {
    let path = format!("{}.wgsl", m.pass);
    parse_and_validate(&m.source, &path, Capabilities::default())
        .map_err(|e| internal(m, e.at, e.message))
}

fn internal(m: &Module, at: Option<std::ops::Range<usize>>, naga_text: String) -> Diagnostic {
    let region = at.and_then(|r| {
        m.regions
            .iter()
            .filter(|reg| reg.range.start <= r.start && r.start < reg.range.end)
            // The innermost region: the last one recorded that covers it.
            .min_by_key(|reg| reg.range.len())
    });
    let (span, what) = match region {
        Some(r) => (r.span, format!("the code generated for node `{}`", r.node)),
        None => (Span::default(), "generated code".to_string()),
    };
    let mut d = Diagnostic::error(
        span,
        format!(
            "internal error: {what} in pass `{}` failed naga validation",
            m.pass
        ),
    )
    .with_label("this is a bug in snowdrift, not in your effect")
    .with_note("please report it with this effect file");
    for line in naga_text.lines().filter(|l| !l.trim().is_empty()) {
        d = d.with_note(format!("naga: {line}"));
    }
    d
}

/// An internal error about a module as a whole (no node to blame).
fn internal_plain(m: &Module, what: String) -> Diagnostic {
    Diagnostic::error(
        Span::default(),
        format!("internal error in pass `{}`: {what}", m.pass),
    )
    .with_label("this is a bug in snowdrift, not in your effect")
    .with_note("please report it with this effect file")
}

/// The bindings the entry points `entries` really use, in binding order,
/// each with the stages that use it and its kind as naga declared it.
/// `io` says which particle buffer `src` and `dst` are in this pass. A
/// global that is not in the registry is an internal error.
pub fn bindings(
    m: &Module,
    v: &Validated,
    entries: &[(String, Stage)],
    io: StateIo,
) -> Result<Vec<BindingDesc>, Diagnostic> {
    let mut out: Vec<BindingDesc> = Vec::new();
    for (entry, stage) in entries {
        let Some(index) = v.module.entry_points.iter().position(|e| e.name == *entry) else {
            return Err(internal_plain(m, format!("no entry point `{entry}`")));
        };
        let uses = v.info.get_entry_point(index);
        for (h, gv) in v.module.global_variables.iter() {
            let Some(rb) = gv.binding.as_ref() else {
                continue;
            };
            let name = gv.name.clone().unwrap_or_default();
            let Some(row) = registry::by_name(&name) else {
                return Err(internal_plain(
                    m,
                    format!("the global `{name}` is not in the resource registry"),
                ));
            };
            if (row.group, row.binding) != (rb.group, rb.binding) {
                return Err(internal_plain(
                    m,
                    format!(
                        "`{name}` is declared at group {} binding {}, the registry says group {} binding {}",
                        rb.group, rb.binding, row.group, row.binding
                    ),
                ));
            }
            if uses[h].is_empty() {
                continue;
            }
            if let Some(b) = out.iter_mut().find(|b| b.name == name) {
                if !b.stages.contains(stage) {
                    b.stages.push(*stage);
                }
                continue;
            }
            let kind = binding_kind(&v.module, gv, &row)
                .map_err(|why| internal_plain(m, format!("`{name}`: {why}")))?;
            out.push(BindingDesc {
                group: rb.group,
                binding: rb.binding,
                name,
                resource: io.apply(row.resource),
                kind,
                stages: vec![*stage],
            });
        }
    }
    out.sort_by_key(|b| (b.group, b.binding));
    Ok(out)
}

/// What a global is, from its address space and type in naga's module.
fn binding_kind(
    module: &naga::Module,
    gv: &naga::GlobalVariable,
    row: &registry::Entry,
) -> Result<BindingKind, String> {
    use naga::{AddressSpace, ImageClass, ImageDimension, ScalarKind, TypeInner};
    match gv.space {
        AddressSpace::Uniform => {
            return Ok(BindingKind::Buffer {
                access: Access::Uniform,
            });
        }
        AddressSpace::Storage { access } => {
            let access = if access.contains(naga::StorageAccess::STORE) {
                Access::StorageReadWrite
            } else {
                Access::StorageRead
            };
            return Ok(BindingKind::Buffer { access });
        }
        AddressSpace::Handle => {}
        other => return Err(format!("address space {other:?} cannot be bound")),
    }
    match &module.types[gv.ty].inner {
        TypeInner::Sampler { comparison } => Ok(BindingKind::Sampler {
            comparison: *comparison,
            filtering: row.filterable,
        }),
        TypeInner::Image {
            dim,
            arrayed,
            class,
        } => {
            let dimension = match (dim, arrayed) {
                (ImageDimension::D2, false) => TextureDimension::D2,
                (ImageDimension::D2, true) => TextureDimension::D2Array,
                (ImageDimension::Cube, false) => TextureDimension::Cube,
                _ => {
                    return Err(format!(
                        "texture dimension {dim:?} (arrayed: {arrayed}) is not supported"
                    ));
                }
            };
            match class {
                ImageClass::Sampled { kind, multi: false } => {
                    let sample = match kind {
                        ScalarKind::Float => SampleType::Float {
                            filterable: row.filterable,
                        },
                        ScalarKind::Uint => SampleType::Uint,
                        _ => return Err(format!("sampled {kind:?} textures are not supported")),
                    };
                    Ok(BindingKind::Texture { dimension, sample })
                }
                ImageClass::Depth { multi: false } => Ok(BindingKind::Texture {
                    dimension,
                    sample: SampleType::Depth,
                }),
                ImageClass::Storage { format, access } => {
                    let format = match format {
                        naga::StorageFormat::Rgba8Unorm => StorageFormat::Rgba8Unorm,
                        naga::StorageFormat::Rgba16Float => StorageFormat::Rgba16Float,
                        naga::StorageFormat::Rgba32Float => StorageFormat::Rgba32Float,
                        naga::StorageFormat::R32Float => StorageFormat::R32Float,
                        naga::StorageFormat::R32Uint => StorageFormat::R32Uint,
                        other => return Err(format!("storage format {other:?} is not supported")),
                    };
                    let access = match (
                        access.contains(naga::StorageAccess::LOAD),
                        access.contains(naga::StorageAccess::STORE),
                    ) {
                        (true, true) => TextureAccess::ReadWrite,
                        (false, true) => TextureAccess::WriteOnly,
                        _ => TextureAccess::ReadOnly,
                    };
                    Ok(BindingKind::StorageTexture {
                        dimension,
                        format,
                        access,
                    })
                }
                other => Err(format!("image class {other:?} is not supported")),
            }
        }
        other => Err(format!("a handle of type {other:?} cannot be bound")),
    }
}

/// The `@workgroup_size` of the entry point `entry`, as naga read it;
/// `[1, 1, 1]` when the module has no such entry point.
pub fn workgroup_size(v: &Validated, entry: &str) -> [u32; 3] {
    v.module
        .entry_points
        .iter()
        .find(|e| e.name == entry)
        .map_or([1, 1, 1], |e| e.workgroup_size)
}

/// A struct's size and member offsets as naga laid them out.
pub fn struct_layout(v: &Validated, name: &str) -> Option<StructDesc> {
    v.module.types.iter().find_map(|(_, ty)| {
        if ty.name.as_deref() != Some(name) {
            return None;
        }
        match &ty.inner {
            naga::TypeInner::Struct { members, span } => Some(StructDesc {
                size: *span,
                members: members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect(),
            }),
            _ => None,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codegen::desc::Resource;
    use crate::codegen::registry::{MAX_DEPTH_MAPS, all, declaration};

    fn module(source: String) -> Module {
        Module {
            pass: "test".into(),
            entry_point: "main".into(),
            source,
            regions: Vec::new(),
        }
    }

    /// A module that declares and uses every row of the registry.
    fn every_resource() -> String {
        let mut s = String::from(
            "struct Particle { l0: vec4<f32> }\n\
             struct Globals { time: f32 }\n\
             struct Params { p: f32 }\n\
             struct Counters { n: atomic<u32> }\n\
             struct FreeList { count: atomic<i32>, slots: array<u32> }\n\
             struct DispatchArgs { x: u32 }\n\
             struct Camera { view_proj: mat4x4<f32> }\n\
             struct SortPass { p: u32 }\n\
             struct SortView { size: u32 }\n\
             struct SplatTarget { width: u32 }\n\
             struct DrawArgs { instances: atomic<u32> }\n\
             struct DmMap { a: vec4<f32> }\n\
             struct Bake { info: vec4<f32> }\n\
             struct Events { count: atomic<u32>, records: array<vec4<f32>> }\n\
             struct TileGrid { runs: u32 }\n\
             struct TileState { large: atomic<u32> }\n\
             struct Solid { color: vec4<f32> }\n\
             struct Post { sigma: f32 }\n",
        );
        for e in all() {
            s.push_str(&declaration(e.resource));
            s.push('\n');
        }
        s.push_str(
            "@compute @workgroup_size(1)\nfn main() {\n\
             var x = globals.time + params.p + src[0].l0.x + camera.view_proj[0].x;\n\
             dst[0].l0 = vec4<f32>(x);\n\
             atomicAdd(&counters.n, 1u);\n\
             dead_list[0] = spawn_slots[0];\n\
             atomicAdd(&free_list.count, 1);\n\
             indirect.x = free_list.slots[0];\n\
             sort_order[0] = sort_keys[0];\n\
             sort_order[1] = sort_pass.p + sort_view.size;\n\
             atomicAdd(&sort_in_order[0], 1u);\n\
             atomicAdd(&splat_accum[0], 1u);\n\
             atomicAdd(&splat_accum[0], splat_target.width);\n\
             x += scene_depth[0];\n\
             large_list[atomicAdd(&large_draw.instances, 1u)] = large_list_read[0];\n\
             x += textureSampleLevel(sprite_texture, sprite_sampler, vec2<f32>(0.5), 0.0).x;\n\
             x += depth_maps[0].a.x + bake.info.x + lookup_points[0].x;\n\
             lookup_out[0] = vec4<f32>(x);\n\
             trail[0] = lookup_out[1];\n\
             events.records[atomicAdd(&events.count, 1u)] = trail[1];\n\
             event_args[0].x = indirect.x;\n\
             tile_hist[0] = tile_grid.runs + tile_records[0].x + tile_lists[0].x;\n\
             tile_pairs[0] = atomicAdd(&tile_state.large, atomicLoad(&tile_draw.instances));\n\
             tile_out[0] = vec4<f32>(x) + spawn_meshes[0] + particle_mesh[0];\n\
             x += textureLoad(dm_normal_table, vec2<u32>(0u), 0).x;\n\
             x += textureSampleLevel(depth_map_0, depth_sampler, vec2<f32>(0.5), 0, 0.0).x;\n\
             x += solid.color.x + placements[0][0].x + post.sigma;\n\
             x += textureSampleLevel(source, linear_clamp, vec2<f32>(0.5), 0.0).x;\n\
             x += textureLoad(glow, vec2<u32>(0u), 0).x + textureLoad(picture, vec2<u32>(0u), 0).x;\n\
             x += textureLoad(soft_depth, vec2<u32>(0u), 0);\n\
             grid_ranks[0] = atomicAdd(&grid_counts[0], 1u) + grid_blocks[0];\n\
             grid_order[grid_starts[0]] = grid_ranks[1];\n\
             grid_positions[0] = vec4<f32>(x);\n\
             neighbor_sums[0] = vec4<f32>(x);\n",
        );
        for n in 1..MAX_DEPTH_MAPS {
            s.push_str(&format!(
                "x += textureLoad(depth_map_{n}, vec2<i32>(0), 0, 0).x;\n"
            ));
        }
        s.push_str("dst[1].l0 = vec4<f32>(x);\n}\n");
        s
    }

    #[test]
    fn every_registry_row_reads_back_with_its_role_and_kind() {
        let m = module(every_resource());
        let v = validate(&m).unwrap_or_else(|d| panic!("{d:?}"));
        let b = bindings(&m, &v, &[("main".into(), Stage::Compute)], StateIo::FORWARD)
            .unwrap_or_else(|d| panic!("{}", d.message));
        assert_eq!(b.len(), all().len(), "every row is bound once");
        let kind = |r: Resource| b.iter().find(|x| x.resource == r).map(|x| x.kind);
        assert_eq!(
            kind(Resource::Camera),
            Some(BindingKind::Buffer {
                access: Access::Uniform
            })
        );
        assert_eq!(
            kind(Resource::SplatAccum),
            Some(BindingKind::Buffer {
                access: Access::StorageReadWrite
            })
        );
        assert_eq!(
            kind(Resource::SpriteTexture),
            Some(BindingKind::Texture {
                dimension: TextureDimension::D2,
                sample: SampleType::Float { filterable: true }
            })
        );
        assert_eq!(
            kind(Resource::DepthMap(3)),
            Some(BindingKind::Texture {
                dimension: TextureDimension::D2Array,
                sample: SampleType::Float { filterable: false }
            })
        );
        assert_eq!(
            kind(Resource::NormalTable),
            Some(BindingKind::Texture {
                dimension: TextureDimension::D2,
                sample: SampleType::Float { filterable: false }
            })
        );
        assert_eq!(
            kind(Resource::SceneDepth),
            Some(BindingKind::Buffer {
                access: Access::StorageRead
            })
        );
        assert_eq!(
            kind(Resource::DepthSampler),
            Some(BindingKind::Sampler {
                comparison: false,
                filtering: false
            })
        );
        let camera = b.iter().find(|x| x.resource == Resource::Camera);
        assert_eq!(camera.map(|c| (c.group, c.binding)), Some((1, 0)));
    }

    #[test]
    fn an_unknown_global_is_an_internal_error() {
        let m = module(
            "@group(0) @binding(0) var<storage, read_write> mystery: array<u32>;\n\
             @compute @workgroup_size(1)\nfn main() { mystery[0] = 1u; }\n"
                .into(),
        );
        let v = validate(&m).unwrap_or_else(|d| panic!("{}", d.message));
        let e = bindings(&m, &v, &[("main".into(), Stage::Compute)], StateIo::FORWARD)
            .expect_err("an unknown global must not be dropped");
        assert!(e.message.contains("internal error"), "{}", e.message);
        assert!(e.message.contains("mystery"), "{}", e.message);
    }

    #[test]
    fn a_registry_name_at_the_wrong_binding_is_an_internal_error() {
        let m = module(
            "@group(0) @binding(7) var<storage, read_write> dead_list: array<u32>;\n\
             @compute @workgroup_size(1)\nfn main() { dead_list[0] = 1u; }\n"
                .into(),
        );
        let v = validate(&m).unwrap_or_else(|d| panic!("{}", d.message));
        let e = bindings(&m, &v, &[("main".into(), Stage::Compute)], StateIo::FORWARD)
            .expect_err("a misplaced binding must be refused");
        assert!(e.message.contains("binding 7"), "{}", e.message);
    }
}
