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
    /// The effect: its systems' validated modules, their descriptions and
    /// IR.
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
    /// Makes every `Collide` node `movable: true`, so that an app can place
    /// the whole effect (its emitters and every collider) at run time, as
    /// an engine's entity transform does (the Bevy plugin).
    pub movable_colliders: bool,
}

impl Overrides {
    /// Applies the overrides: the seed to the effect, the rest to each of
    /// its systems.
    fn apply(&self, e: &mut effect::Effect) {
        fn replace<T, U>(old: &mut Option<effect::Spanned<T>>, new: Option<U>, fallback: diag::Span)
        where
            U: Into<T>,
        {
            if let Some(v) = new {
                let at = old.as_ref().map_or(fallback, |s| s.span);
                *old = Some(effect::Spanned::new(v.into(), at));
            }
        }
        for s in &mut e.systems {
            let sys = &mut s.system;
            let fallback = sys.capacity.span;
            if let Some(c) = self.capacity {
                sys.capacity = effect::Spanned::new(c.into(), fallback);
            }
            replace(&mut sys.allocator, self.allocator, fallback);
            replace(&mut sys.passes, self.passes, fallback);
            replace(&mut sys.integrate, self.integrate, fallback);
            if self.movable_colliders {
                for (_, node) in &mut sys.nodes.0 {
                    if let effect::Node::Collide(c) = &mut node.value {
                        c.movable = true;
                    }
                }
            }
        }
        let fallback = e
            .systems
            .first()
            .map_or(e.shared.name.span, |s| s.system.capacity.span);
        replace(&mut e.shared.seed, self.seed, fallback);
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
    let mut effect = effect::parse(file).map_err(|d| vec![d])?;
    overrides.apply(&mut effect);
    let recorder = assets::Recorder::new(assets);
    let (ir, warnings) = ir::lower(&effect, file, &recorder)?;
    let compiled = codegen::generate(ir)?;
    let assets = recorder.into_read().into_iter().map(|(n, _)| n).collect();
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

/// The summary lines `snowdrift check` prints for an effect: one per
/// system ([`system_summary`]).
pub fn summary(c: &Compiled) -> String {
    c.systems
        .iter()
        .map(|s| system_summary(c, s) + "\n")
        .collect()
}

/// The summary line of one system of `c`: its passes, attributes, bytes
/// per particle, capacity, why it is stateful, its sort, trails and
/// neighbour grid (with the memory each takes).
pub fn system_summary(c: &Compiled, sys: &codegen::CompiledSystem) -> String {
    let d = &sys.desc;
    let passes: Vec<&str> = d.passes.iter().map(|p| p.name.as_str()).collect();
    let authored = sys
        .ir
        .attributes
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
    let grid = sys.ir.neighbors.as_ref().map_or(String::new(), |n| {
        let [x, y, z] = n.dims;
        format!(
            "; a neighbour grid of {x}x{y}x{z} cells {} wide with {} sum{}{} ({:.1} MiB: 8 bytes a cell, 24 a slot, 16 a sum a slot)",
            n.radius,
            n.sums.len(),
            if n.sums.len() == 1 { "" } else { "s" },
            if n.passes.len() > 1 {
                format!(" in {} passes", n.passes.len())
            } else {
                String::new()
            },
            n.bytes(d.capacity) as f64 / 1048576.0
        )
    });
    format!(
        "{}: {} pass{} ({}), {} attributes ({} declared), {} bytes per particle, capacity {}, {}{}{}{}",
        match c.form {
            ir::Form::OneSystem => c.name.clone(),
            ir::Form::Systems => format!("{}/{}", c.name, sys.name()),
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
        trail,
        grid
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
        let cap = e.systems[0].system.capacity.span;
        let seed = e.shared.seed.as_ref().expect("seed").span;
        Overrides {
            capacity: Some(16),
            seed: Some(9),
            passes: Some(effect::PassLayout::Split),
            ..Overrides::default()
        }
        .apply(&mut e);
        let c = &e.systems[0].system.capacity;
        assert_eq!((c.value, c.span), (16, cap));
        let s = e.shared.seed.expect("seed");
        assert_eq!((s.value, s.span), (9, seed));
        assert_ne!(seed, cap);
        // Not in the file: at the capacity.
        let p = e.systems[0].system.passes.as_ref().expect("passes");
        assert_eq!((p.value, p.span), (effect::PassLayout::Split, cap));
    }

    #[test]
    fn overrides_reach_every_system() {
        let text = r#"Effect(name: "x", systems: {
            "a": System(capacity: 8, nodes: {}),
            "b": System(capacity: 4, nodes: {}),
        })"#;
        let mut e = effect::parse(&SourceFile::new("x.ron", text)).expect("parses");
        Overrides {
            capacity: Some(32),
            allocator: Some(effect::Allocator::GpuFreeList),
            ..Overrides::default()
        }
        .apply(&mut e);
        for s in &e.systems {
            assert_eq!(s.system.capacity.value, 32, "{}", s.name.value);
            let a = s.system.allocator.as_ref().map(|a| a.value);
            assert_eq!(a, Some(effect::Allocator::GpuFreeList));
        }
    }
}
