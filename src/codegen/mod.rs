//! IR to validated WGSL, one module per pass, plus the pass description.
//!
//! Which passes an effect gets is decided here from the IR: stateless
//! effects get a birth pass and an evaluation pass and no simulation at all;
//! stateful ones get birth and either one fused update pass or the paper's
//! separate velocity and position passes; the GPU free list adds a one-thread
//! `prepare` pass for its indirect dispatch.
//!
//! Invariants: codegen never touches wgpu; every module is validated by naga
//! before it leaves this module, and all failing modules are reported at
//! once; bindings, workgroup sizes and uniform offsets in the description
//! come from naga's view of the module.

pub mod blocks;
pub mod desc;
pub mod layout;
pub mod sort;
pub mod targets;
pub mod validate;
pub mod wgsl;

use desc::{
    AllocatorDesc, BurstDesc, DeathsDesc, Dispatch, EmitterDesc, ParamDesc, PassDesc, PipelineDesc,
    RateDesc, RenderDesc, Resource, SortDesc,
};
use validate::Validated;
use wgsl::{Module, Phase};

use crate::diag::Diagnostic;
use crate::ir::{self, Allocator, PassLayout, Rate, Statefulness};

/// One pass: its description, the WGSL text and naga's module of it.
#[derive(Clone, Debug)]
pub struct CompiledPass {
    pub desc: PassDesc,
    pub wgsl: String,
    pub validated: Validated,
}

/// Everything the runtime needs: the description, the validated passes and
/// the IR (for the CPU side of births: rates and lifetimes).
#[derive(Clone, Debug)]
pub struct Compiled {
    pub ir: ir::Effect,
    pub desc: PipelineDesc,
    /// Passes in step order, then the evaluation pass if any, then the
    /// sprite shader if the effect renders.
    pub passes: Vec<CompiledPass>,
}

impl Compiled {
    /// The same effect with another random seed (the seed is a uniform, so
    /// no shader changes).
    pub fn with_seed(mut self, seed: u32) -> Compiled {
        self.ir.seed = seed;
        self.desc.seed = seed;
        self
    }

    pub fn pass(&self, name: &str) -> Option<&CompiledPass> {
        self.passes.iter().find(|p| p.desc.name == name)
    }
}

struct Planned {
    module: Module,
    dispatch: Dispatch,
    src: Resource,
    dst: Resource,
}

/// Generates and validates every pass of an effect.
pub fn generate(fx: &ir::Effect) -> Result<Compiled, Vec<Diagnostic>> {
    let particle = layout::particle_layout(fx);
    let per_slot = match fx.allocator {
        Allocator::CpuHeap => Dispatch::LiveRange,
        Allocator::GpuFreeList => Dispatch::Indirect,
    };
    let mut plan = vec![Planned {
        module: wgsl::birth_module(fx, &particle),
        dispatch: Dispatch::Births,
        src: Resource::StateCurrent,
        dst: Resource::StateCurrent,
    }];
    let mut evaluate = None;
    if fx.is_stateless() {
        evaluate = Some(Planned {
            module: wgsl::evaluate_module(fx, &particle),
            dispatch: Dispatch::LiveRange,
            src: Resource::StateCurrent,
            dst: Resource::StateNext,
        });
    } else {
        if fx.allocator == Allocator::GpuFreeList {
            plan.push(Planned {
                module: wgsl::prepare_module(fx, &particle),
                dispatch: Dispatch::Single,
                src: Resource::StateCurrent,
                dst: Resource::StateNext,
            });
        }
        match fx.layout {
            PassLayout::Fused => plan.push(Planned {
                module: wgsl::update_module(fx, &particle, Phase::Fused),
                dispatch: per_slot,
                src: Resource::StateCurrent,
                dst: Resource::StateNext,
            }),
            PassLayout::Split => {
                plan.push(Planned {
                    module: wgsl::update_module(fx, &particle, Phase::Velocity),
                    dispatch: per_slot,
                    src: Resource::StateCurrent,
                    dst: Resource::StateNext,
                });
                plan.push(Planned {
                    module: wgsl::update_module(fx, &particle, Phase::Position),
                    dispatch: per_slot,
                    src: Resource::StateNext,
                    dst: Resource::StateCurrent,
                });
            }
        }
    }
    let step_passes = plan.len();
    plan.extend(evaluate);
    let render = wgsl::render_module(fx, &particle);
    let has_render = render.is_some();
    plan.extend(render.map(|module| Planned {
        module,
        dispatch: Dispatch::Single,
        src: Resource::StateCurrent,
        dst: Resource::StateNext,
    }));

    // Validate all modules, collecting every failure.
    let mut errors = Vec::new();
    let mut passes = Vec::new();
    for p in plan {
        match validate::validate(&p.module) {
            Ok(v) => {
                let entry = p.module.entry_point.clone();
                passes.push(CompiledPass {
                    desc: PassDesc {
                        name: p.module.pass.clone(),
                        file: format!("{}.{}.wgsl", file_stem(&fx.name), p.module.pass),
                        workgroup_size: validate::workgroup_size(&v, &entry),
                        bindings: validate::bindings(&v, &entry, p.src, p.dst),
                        entry_point: entry,
                        dispatch: p.dispatch,
                    },
                    wgsl: p.module.source,
                    validated: v,
                });
            }
            Err(d) => errors.push(d),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }

    // Uniform layouts, as naga computed them for the birth pass.
    let birth = &passes[0].validated;
    let missing = |what: &str| {
        vec![Diagnostic::error(
            Default::default(),
            format!("internal error: no `{what}` struct in the birth pass"),
        )]
    };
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

    let evaluate = fx.is_stateless().then(|| passes[step_passes].desc.clone());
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
        passes: passes[..step_passes]
            .iter()
            .map(|p| p.desc.clone())
            .collect(),
        evaluate,
        sort: match fx.sort {
            ir::Sort::None => SortDesc::None,
            ir::Sort::OddEvenMerge { passes_per_frame } => {
                SortDesc::OddEvenMerge { passes_per_frame }
            }
            ir::Sort::Full => SortDesc::Full,
        },
        render: fx
            .render
            .as_ref()
            .filter(|_| has_render)
            .map(|r| RenderDesc {
                blend: r.blend,
                file: format!("{}.render.wgsl", file_stem(&fx.name)),
                bindings: passes
                    .last()
                    .map(|p| p.desc.bindings.clone())
                    .unwrap_or_default(),
            }),
    };
    Ok(Compiled {
        ir: fx.clone(),
        desc,
        passes,
    })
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
