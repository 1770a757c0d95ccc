//! A step as data: the list of commands one executor runs.
//!
//! [`plan_step`] turns the pass description and this step's numbers into
//! [`Command`]s over named resources; the executor in
//! [`super::simulation`] runs them with one `match`. The plan needs no GPU,
//! so it can be printed (`snowdrift run --print-schedule`) and
//! snapshot-tested. Which passes appear, fused or split, comes from the
//! compiler; the plan only follows the description.

use std::fmt;

use crate::codegen::desc::{AllocatorDesc, Dispatch, PassKind, PassRole, PipelineDesc, Resource};

/// One of the two particle buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    A,
    B,
}

impl State {
    pub fn index(self) -> usize {
        match self {
            State::A => 0,
            State::B => 1,
        }
    }

    pub fn other(self) -> State {
        match self {
            State::A => State::B,
            State::B => State::A,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// One invocation each.
    Invocations(u32),
    /// Workgroup counts the `prepare` pass wrote.
    Indirect,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// This step's uniforms.
    WriteGlobals {
        step: u32,
        time: f32,
        dt: f32,
        range: u32,
        spawn_total: u32,
    },
    /// Parameters changed since the last step.
    WriteParams,
    /// The CPU heap's slots for this step's births.
    UploadSpawnSlots {
        count: u32,
    },
    ClearCounters,
    Dispatch {
        /// Index into the description's passes.
        pass: usize,
        name: String,
        size: Size,
        /// Which particle buffer the pass reads and writes.
        reads: Option<State>,
        writes: Option<State>,
    },
    /// Counters (and the dead list or free-list head) into a readback slot.
    CopyToReadback {
        ring: usize,
    },
    Submit,
    /// Ask for the readback; it is collected `READBACK_DELAY` steps later.
    MapReadback {
        ring: usize,
    },
    /// The buffer written this step is read next step.
    Swap {
        current: State,
    },
}

/// How many steps a readback may take before the CPU waits for it: the
/// runtime keeps at most this many steps in flight.
pub const READBACK_DELAY: u32 = 2;
/// Readback slots: in flight plus the one being filled.
pub const READBACK_RING: usize = READBACK_DELAY as usize + 1;

/// This step's numbers, decided by the CPU before planning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInput {
    pub step: u32,
    pub time: f32,
    pub dt: f32,
    /// Slots the per-particle passes cover (CPU heap; capacity otherwise).
    pub range: u32,
    /// Births this step.
    pub spawn_total: u32,
    pub current: State,
    pub params_dirty: bool,
}

/// The commands of one simulation step.
pub fn plan_step(desc: &PipelineDesc, input: &StepInput) -> Vec<Command> {
    let mut out = vec![Command::WriteGlobals {
        step: input.step,
        time: input.time,
        dt: input.dt,
        range: input.range,
        spawn_total: input.spawn_total,
    }];
    if input.params_dirty && desc.params_size > 0 {
        out.push(Command::WriteParams);
    }
    let heap = desc.allocator == AllocatorDesc::CpuHeap;
    if heap && input.spawn_total > 0 {
        out.push(Command::UploadSpawnSlots {
            count: input.spawn_total,
        });
    }
    out.push(Command::ClearCounters);
    let state = |r: Resource| match r {
        Resource::StateCurrent => Some(input.current),
        Resource::StateNext => Some(input.current.other()),
        _ => None,
    };
    let mut swap = false;
    for (i, p) in desc.passes.iter().enumerate() {
        let PassKind::Compute { dispatch, .. } = p.kind else {
            continue;
        };
        let size = match dispatch {
            Dispatch::Births if input.spawn_total == 0 => continue,
            Dispatch::Births => Size::Invocations(input.spawn_total),
            Dispatch::LiveRange if input.range == 0 => continue,
            Dispatch::LiveRange => Size::Invocations(input.range),
            Dispatch::Indirect => Size::Indirect,
            Dispatch::Single => Size::Invocations(1),
        };
        let reads = p
            .bindings
            .iter()
            .find(|b| b.name == "src")
            .and_then(|b| state(b.resource));
        let writes = p
            .bindings
            .iter()
            .find(|b| b.name == "dst")
            .and_then(|b| state(b.resource));
        if p.role != PassRole::Birth {
            // The pass that writes "next" last decides where the step ends.
            swap = writes == Some(input.current.other());
        }
        out.push(Command::Dispatch {
            pass: i,
            name: p.name.clone(),
            size,
            reads,
            writes,
        });
    }
    let ring = (input.step as usize) % READBACK_RING;
    out.push(Command::CopyToReadback { ring });
    out.push(Command::Submit);
    out.push(Command::MapReadback { ring });
    if swap {
        out.push(Command::Swap {
            current: input.current.other(),
        });
    }
    out
}

impl fmt::Display for State {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            State::A => "state A",
            State::B => "state B",
        })
    }
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Command::WriteGlobals {
                step,
                time,
                dt,
                range,
                spawn_total,
            } => write!(
                f,
                "write globals        step={step} time={time:.4} dt={dt:.5} range={range} births={spawn_total}"
            ),
            Command::WriteParams => write!(f, "write params"),
            Command::UploadSpawnSlots { count } => write!(f, "upload spawn_slots   {count} slots"),
            Command::ClearCounters => write!(f, "clear counters"),
            Command::Dispatch {
                name,
                size,
                reads,
                writes,
                ..
            } => {
                let size = match size {
                    Size::Invocations(n) => format!("{n} invocations"),
                    Size::Indirect => "indirect (prepare's counts)".to_string(),
                };
                write!(f, "dispatch {name:<12} {size}")?;
                if let Some(r) = reads {
                    write!(f, ", reads {r}")?;
                }
                if let Some(w) = writes {
                    write!(f, ", writes {w}")?;
                }
                Ok(())
            }
            Command::CopyToReadback { ring } => write!(f, "copy counters -> readback[{ring}]"),
            Command::Submit => write!(f, "submit"),
            Command::MapReadback { ring } => write!(
                f,
                "map readback[{ring}]   (read {READBACK_DELAY} steps later)"
            ),
            Command::Swap { current } => write!(f, "swap: next step reads {current}"),
        }
    }
}

/// A printable plan: one line per command.
pub fn render(plan: &[Command]) -> String {
    plan.iter().map(|c| format!("  {c}\n")).collect()
}
