//! naga: every generated module is parsed and validated here, and what the
//! runtime needs (bindings, workgroup sizes, uniform layouts) is read back
//! from the validated module rather than written twice.

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};

use super::desc::{Access, BindingDesc, Resource, StructDesc};
use super::wgsl::Module;
use crate::diag::{Diagnostic, Span};

/// A module naga accepted, with its analysis.
#[derive(Clone, Debug)]
pub struct Validated {
    pub module: naga::Module,
    pub info: ModuleInfo,
}

/// Parses and validates one generated module. A failure is a bug in
/// snowdrift; the diagnostic names the node whose code failed.
pub fn validate(m: &Module) -> Result<Validated, Diagnostic> {
    let path = format!("{}.wgsl", m.pass);
    let module = naga::front::wgsl::parse_str(&m.source).map_err(|e| {
        let at = e.labels().next().and_then(|(s, _)| s.to_range());
        internal(m, at, e.emit_to_string_with_path(&m.source, &path))
    })?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| {
            let at = e.spans().next().and_then(|(s, _)| s.to_range());
            internal(m, at, e.emit_to_string_with_path(&m.source, &path))
        })?;
    Ok(Validated { module, info })
}

/// Validates WGSL text from elsewhere (tests, `--check-wgsl`).
pub fn validate_source(source: &str) -> Result<Validated, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok(Validated { module, info })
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

/// The bindings an entry point really uses, in binding order.
pub fn bindings(v: &Validated, entry: &str, src: Resource, dst: Resource) -> Vec<BindingDesc> {
    let Some(index) = v.module.entry_points.iter().position(|e| e.name == entry) else {
        return Vec::new();
    };
    let uses = v.info.get_entry_point(index);
    let mut out: Vec<BindingDesc> = v
        .module
        .global_variables
        .iter()
        .filter_map(|(h, gv)| {
            let rb = gv.binding.as_ref()?;
            if uses[h].is_empty() {
                return None;
            }
            let name = gv.name.clone().unwrap_or_default();
            let resource = match name.as_str() {
                "globals" => Resource::Globals,
                "params" => Resource::Params,
                "src" => src,
                "dst" => dst,
                "counters" => Resource::Counters,
                "dead_list" => Resource::DeadList,
                "spawn_slots" => Resource::SpawnSlots,
                "free_list" => Resource::FreeList,
                "indirect" => Resource::Indirect,
                _ => return None,
            };
            let access = match gv.space {
                naga::AddressSpace::Uniform => Access::Uniform,
                naga::AddressSpace::Storage { access }
                    if access.contains(naga::StorageAccess::STORE) =>
                {
                    Access::StorageReadWrite
                }
                _ => Access::StorageRead,
            };
            Some(BindingDesc {
                group: rb.group,
                binding: rb.binding,
                name,
                resource,
                access,
            })
        })
        .collect();
    out.sort_by_key(|b| (b.group, b.binding));
    out
}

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
