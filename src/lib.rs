//! snowdrift: a shader-pipeline compiler and wgpu runtime for large GPU
//! particle systems, after Kolb, Latta and Rezk-Salama, "Hardware-based
//! Simulation and Collision Detection for Large Particle Systems" (2004).
//!
//! The layers, each only using the ones before it:
//!
//! 1. [`effect`]: the RON file format as serde types, with spans.
//! 2. [`ir`]: the checked effect graph (names resolved, types checked,
//!    order of operations explicit).
//! 3. [`codegen`]: WGSL per pass from the IR, validated by naga, and the
//!    pass description the runtime consumes.
//! 4. [`runtime`]: wgpu buffers, the allocators and the frame schedule.
//!
//! ```no_run
//! let file = snowdrift::SourceFile::read("pipelines/fountain.ron".as_ref())?;
//! let compiled = snowdrift::compile(&file).map_err(|d| snowdrift::diag::render_all(&d, &file));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod bench;
pub mod codegen;
pub mod depthmap;
pub mod diag;
pub mod effect;
pub mod io;
pub mod ir;
pub mod mesh;
pub mod runtime;

pub use codegen::Compiled;
pub use diag::{Diagnostic, SourceFile};

/// A compiled effect and the warnings found on the way.
#[derive(Debug)]
pub struct Compilation {
    pub compiled: Compiled,
    pub warnings: Vec<Diagnostic>,
}

/// Settings that replace the file's own, as if the author had written them
/// (the command line's `--capacity`, benchmarks, tests). A value that is out
/// of range is reported at the setting it replaces.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub capacity: Option<u32>,
    pub seed: Option<u32>,
    pub allocator: Option<effect::Allocator>,
    pub passes: Option<effect::PassLayout>,
    pub integrate: Option<effect::Integrator>,
}

impl Overrides {
    fn apply(&self, e: &mut effect::Effect) {
        let at = e.capacity.span;
        let set = |v| Some(effect::Spanned::new(v, at));
        if let Some(c) = self.capacity {
            e.capacity = effect::Spanned::new(c as i64, at);
        }
        if let Some(s) = self.seed {
            e.seed = set(s as i64);
        }
        if let Some(a) = self.allocator {
            e.allocator = Some(effect::Spanned::new(a, at));
        }
        if let Some(p) = self.passes {
            e.passes = Some(effect::Spanned::new(p, at));
        }
        if let Some(i) = self.integrate {
            e.integrate = Some(effect::Spanned::new(i, at));
        }
    }
}

/// RON text to validated passes: parse, lower, generate, validate.
///
/// On failure returns every diagnostic found (warnings included), each
/// pointing into `file`; render them with [`diag::render_all`].
pub fn compile(file: &SourceFile) -> Result<Compilation, Vec<Diagnostic>> {
    compile_with(file, &Overrides::default())
}

/// [`compile`] with some of the file's settings replaced.
pub fn compile_with(
    file: &SourceFile,
    overrides: &Overrides,
) -> Result<Compilation, Vec<Diagnostic>> {
    let mut effect = effect::parse(file).map_err(|d| vec![d])?;
    overrides.apply(&mut effect);
    let (ir, warnings) = ir::lower(&effect, file)?;
    let compiled = codegen::generate(&ir)?;
    Ok(Compilation { compiled, warnings })
}

/// [`compile`] for text in memory; `name` is what diagnostics call the file.
pub fn compile_str(name: &str, text: &str) -> Result<Compilation, (SourceFile, Vec<Diagnostic>)> {
    let file = SourceFile::new(name, text);
    compile(&file).map_err(|d| (file, d))
}

/// The one-line summary `snowdrift check` prints for an effect.
pub fn summary(c: &Compiled) -> String {
    let d = &c.desc;
    let passes: Vec<&str> = d.passes.iter().map(|p| p.name.as_str()).collect();
    let authored =
        c.ir.attributes
            .iter()
            .filter(|(_, a)| a.role == ir::AttrRole::Author)
            .count();
    let state = match &d.stateful_because {
        None => "stateless (closed form, no simulation pass)".to_string(),
        Some(why) => format!("stateful: {why}"),
    };
    format!(
        "{}: {} pass{} ({}), {} attributes ({} declared), {} bytes per particle, capacity {}, {}",
        d.effect,
        passes.len(),
        if passes.len() == 1 { "" } else { "es" },
        passes.join(", "),
        d.particle.fields.len(),
        authored,
        d.particle.stride,
        d.capacity,
        state
    )
}
