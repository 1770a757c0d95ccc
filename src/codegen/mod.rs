//! IR to validated WGSL, one module per pass, plus the pass description.
//!
//! Which passes an effect gets is decided here from the IR: stateless
//! effects get a birth pass and an evaluation pass and no simulation at all;
//! stateful ones get birth and either one fused update pass or the paper's
//! separate velocity and position passes; the GPU free list adds a one-thread
//! `prepare` pass for its indirect dispatch; an effect that renders gets
//! the sprite shader. Each pass is described by its role ([`PassRole`]) and
//! kind ([`PassKind`]: a compute dispatch, or a render pipeline's state),
//! so the runtime finds passes by role, never by position.
//!
//! - [`registry`]: the one table of resources a module may bind (role,
//!   WGSL name and declaration, group and binding).
//! - [`wgsl`]: the writer, one module per pass.
//! - [`validate`]: naga parse and validation; bindings and their kinds,
//!   workgroup sizes and struct layouts read back.
//! - [`desc`]: the pass description the runtime consumes.
//! - [`layout`], [`blocks`], [`targets`]: particle lanes, `shaders/`
//!   building blocks, other shading languages.
//!
//! Invariants: codegen never touches wgpu; every module is validated by naga
//! before it leaves this module, and all failing modules are reported at
//! once; bindings (with their kinds), workgroup sizes and uniform offsets in
//! the description come from naga's view of the module, and a global the
//! registry does not know is an internal error.

pub mod bake;
pub mod blocks;
pub mod desc;
pub mod layout;
pub mod post;
pub mod registry;
pub mod solids;
pub mod sort;
pub mod targets;
pub mod validate;
pub mod wgsl;

use desc::{
    AllocatorDesc, BurstDesc, DeathsDesc, Dispatch, EmitterDesc, ParamDesc, PassDesc, PassKind,
    PassRole, PipelineDesc, RateDesc, RenderState, Resource, SortDesc, Stage, Topology,
};
use validate::Validated;
use wgsl::{Module, Phase};

use crate::diag::Diagnostic;
use crate::ir::{self, Allocator, PassLayout, Rate, Statefulness};

/// One pass: its description, the WGSL text and naga's module of it.
#[derive(Clone, Debug)]
pub struct CompiledPass {
    /// What the runtime needs to run it: role, kind and bindings.
    pub desc: PassDesc,
    /// The generated WGSL text (what `snowdrift build` writes).
    pub wgsl: String,
    /// naga's module and analysis of `wgsl`, handed to wgpu as is.
    pub validated: Validated,
}

/// Everything the runtime needs: the description, the validated passes and
/// the IR (for the CPU side of births: rates and lifetimes).
///
/// One particle system. An effect with `systems` compiles to its first
/// system, holding the others in [`Compiled::others`]: the runtime and the
/// renderer run and draw them all ([`Compiled::systems`]).
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The checked effect the passes were generated from.
    pub ir: ir::Effect,
    /// The pass description the runtime consumes.
    pub desc: PipelineDesc,
    /// Passes in step order, then the evaluation pass if any, then the
    /// sprite shader if the effect renders, then (additive effects) the
    /// compute splat, its resolve and the large-sprite quads (found by role;
    /// not in the pipeline description).
    pub passes: Vec<CompiledPass>,
    /// The effect's other systems, in file order (empty in the one-system
    /// form); each has no `others` of its own.
    pub others: Vec<Compiled>,
}

impl Compiled {
    /// The same effect with another random seed (the seed is a uniform, so
    /// no shader changes), in every system.
    pub fn with_seed(mut self, seed: u32) -> Compiled {
        self.ir.seed = seed;
        self.desc.seed = seed;
        self.others = std::mem::take(&mut self.others)
            .into_iter()
            .map(|o| o.with_seed(seed))
            .collect();
        self
    }

    /// Every system: this one, then [`Compiled::others`].
    pub fn systems(&self) -> impl Iterator<Item = &Compiled> {
        std::iter::once(self).chain(&self.others)
    }

    /// The pass called `name` ([`PassDesc::name`]), if there is one.
    pub fn pass(&self, name: &str) -> Option<&CompiledPass> {
        self.passes.iter().find(|p| p.desc.name == name)
    }
}

/// Which particle buffer a pass's `src` and `dst` are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateIo {
    /// The buffer bound as `src` (read).
    pub src: Resource,
    /// The buffer bound as `dst` (written).
    pub dst: Resource,
}

impl StateIo {
    /// Reads the current buffer, writes the next one.
    pub const FORWARD: StateIo = StateIo {
        src: Resource::StateCurrent,
        dst: Resource::StateNext,
    };
    /// The split layout's position pass: reads next, writes current.
    pub const BACK: StateIo = StateIo {
        src: Resource::StateNext,
        dst: Resource::StateCurrent,
    };
    /// Births write into the buffer the update reads.
    pub const BIRTH: StateIo = StateIo {
        src: Resource::StateCurrent,
        dst: Resource::StateCurrent,
    };

