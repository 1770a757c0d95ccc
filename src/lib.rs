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

#![warn(missing_docs)]

pub mod assets;
#[cfg(feature = "bench")]
pub mod bench;
pub mod codegen;
pub mod depthmap;
pub mod diag;
pub mod effect;
pub mod io;
pub mod ir;
pub mod mesh;
#[cfg(feature = "render")]
pub mod render;
#[cfg(feature = "gpu")]
pub mod runtime;
pub mod scene;
pub mod sort;
pub mod structs;

pub use codegen::Compiled;
pub use diag::{Diagnostic, SourceFile};

/// A compiled effect and the warnings found on the way.
#[derive(Debug)]
pub struct Compilation {
    /// The validated modules, their description and the IR (an effect
    /// with `systems`: its first system, the others in
    /// [`Compiled::others`]).
    pub compiled: Compiled,
    /// Warnings (the effect compiled anyway).
    pub warnings: Vec<Diagnostic>,
    /// The asset names the effect read (meshes, the sprite texture), in
    /// the order it read them: what a reloader watches.
    pub assets: Vec<String>,
}

/// Settings that replace the file's own, as if the author had written them
/// (benchmarks and tests; the command line has no flags for them). A
/// diagnostic about a replaced setting points at the setting it replaces
/// in the file, or, where the file does not have that setting, at its
/// `capacity`.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Replaces `capacity` (most particles alive at once); still checked
    /// against 1 to 2^26 like the file's own.
    pub capacity: Option<u32>,
    /// Replaces `seed`, the random seed.
    pub seed: Option<u32>,
    /// Replaces `allocator` (`CpuHeap` or `GpuFreeList`).
    pub allocator: Option<effect::Allocator>,
    /// Replaces `passes` (`Fused` or `Split`).
    pub passes: Option<effect::PassLayout>,
    /// Replaces `integrate` (`SemiImplicitEuler` or `Verlet`).
    pub integrate: Option<effect::Integrator>,
}

impl Overrides {
    fn apply(&self, e: &mut effect::Effect) {
        let fallback = e.capacity.as_ref().map_or(e.name.span, |c| c.span);
        fn replace<T, U>(old: &mut Option<effect::Spanned<T>>, new: Option<U>, fallback: diag::Span)
        where
            U: Into<T>,
        {
            if let Some(v) = new {
                let at = old.as_ref().map_or(fallback, |s| s.span);
                *old = Some(effect::Spanned::new(v.into(), at));
            }
        }
        if let Some(c) = self.capacity {
            e.capacity = Some(effect::Spanned::new(c.into(), fallback));
        }
        replace(&mut e.seed, self.seed, fallback);
        replace(&mut e.allocator, self.allocator, fallback);
        replace(&mut e.passes, self.passes, fallback);
        replace(&mut e.integrate, self.integrate, fallback);
    }
}

/// RON text to validated passes: parse, lower, generate, validate. The
/// files the effect names are read from the file system, relative to the
/// folder of `file`'s name ([`compile_with_assets`] takes another source).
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
    compile_with_assets(file, overrides, &assets::FileSystem)
}

/// [`compile_with`] reading the files the effect names (meshes, the sprite
/// texture) from `assets`, by the names [`assets::resolve`] gives: the
/// compiler opens no file itself, so an effect compiles from memory, an
/// app's asset system or a browser's fetches the same as from disk.
pub fn compile_with_assets(
    file: &SourceFile,
    overrides: &Overrides,
    assets: &dyn assets::AssetSource,
) -> Result<Compilation, Vec<Diagnostic>> {
    let effect = effect::parse(file).map_err(|d| vec![d])?;
    let mut sources = effect.systems().map_err(|d| vec![d])?;
    for s in &mut sources {
        overrides.apply(&mut s.effect);
    }
    let systems = ir::Systems::new(&sources)?;
    let recorder = assets::Recorder::new(assets);
    // Every system's problems, in file order.
    let mut irs = Vec::new();
    let mut warnings = Vec::new();
    let mut errors = Vec::new();
    for (i, s) in sources.iter().enumerate() {
        match ir::lower_system(s, &systems, i, file, &recorder) {
            Ok((ir, w)) => {
                irs.push(ir);
                warnings.extend(w);
            }
            Err(d) => errors.extend(d),
        }
    }
    if !errors.is_empty() {
        errors.sort_by_key(|d| d.span.start);
        return Err(errors);
    }
    ir::link(&mut irs);
    let mut systems = Vec::new();
    for ir in &irs {
        match codegen::generate(ir) {
            Ok(c) => systems.push(c),
            Err(d) => errors.extend(d),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let assets = recorder.into_read().into_iter().map(|(n, _)| n).collect();
    let mut compiled = systems.remove(0);
    compiled.others = systems;
    Ok(Compilation {
        compiled,
        warnings,
        assets,
    })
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
    let sort = match d.sort {
        codegen::desc::SortDesc::None => String::new(),
        codegen::desc::SortDesc::Full => {
            format!("; {}", sort::summary(d.capacity, sort::Mode::Full))
        }
        codegen::desc::SortDesc::OddEvenMerge { passes_per_frame } => format!(
            "; {}",
            sort::summary(d.capacity, sort::Mode::Amortised { passes_per_frame })
        ),
    };
    let trail = d.trail.map_or(String::new(), |t| {
        format!(
            "; trails of {} positions every {} step{} ({:.1} MiB: capacity x length x 16 bytes)",
            t.length,
            t.every,
            if t.every == 1 { "" } else { "s" },
            t.bytes(d.capacity) as f64 / 1048576.0
        )
    });
    format!(
        "{}: {} pass{} ({}), {} attributes ({} declared), {} bytes per particle, capacity {}, {}{}{}",
        match &c.ir.system {
            Some(s) => format!("{}/{s}", d.effect),
            None => d.effect.clone(),
        },
        passes.len(),
        if passes.len() == 1 { "" } else { "es" },
        passes.join(", "),
        d.particle.fields.len(),
        authored,
        d.particle.stride,
        d.capacity,
        state,
        sort,
        trail
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_keep_the_span_of_the_setting_they_replace() {
        let text = "Effect(name: \"x\", capacity: 8, seed: 5, nodes: {})";
        let file = SourceFile::new("x.ron", text);
        let mut e = effect::parse(&file).expect("parses");
        let cap = e.capacity.as_ref().expect("capacity").span;
        let seed = e.seed.as_ref().expect("seed").span;
        Overrides {
            capacity: Some(16),
            seed: Some(9),
            passes: Some(effect::PassLayout::Split),
            ..Overrides::default()
        }
        .apply(&mut e);
        let c = e.capacity.as_ref().expect("capacity");
        assert_eq!((c.value, c.span), (16, cap));
        let s = e.seed.expect("seed");
        assert_eq!((s.value, s.span), (9, seed));
        assert_ne!(seed, cap);
        // Not in the file: at the capacity.
        let p = e.passes.expect("passes");
        assert_eq!((p.value, p.span), (effect::PassLayout::Split, cap));
    }
}
