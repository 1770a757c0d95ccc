//! The sort network's shader (`shaders/sort.wgsl`), validated by naga like
//! every generated module. It is hand-written: the network is the same for
//! every effect; what is per effect is the key pass, which can include
//! [`key_function`] (`sort_key(f, descending)`).

use super::validate::{Validated, struct_layout, validate, workgroup_size};
use crate::diag::Diagnostic;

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

pub const ENTRY_POINTS: [&str; 5] = [GLOBAL, LOCAL, INIT, SORTEDNESS, ENCODE_KEYS];

/// Bindings of group 0 (all entry points share one layout).
pub const KEYS: u32 = 0;
pub const ORDER: u32 = 1;
pub const PARAMS: u32 = 2;
pub const IN_ORDER: u32 = 3;

/// The validated module and what the runtime reads back from it.
#[derive(Clone, Debug)]
pub struct SortModule {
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
    let validated = validate_text(SOURCE)?;
    let workgroup = workgroup_size(&validated, GLOBAL)[0];
    for entry in ENTRY_POINTS {
        if workgroup_size(&validated, entry)[0] != workgroup {
            return Err(Diagnostic::error(
                Default::default(),
                format!("internal error: `{entry}` in sort.wgsl has another workgroup size"),
            ));
        }
    }
    let params_size = struct_layout(&validated, "SortPass").map_or(0, |s| s.size);
    let local = local_size(&validated.module).unwrap_or(crate::sort::LOCAL);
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
    validate(&super::wgsl::Module {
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
