//! The sort network's shader (`shaders/sort.wgsl`), validated by naga like
//! every generated module. Its text is hand-written (the network is the
//! same for every effect) and its bindings are the registry's
//! ([`BINDINGS`], declared in front of it). What is per effect is the key
//! pass, generated here by [`key_module`] from the effect: for every
//! position `i` of the network, `slot = sort_order[i]`, and `sort_keys[i]`
//! is the sort key of the slot's key expression (the distance to the
//! camera's eye by default), or `DEAD_KEY` when the slot is `>= range` or
//! dead. Keys are descending: the largest key (the farthest particle) is
//! drawn first, for distances and for the author's `key:` alike.

use super::registry::{self, Resource};
use super::validate::{Validated, struct_layout, validate, workgroup_size};
use super::wgsl::{Module, SystemRef, Writer};
use crate::codegen::desc::ParticleLayout;
use crate::diag::Diagnostic;
use crate::ir::{Allocator, SortKey};

/// The shader text.
pub const SOURCE: &str = include_str!("../../shaders/sort.wgsl");

/// One pass over the whole network, a thread per pair.
pub const GLOBAL: &str = "sort_global";
/// Fused passes in workgroup memory ([`crate::sort::Dispatch::Local`]).
pub const LOCAL: &str = "sort_local";
/// The identity order for a range of positions.
pub const INIT: &str = "sort_init";
/// Adjacent pairs in order, counted with `atomicAdd`.
pub const SORTEDNESS: &str = "sort_sortedness";
/// f32 bits to sort keys in place (tests, benchmarks).
pub const ENCODE_KEYS: &str = "sort_encode_keys";

/// The order's stable compaction after a shrink (one workgroup).
pub const COMPACT: &str = "sort_compact";

/// Every entry point of `shaders/sort.wgsl` (checked to share one
/// workgroup size).
pub const ENTRY_POINTS: [&str; 6] = [GLOBAL, LOCAL, INIT, SORTEDNESS, ENCODE_KEYS, COMPACT];

/// The registry's resources the network's module binds, all in group 0.
pub const BINDINGS: [Resource; 4] = [
    Resource::SortKeys,
    Resource::SortOrder,
    Resource::SortPass,
    Resource::SortInOrder,
];

/// The generated key pass's entry point and pass name.
pub const KEY_PASS: &str = "sort_key_pass";

/// A resource's binding number in group 0 (the registry's).
pub fn binding(r: Resource) -> u32 {
    registry::entry(r).binding
}

/// The network's module text: the registry's declarations, then
/// `shaders/sort.wgsl`.
pub fn source() -> String {
    let mut s = String::from("// Bindings from the registry (src/codegen/registry.rs).\n");
    for r in BINDINGS {
        s.push_str(&registry::declaration(r));
        s.push('\n');
    }
    s.push('\n');
    s.push_str(SOURCE);
    s
}

/// The network's module for one entry point (for the pass description).
pub fn entry_module(entry: &str) -> Module {
    Module {
        pass: entry.into(),
        entry_point: entry.into(),
        source: source(),
        regions: Vec::new(),
    }
}

/// The validated module and what the runtime reads back from it.
#[derive(Clone, Debug)]
pub struct SortModule {
    /// naga's module of [`source`], all entry points included.
    pub validated: Validated,
    /// Threads per workgroup (the same for every entry point).
    pub workgroup: u32,
    /// Size of the `SortPass` uniform.
    pub params_size: u32,
    /// Elements per workgroup of `sort_local`.
    pub local: u32,
}

/// Parses and validates `shaders/sort.wgsl`.
pub fn module() -> Result<SortModule, Diagnostic> {
    let validated = validate_text(&source())?;
    let workgroup = workgroup_size(&validated, GLOBAL)[0];
    for entry in ENTRY_POINTS {
        if workgroup_size(&validated, entry)[0] != workgroup {
            return Err(Diagnostic::error(
                Default::default(),
                format!("internal error: `{entry}` in sort.wgsl has another workgroup size"),
            ));
        }
    }
    let internal = |what: &str| {
        Diagnostic::error(
            Default::default(),
            format!("internal error: sort.wgsl {what}"),
        )
    };
    let params_size = struct_layout(&validated, "SortPass")
        .ok_or_else(|| internal("has no `struct SortPass`"))?
        .size;
    if params_size != std::mem::size_of::<crate::structs::SortPass>() as u32 {
        return Err(internal("lays `SortPass` out unlike `structs::SortPass`"));
    }
    let local = local_size(&validated.module)
        .ok_or_else(|| internal("has no `const LOCAL: u32` literal"))?;
    Ok(SortModule {
        validated,
        workgroup,
        params_size,
        local,
    })
}

/// The WGSL function a key pass includes to turn its f32 key into a sort
/// key: `fn sort_key(f: f32, descending: bool) -> u32` and `DEAD_KEY`.
pub fn key_function() -> &'static str {
    let start = SOURCE.find("// The key of a slot").unwrap_or(0);
    let end = SOURCE[start..]
        .find("// Thread t's pair")
        .map_or(SOURCE.len(), |e| start + e);
    &SOURCE[start..end]
}

/// The one place this module builds a [`super::wgsl::Module`] (whose shape
/// may move with the codegen's restructuring).
fn validate_text(source: &str) -> Result<Validated, Diagnostic> {
    validate(&Module {
        pass: "sort".into(),
        entry_point: GLOBAL.into(),
        source: source.into(),
        regions: Vec::new(),
    })
}

/// The `LOCAL` constant as naga evaluated it.
fn local_size(m: &naga::Module) -> Option<u32> {
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some("LOCAL"))?;
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => Some(v),
        _ => None,
    }
}

/// The effect's key pass (role `SortStage`): one invocation per position of
/// the network, reading the state the step wrote.
pub fn key_module(s: SystemRef<'_>, layout: &ParticleLayout) -> Module {
    let fx = s.fx;
    let mut w = Writer::new(s, layout);
    w.header(KEY_PASS);
    w.particle_struct();
    w.globals_struct();
    w.params_struct();
    w.line("// The camera's eye (distance keys) and the network's size.");
    w.gpu_struct::<crate::structs::SortView>();
    w.bindings(&[
        Resource::Globals,
        Resource::Params,
        Resource::StateCurrent,
        Resource::SortKeys,
        Resource::SortOrder,
        Resource::SortView,
    ]);
    w.line(key_function());
    w.entry_point(KEY_PASS, "i", "sort_view.size");
    let range = match fx.allocator {
        Allocator::CpuHeap => "globals.range",
        Allocator::GpuFreeList => "globals.capacity",
    };
    w.line("let slot = sort_order[i];");
    w.open(format!("if (slot >= {range}) {{"));
    w.line("sort_keys[i] = DEAD_KEY;");
    w.line("return;");
    w.close();
    w.line("let p = &src[slot];");
    w.load_live_particle(&["sort_keys[i] = DEAD_KEY;", "return;"], None);
    let key = match fx.sort_key {
        SortKey::Distance => "distance(a_position, sort_view.eye.xyz)".to_string(),
        SortKey::Expr(h) => {
            w.ensure_values(&[h]);
            w.expr(h)
        }
    };
    w.line(format!("sort_keys[i] = sort_key({key}, true);"));
    w.close();
    w.finish(KEY_PASS, KEY_PASS)
}
