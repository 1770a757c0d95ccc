//! The modules written by hand in `shaders/` that are no pass of an
//! effect: the picture's post-processing ([`super::post`]), the
//! colliders' solids ([`super::solids`]) and the window's blit
//! ([`super::blit`]). Each is the shared structs it reads, its bindings
//! declared from the registry ([`super::registry::declaration`], like
//! every generated module), then its file of `shaders/`; [`compile`]
//! parses and validates it with naga ([`super::validate::parse_and_validate`],
//! the one place a source is read) and reads its bindings back, so the
//! renderer makes its layouts and groups from the same description as a
//! pass's.

use super::StateIo;
use super::desc::{BindingDesc, Stage};
use super::registry::{self, Resource};
use super::validate::{self, Validated};
use super::wgsl::Module;

/// A hand-written module naga accepted, and the bindings its entry points
/// use.
#[derive(Clone, Debug)]
pub struct HandModule {
    /// Its name (`post`, `solids`, `blit`): labels and messages.
    pub name: &'static str,
    /// naga's module, handed to wgpu as is.
    pub validated: Validated,
    /// The bindings its entry points use, in (group, binding) order.
    pub bindings: Vec<BindingDesc>,
}

/// The declarations of `resources`, one line each, as the registry has
/// them.
pub fn declarations(resources: &[Resource]) -> String {
    resources
        .iter()
        .map(|r| registry::declaration(*r) + "\n")
        .collect()
}

/// Validates `source` (the module `name`, whose file is
/// `shaders/{name}.wgsl`) and reads back the bindings of its `entries`;
/// naga's message (or a binding the registry does not know) on failure.
pub fn compile(
    name: &'static str,
    source: String,
    entries: &[(&str, Stage)],
) -> Result<HandModule, String> {
    let path = format!("shaders/{name}.wgsl");
    let validated =
        validate::parse_and_validate(&source, &path, naga::valid::Capabilities::default())
            .map_err(|e| e.message)?;
    let module = Module {
        pass: name.into(),
        entry_point: entries.first().map_or(String::new(), |e| e.0.to_string()),
        source,
        regions: Vec::new(),
    };
    let entries: Vec<(String, Stage)> = entries.iter().map(|(e, s)| (e.to_string(), *s)).collect();
    let bindings = validate::bindings(&module, &validated, &entries, StateIo::FORWARD)
        .map_err(|d| d.message)?;
    Ok(HandModule {
        name,
        validated,
        bindings,
    })
}

/// naga's parse and validation of WGSL written by hand with every
/// capability allowed (tests of the shader libraries: octahedral encoding,
/// the normal table); errors rendered as text.
pub fn validate_library(wgsl: &str) -> Result<naga::Module, String> {
    validate::parse_and_validate(wgsl, "wgsl", naga::valid::Capabilities::all())
        .map(|v| v.module)
        .map_err(|e| e.message)
}
