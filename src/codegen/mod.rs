//! IR to validated WGSL, one module per pass, plus the pass description.
//!
//! [`generate`] turns a checked effect into a [`Compiled`] effect of
//! [`CompiledSystem`]s in three steps: the role table of `plan` says which
//! passes each system gets and writes their modules; every module is
//! validated by naga (all failures of all systems reported at once); and
//! each system is described from naga's view of its modules
//! ([`desc::PipelineDesc`]). Each pass has its role ([`PassRole`]) and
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
//! registry does not know, or a uniform member the description needs and
//! the module lacks, is an internal error.

pub mod bake;
pub mod blit;
pub mod blocks;
pub mod desc;
pub mod hand;
pub mod layout;
pub mod post;
pub mod registry;
pub mod solids;
pub mod sort;
pub mod targets;
pub mod validate;
pub mod wgsl;

mod plan;

use desc::{
    AllocatorDesc, BurstDesc, DeathsDesc, EmitterDesc, ParamDesc, PassDesc, PassKind, PassRole,
    PerMeterDesc, PipelineDesc, RateDesc, Resource, SortDesc, Stage,
};
use plan::{Planned, PlannedKind};
use validate::Validated;
use wgsl::SystemRef;

use crate::diag::Diagnostic;
use crate::ir::{self, Allocator, Rate, Statefulness};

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

/// A compiled effect: what its systems share, and the systems, each with
/// its validated passes and their description.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The effect's `name`.
    pub name: String,
    /// Which form the file is written in (it decides the names of the
    /// files `build` writes, [`output_stem`]).
    pub form: ir::Form,
    /// The random seed, written into every system's `globals.seed` each
    /// step (and used by the CPU to repeat the GPU's random lifetimes).
    pub seed: u32,
    /// Seconds per step unless the caller picks another.
    pub time_step: f32,
    /// The parameters, in file order, each with the ranges of every place
    /// that reads it (what `set_param` checks a value against); each
    /// system's description has their offsets in its uniform.
    pub params: Vec<ir::Param>,
    /// The systems, in file order.
    pub systems: Vec<CompiledSystem>,
    /// Where the systems' events go: the sub-emitters and their records
    /// in the one `Events` buffer they share.
    pub events: ir::EventLayout,
    /// The default camera, when the file gives one.
    pub view: Option<ir::View>,
    /// The picture's bloom, when the file asks for one.
    pub bloom: Option<ir::Bloom>,
    /// The light that shades mesh particles and the colliders.
    pub light: ir::Light,
}

/// One system of a compiled effect: its IR (for the CPU side of births:
/// rates and lifetimes), its description and its passes.
#[derive(Clone, Debug)]
pub struct CompiledSystem {
    /// The checked system the passes were generated from.
    pub ir: ir::System,
    /// The pass description the runtime consumes.
    pub desc: PipelineDesc,
    /// Passes in the order of the role table (`plan.rs`): the step's, then the evaluation
    /// pass if any, then the draw paths' (found by role; only the step's
    /// and evaluation are in the description's lists).
    pub passes: Vec<CompiledPass>,
}

impl Compiled {
    /// The same effect with another random seed (the seed is a uniform, so
    /// no shader changes).
    pub fn with_seed(mut self, seed: u32) -> Compiled {
        self.seed = seed;
        self
    }

    /// The system called `name`.
    pub fn system(&self, name: &str) -> Option<&CompiledSystem> {
        self.systems.iter().find(|s| s.name() == name)
    }

    /// Every system's IR, in file order.
    pub fn irs(&self) -> impl Iterator<Item = &ir::System> + Clone {
        self.systems.iter().map(|s| &s.ir)
    }

    /// Bytes of the `Events` buffer the systems share (0: no sub-emitter).
    pub fn events_bytes(&self) -> u64 {
        wgsl::events_bytes(&self.events)
    }

    /// Bytes of the `EventArgs` buffer beside it (the event passes'
    /// indirect dispatches).
    pub fn event_args_bytes(&self) -> u64 {
        wgsl::event_args_bytes()
    }

    /// The particles of every system together at most.
    pub fn capacity(&self) -> u64 {
        self.systems.iter().map(|s| s.desc.capacity as u64).sum()
    }
}

impl CompiledSystem {
    /// The system's name (in the one-system form, the effect's).
    pub fn name(&self) -> &str {
        &self.ir.name
    }

    /// The pass called `name` ([`PassDesc::name`]), if there is one.
    pub fn pass(&self, name: &str) -> Option<&CompiledPass> {
        self.passes.iter().find(|p| p.desc.name == name)
    }