    /// The buffer a registry role is bound to in this pass.
    pub fn apply(self, r: Resource) -> Resource {
        match r {
            Resource::StateCurrent => self.src,
            Resource::StateNext => self.dst,
            other => other,
        }
    }
}

/// A pass before validation: its module and what the description needs.
struct Planned {
    module: Module,
    role: PassRole,
    kind: PlannedKind,
    io: StateIo,
}

enum PlannedKind {
    Compute(Dispatch),
    Render(RenderState),
}

/// Generates and validates every pass of an effect.
pub fn generate(fx: &ir::Effect) -> Result<Compiled, Vec<Diagnostic>> {
    let particle = layout::particle_layout(fx);
    let per_slot = match fx.allocator {
        Allocator::CpuHeap => Dispatch::LiveRange,
        Allocator::GpuFreeList => Dispatch::Indirect,
    };
    let compute = |module, role, dispatch, io| Planned {
        module,
        role,
        kind: PlannedKind::Compute(dispatch),
        io,
    };
    let mut plan = vec![compute(
        wgsl::birth_module(fx, &particle),
        PassRole::Birth,
        Dispatch::Births,
        StateIo::BIRTH,
    )];
    if fx.is_stateless() {
        plan.push(compute(
            wgsl::evaluate_module(fx, &particle),
            PassRole::Evaluate,
            Dispatch::LiveRange,
            StateIo::FORWARD,
        ));
    } else {
        if fx.allocator == Allocator::GpuFreeList {
            plan.push(compute(
                wgsl::prepare_module(fx, &particle),
                PassRole::Prepare,
                Dispatch::Single,
                StateIo::FORWARD,
            ));
        }
        match fx.layout {
            PassLayout::Fused => plan.push(compute(
                wgsl::update_module(fx, &particle, Phase::Fused),
                PassRole::Update,
                per_slot,
                StateIo::FORWARD,
            )),
            PassLayout::Split => {
                plan.push(compute(
                    wgsl::update_module(fx, &particle, Phase::Velocity),
                    PassRole::Velocity,
                    per_slot,
                    StateIo::FORWARD,
                ));
                plan.push(compute(
                    wgsl::update_module(fx, &particle, Phase::Position),
                    PassRole::Position,
                    per_slot,
                    StateIo::BACK,
                ));
            }
        }
    }
    if !fx.event_births.is_empty() {
        // Events become births after the simulation, into the buffer it
        // wrote (the split layout's position pass writes back to current).
        let io = match fx.layout {
            PassLayout::Fused => StateIo::FORWARD,
            PassLayout::Split => StateIo::BIRTH,
        };
        plan.push(compute(
            wgsl::event_prepare_module(fx, &particle),
            PassRole::EventPrepare,
            Dispatch::Single,
            io,
        ));
        for (i, b) in fx.event_births.iter().enumerate() {
            plan.push(compute(
                wgsl::event_birth_module(fx, &particle, i),
                PassRole::EventBirth,
                Dispatch::Events(b.edge),
                io,
            ));
        }
    }
    if fx.sort != ir::Sort::None {
        // The sort ends the step: keys of the state it wrote, then passes
        // of the network (run by the runtime's sort with dynamic offsets).
        plan.push(compute(
            sort::key_module(fx, &particle),
            PassRole::SortStage,
            Dispatch::SortPositions,
            StateIo::FORWARD,
        ));
        for (entry, dispatch) in [
            (sort::GLOBAL, Dispatch::SortPairs),
            (sort::LOCAL, Dispatch::SortBlocks),
        ] {
            plan.push(compute(
                sort::entry_module(entry),
                PassRole::SortStage,
                dispatch,
                StateIo::FORWARD,
            ));
        }
    }
    if let (Some(module), Some(r)) = (wgsl::render_module(fx, &particle), &fx.render) {
        plan.push(Planned {
            module,
            role: PassRole::Render,
            kind: PlannedKind::Render(RenderState {
                vertex_entry: wgsl::SPRITE_VS.into(),
                fragment_entry: wgsl::SPRITE_FS.into(),
                blend: r.blend,
                // Sprites are tested against the scene's depth; only opaque
                // ones write it (blended ones are translucent).
                depth_test: true,
                depth_write: r.blend == crate::ir::Blend::Opaque,
                topology: Topology::TriangleList,
                // A trail: two triangles per segment between its points.
                vertices_per_instance: r.trail.map_or(6, |t| 6 * t.length),
                premultiplied: true,
            }),
            io: StateIo::FORWARD,
        });
    }
    // Additive effects: the compute splat for small sprites, its resolve,
    // and the quads for the rest (the renderer picks this or `Render`).
    if let (Some(splat), Some(resolve), Some(large), Some(r)) = (
        wgsl::splat_module(fx, &particle),
        wgsl::splat_resolve_module(fx, &particle),
        wgsl::render_large_module(fx, &particle),
        &fx.render,
    ) {
        plan.push(compute(
            splat,
            PassRole::Splat,
            Dispatch::DrawRange,
            StateIo::FORWARD,
        ));
        plan.push(Planned {
            module: resolve,
            role: PassRole::SplatResolve,
            kind: PlannedKind::Render(RenderState {
                vertex_entry: wgsl::RESOLVE_VS.into(),
                fragment_entry: wgsl::RESOLVE_FS.into(),
                blend: r.blend,
                depth_test: false,
                depth_write: false,
                topology: Topology::TriangleList,
                vertices_per_instance: 3,
                premultiplied: true,
            }),
            io: StateIo::FORWARD,
        });
        plan.push(Planned {
            module: large,
            role: PassRole::RenderLarge,
            kind: PlannedKind::Render(RenderState {
                vertex_entry: wgsl::SPRITE_VS.into(),
                fragment_entry: wgsl::SPRITE_FS.into(),
                blend: r.blend,
                depth_test: true,
                depth_write: false,
                topology: Topology::TriangleList,
                vertices_per_instance: 6,
                premultiplied: true,
            }),
            io: StateIo::FORWARD,
        });
    }

    // Ordered alpha: the tile compositor's passes and its resolve (the
    // renderer picks these or `Render`; `Render` is its fallback).
    let tiles = [
        (
            wgsl::tiles_bin_module(fx, &particle),
            PassRole::TileBin,
            Dispatch::Tiles,
        ),
        (
            wgsl::tiles_scan_module(fx, &particle),
            PassRole::TileScan,
            Dispatch::Tiles,
        ),
        (
            wgsl::tiles_offsets_module(fx, &particle),
            PassRole::TileOffsets,
            Dispatch::Tiles,
        ),
        (
            wgsl::tiles_emit_module(fx, &particle),
            PassRole::TileEmit,
            Dispatch::Tiles,
        ),
        (
            wgsl::tiles_composite_module(fx, &particle),
            PassRole::TileComposite,
            Dispatch::Tiles,
        ),
    ];
    for (module, role, dispatch) in tiles {
        if let Some(module) = module {
            plan.push(compute(module, role, dispatch, StateIo::FORWARD));
        }
    }
    if let (Some(resolve), Some(r)) = (wgsl::tiles_resolve_module(fx, &particle), &fx.render) {
        plan.push(Planned {
            module: resolve,
            role: PassRole::TileResolve,
            kind: PlannedKind::Render(RenderState {
                vertex_entry: wgsl::TILE_RESOLVE_VS.into(),
                fragment_entry: wgsl::TILE_RESOLVE_FS.into(),
                blend: r.blend,
                depth_test: false,
                depth_write: false,
                topology: Topology::TriangleList,
                vertices_per_instance: 3,
                premultiplied: true,
            }),
            io: StateIo::FORWARD,
        });
    }

    // Validate all modules, collecting every failure.
    let mut errors = Vec::new();
    let mut passes = Vec::new();
    for p in plan {
        match describe(fx, p) {
            Ok(c) => passes.push(c),
            Err(d) => errors.push(d),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    // Uniform layouts, as naga computed them for the birth pass.
    let missing = |what: &str| {
        vec![Diagnostic::error(
            Default::default(),
            format!("internal error: no `{what}` struct in the birth pass"),
        )]
    };
    let birth = &passes
        .iter()
        .find(|p: &&CompiledPass| p.desc.role == PassRole::Birth)
        .ok_or_else(|| missing("birth pass"))?
        .validated;
    let globals = validate::struct_layout(birth, "Globals").ok_or_else(|| missing("Globals"))?;
    let emitter = validate::struct_layout(birth, "Emitter").ok_or_else(|| missing("Emitter"))?;
    let collider = validate::struct_layout(birth, "Collider");
    let params_layout = validate::struct_layout(birth, "Params");
    let params = fx
        .params
        .iter()
        .map(|(_, p)| ParamDesc {
            name: p.name.clone(),
            ty: p.ty,
            offset: params_layout
                .as_ref()
                .and_then(|l| l.offset(&format!("p_{}", p.name)))
                .unwrap_or(0),
            default: p.default[..p.ty.width()].to_vec(),
            color: p.color,
            ranges: p.ranges.clone(),
        })
        .collect();

    let emitters = fx
        .emitters
        .iter()
        .map(|e| EmitterDesc {
            name: e.name.clone(),
            rate: match &e.rate {
                None => RateDesc::None,
                Some(Rate::Const(r)) => RateDesc::Const(*r),
                Some(Rate::Param(p)) => RateDesc::Param(fx.params[*p].name.clone()),
            },
            bursts: e
                .bursts
                .iter()
                .map(|b| BurstDesc {
                    at: b.at,
                    count: b.count,
                    every: b.every,
                    times: b.times,
                })
                .collect(),
        })
        .collect();

    let with_role = |role: PassRole| {
        passes
            .iter()
            .find(|p| p.desc.role == role)
            .map(|p| p.desc.clone())
    };
    let desc = PipelineDesc {
        effect: fx.name.clone(),
        capacity: fx.capacity,
        seed: fx.seed,
        time_step: fx.time_step,
        allocator: match fx.allocator {
            Allocator::CpuHeap => AllocatorDesc::CpuHeap,
            Allocator::GpuFreeList => AllocatorDesc::GpuFreeList,
        },
        integrator: fx.integrator,
        stateful_because: match &fx.statefulness {
            Statefulness::Stateless(_) => None,
            Statefulness::Stateful { reason } => Some(reason.clone()),
        },
        particle,
        globals,
        emitter,
        collider,
        params_size: params_layout.as_ref().map_or(0, |l| l.size),
        params,
        emitters,
        movable_colliders: fx.movable_colliders.clone(),
        deaths: DeathsDesc {
            cpu_lifetimes: fx.cpu_lifetimes,
            gpu_decided: fx.gpu_deaths,
        },
        passes: passes
            .iter()
            .filter(|p| p.desc.role.is_step())
            .map(|p| p.desc.clone())
            .collect(),
        evaluate: with_role(PassRole::Evaluate),
        sort: match fx.sort {
            ir::Sort::None => SortDesc::None,
            ir::Sort::OddEvenMerge { passes_per_frame } => {
                SortDesc::OddEvenMerge { passes_per_frame }
            }
            ir::Sort::Full => SortDesc::Full,
        },
        render: with_role(PassRole::Render),
        trail: fx
            .render
            .as_ref()
            .and_then(|r| r.trail)
            .map(|t| desc::TrailDesc {
                length: t.length,
                every: t.every,
            }),
        events_bytes: wgsl::events_bytes(fx),
    };
    Ok(Compiled {
        others: Vec::new(),
        ir: fx.clone(),
        desc,
        passes,
    })
}

/// Validates one pass and describes it from naga's module.
fn describe(fx: &ir::Effect, p: Planned) -> Result<CompiledPass, Diagnostic> {
    let v = validate::validate(&p.module)?;
    let (kind, entries) = match p.kind {
        PlannedKind::Compute(dispatch) => {
            let entry = p.module.entry_point.clone();
            let kind = PassKind::Compute {
                workgroup_size: validate::workgroup_size(&v, &entry),
                entry_point: entry.clone(),
                dispatch,
            };
            (kind, vec![(entry, Stage::Compute)])
        }
        PlannedKind::Render(r) => {
            let entries = vec![
                (r.vertex_entry.clone(), Stage::Vertex),
                (r.fragment_entry.clone(), Stage::Fragment),
            ];
            (PassKind::Render(r), entries)
        }
    };
    let bindings = validate::bindings(&p.module, &v, &entries, p.io)?;
    Ok(CompiledPass {
        desc: PassDesc {
            name: p.module.pass.clone(),
            role: p.role,
            file: format!("{}.{}.wgsl", file_stem(&fx.name), p.module.pass),
            kind,
            bindings,
        },
        wgsl: p.module.source,
        validated: v,
    })
}

/// The stem of the files `snowdrift build` writes for one system:
/// `EFFECT` (`EFFECT.SYSTEM` in an effect with `systems`), each part
/// [`file_stem`]-safe. A pass's WGSL is `STEM.PASS.wgsl`
/// ([`wgsl_files`]).
pub fn output_stem(compiled: &Compiled) -> String {
    match &compiled.ir.system {
        Some(s) => format!("{}.{}", file_stem(&compiled.ir.name), file_stem(s)),
        None => file_stem(&compiled.desc.effect),
    }
}

/// Every system's passes as `snowdrift build` writes their WGSL: the file
/// name and the text naga validated, byte for byte, in build's order
/// (systems in file order, passes in schedule order). The browser
/// playground's WGSL tab shows these.
pub fn wgsl_files(compiled: &Compiled) -> Vec<(String, &str)> {
    compiled
        .systems()
        .flat_map(|c| {
            let stem = output_stem(c);
            c.passes
                .iter()
                .map(move |p| (format!("{stem}.{}.wgsl", p.desc.name), p.wgsl.as_str()))
        })
        .collect()
}

/// A file-name-safe form of an effect name.
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "effect".into() } else { s }
}