    /// The first pass of `role`, if there is one (a draw path's passes
    /// included).
    pub fn pass_with_role(&self, role: PassRole) -> Option<&CompiledPass> {
        self.passes.iter().find(|p| p.desc.role == role)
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

/// Generates and validates every pass of every system of an effect.
pub fn generate(effect: ir::Effect) -> Result<Compiled, Vec<Diagnostic>> {
    let mut systems = Vec::new();
    let mut errors = Vec::new();
    for fx in &effect.systems {
        let s = SystemRef {
            effect: &effect.name,
            form: effect.form,
            fx,
            events: &effect.events,
        };
        match generate_system(s) {
            Ok(c) => systems.push(c),
            Err(d) => errors.extend(d),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Compiled {
        name: effect.name,
        form: effect.form,
        seed: effect.seed,
        time_step: effect.time_step,
        params: effect.params,
        systems,
        events: effect.events,
        view: effect.view,
        bloom: effect.bloom,
        light: effect.light,
    })
}

/// One system: its passes planned by role, validated, and described.
fn generate_system(s: SystemRef<'_>) -> Result<CompiledSystem, Vec<Diagnostic>> {
    let particle = layout::particle_layout(s.fx);
    let mut errors = Vec::new();
    let mut passes = Vec::new();
    for p in plan::plan(s, &particle) {
        match validate_pass(s, p) {
            Ok(c) => passes.push(c),
            Err(d) => errors.push(d),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let desc = describe_system(s, particle, &passes).map_err(|d| vec![d])?;
    Ok(CompiledSystem {
        ir: s.fx.clone(),
        desc,
        passes,
    })
}

/// The system's description from its validated passes: the uniform
/// layouts as naga computed them for the birth pass, and the CPU's side
/// of births and deaths from the IR.
fn describe_system(
    s: SystemRef<'_>,
    particle: desc::ParticleLayout,
    passes: &[CompiledPass],
) -> Result<PipelineDesc, Diagnostic> {
    let fx = s.fx;
    let internal = |what: String| {
        Diagnostic::error(
            Default::default(),
            format!("internal error: {what} (system `{}`)", fx.name),
        )
    };
    let birth = &passes
        .iter()
        .find(|p| p.desc.role == PassRole::Birth)
        .ok_or_else(|| internal("no birth pass".into()))?
        .validated;
    let layout_of = |name: &str| {
        validate::struct_layout(birth, name)
            .ok_or_else(|| internal(format!("no `{name}` struct in the birth pass")))
    };
    let globals = layout_of("Globals")?;
    let emitter = layout_of("Emitter")?;
    let collider = validate::struct_layout(birth, "Collider");
    let params_layout = validate::struct_layout(birth, "Params");
    let params = fx
        .params
        .iter()
        .map(|(_, p)| {
            let member = format!("p_{}", p.name);
            let offset = params_layout
                .as_ref()
                .and_then(|l| l.offset(&member))
                .ok_or_else(|| internal(format!("the `Params` struct has no `{member}`")))?;
            Ok(ParamDesc {
                name: p.name.clone(),
                ty: p.ty,
                offset,
                default: p.default[..p.ty.width()].to_vec(),
                color: p.color,
                ranges: p.ranges.clone(),
            })
        })
        .collect::<Result<_, Diagnostic>>()?;
    let rate_desc = |r: Option<&Rate>| match r {
        None => RateDesc::None,
        Some(Rate::Const(r)) => RateDesc::Const(*r),
        Some(Rate::Param(p)) => RateDesc::Param(fx.params[*p].name.clone()),
    };
    let emitters = fx
        .emitters
        .iter()
        .map(|e| EmitterDesc {
            name: e.name.clone(),
            rate: rate_desc(e.rate.as_ref()),
            per_meter: e.per_meter.as_ref().map(|r| PerMeterDesc {
                rate: rate_desc(Some(r)),
                anchor: e.shape.anchor(),
            }),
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
    Ok(PipelineDesc {
        system: fx.name.clone(),
        capacity: fx.capacity,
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
        grid: fx.neighbors.as_ref().map(|n| desc::GridDesc {
            cells: n.cells(),
            blocks: n.blocks(),
            sums: n.sums.len() as u32,
        }),
        draw: desc::DrawDesc {
            splat: with_role(PassRole::Splat).map(|_| desc::SplatDesc {
                channels: wgsl::splat_channels(fx),
                scale: wgsl::splat_scale_for(fx.capacity, wgsl::splat_sample_bound(fx)),
                max_radius_px: wgsl::SPLAT_MAX_RADIUS_PX,
                weighted: wgsl::splat_weighted(fx),
            }),
            tiles: with_role(PassRole::TileBin).map(|_| desc::TilesDesc {
                tile_px: wgsl::TILE_PX,
                direct_tile_px: wgsl::DIRECT_TILE_PX,
                max_radius_px: wgsl::SPLAT_MAX_RADIUS_PX,
                max_tiles_per_sprite: wgsl::tiles_max_per_sprite(wgsl::TILE_PX),
                direct_max_tiles_per_sprite: wgsl::tiles_max_per_sprite(wgsl::DIRECT_TILE_PX),
                record_bytes: wgsl::TILE_RECORD_VEC4S * 16,
            }),
        },
    })
}

/// Validates one pass and describes it from naga's module.
fn validate_pass(s: SystemRef<'_>, p: Planned) -> Result<CompiledPass, Diagnostic> {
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
            file: format!("{}.{}.wgsl", system_stem(s), p.module.pass),
            kind,
            bindings,
        },
        wgsl: p.module.source,
        validated: v,
    })
}

/// The stem of the files `snowdrift build` writes for one system: `EFFECT`
/// in the one-system form, `EFFECT.SYSTEM` in an effect with `systems`,
/// each part [`file_stem`]-safe. A pass's WGSL is `STEM.PASS.wgsl`
/// ([`wgsl_files`]).
pub fn output_stem(compiled: &Compiled, system: &CompiledSystem) -> String {
    stem(&compiled.name, compiled.form, system.name())
}

fn system_stem(s: SystemRef<'_>) -> String {
    stem(s.effect, s.form, &s.fx.name)
}

fn stem(effect: &str, form: ir::Form, system: &str) -> String {
    match form {
        ir::Form::OneSystem => file_stem(effect),
        ir::Form::Systems => format!("{}.{}", file_stem(effect), file_stem(system)),
    }
}

/// Every system's passes as `snowdrift build` writes their WGSL: the file
/// name and the text naga validated, byte for byte, in build's order
/// (systems in file order, passes in schedule order). The browser
/// playground's WGSL tab shows these.
pub fn wgsl_files(compiled: &Compiled) -> Vec<(String, &str)> {
    compiled
        .systems
        .iter()
        .flat_map(|c| {
            let stem = output_stem(compiled, c);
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
