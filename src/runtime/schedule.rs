//! A step as data: the list of commands one executor runs.
//!
//! [`plan_step`] turns the pass description, this step's decisions
//! ([`StepInput`], made by [`super::step`]) and the state that lasts across
//! frames ([`FrameState`]) into [`Command`]s over named resources; the
//! executor in [`super::executor`] runs them with one `match`. Every command
//! carries what it needs (the bytes of an upload, the slots of the births),
//! so the executor reads nothing on the side. The plan needs no GPU, so it
//! can be printed (`snowdrift run --print-schedule`) and snapshot-tested.
//! Which passes appear, and in what order, comes from the compiler's pass
//! roles; the plan only follows the description.

use std::fmt;

use crate::codegen::desc::{
    AllocatorDesc, Dispatch, PassKind, PassRole, PipelineDesc, Resource, SortDesc,
};
use crate::sort::{Cursor, Frame as SortFrame, Mode};

/// One of the two particle buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    /// The first (`state A`), read by the first step.
    A,
    /// The second (`state B`).
    B,
}

impl State {
    /// Its index in the simulation's pair of state buffers: 0 for A, 1 for B.
    pub fn index(self) -> usize {
        match self {
            State::A => 0,
            State::B => 1,
        }
    }

    /// The other buffer.
    pub fn other(self) -> State {
        match self {
            State::A => State::B,
            State::B => State::A,
        }
    }
}

/// How many invocations a dispatch runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Size {
    /// One invocation each.
    Invocations(u32),
    /// Workgroup counts the `prepare` pass wrote.
    Indirect,
    /// Workgroup counts the event passes wrote into entry `n` of
    /// `EventArgs` (a sub-emitter's births, histograms or picks).
    EventArgs(u32),
}

/// State that lasts from one frame to the next, owned by the simulation
/// and changed only by the commands that carry the change (`Swap`,
/// `SortCursor`) or by the caller's inputs (the camera's eye).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameState {
    /// The particle buffer the next step reads.
    pub current: State,
    /// The sort network's position (its size and next pass), so an
    /// amortised sort (`OddEvenMerge`) continues where the last frame
    /// stopped.
    pub sort_cursor: Cursor,
    /// The camera's eye the key pass measures distances from.
    pub eye: [f32; 3],
    /// Elements per fused sort dispatch on this device, or
    /// [`crate::sort::UNFUSED`] (every pass global; CPU adapters).
    pub sort_local: u32,
}

impl Default for FrameState {
    fn default() -> Self {
        FrameState {
            current: State::A,
            sort_cursor: Cursor::new(),
            eye: [0.0; 3],
            sort_local: crate::sort::UNFUSED,
        }
    }
}

impl FrameState {
    /// The changes a plan's commands carry (what the executor does to it).
    pub fn apply(&mut self, plan: &[Command]) {
        for c in plan {
            match c {
                Command::Swap { current } => self.current = *current,
                Command::SortCursor { cursor } => self.sort_cursor = *cursor,
                _ => {}
            }
        }
    }
}

/// The sort's mode for a description, `None` when the effect is unsorted.
pub fn sort_mode(desc: &PipelineDesc) -> Option<Mode> {
    match desc.sort {
        SortDesc::None => None,
        SortDesc::Full => Some(Mode::Full),
        SortDesc::OddEvenMerge { passes_per_frame } => Some(Mode::Amortised { passes_per_frame }),
    }
}

/// One thing a step does, with the data it needs; the executor runs each
/// with one `match` arm, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// This step's uniforms, as bytes laid out by naga. The numbers beside
    /// the bytes are for printing the plan; the executor writes `bytes`.
    WriteGlobals {
        /// The step's number.
        step: u32,
        /// Simulated seconds at the start of the step.
        time: f32,
        /// The step's length in seconds.
        dt: f32,
        /// Slots the per-particle passes cover.
        range: u32,
        /// Births this step.
        spawn_total: u32,
        /// The globals uniform's bytes.
        bytes: Vec<u8>,
    },
    /// Parameters changed since the last step.
    WriteParams {
        /// The params uniform's bytes.
        bytes: Vec<u8>,
    },
    /// The CPU heap's slots for this step's births.
    UploadSpawnSlots {
        /// One slot per birth, in birth order.
        slots: Vec<u32>,
    },
    /// Zeroes the per-step counters.
    ClearCounters,
    /// One compute pass of the description.
    Dispatch {
        /// Index into the description's step passes.
        pass: usize,
        /// The pass's role.
        role: PassRole,
        /// The pass's name.
        name: String,
        /// How many invocations.
        size: Size,
        /// Which buffer is current for the pass's bindings.
        bind: State,
        /// Which particle buffer the pass reads (`src`), if any.
        reads: Option<State>,
        /// Which particle buffer the pass writes (`dst`), if any.
        writes: Option<State>,
    },
    /// Counters (and the dead list or free-list head) into a readback slot.
    CopyToReadback {
        /// The readback ring's buffer.
        ring: usize,
    },
    /// Submits what the step recorded.
    Submit,
    /// Ask for the readback; it is collected `READBACK_DELAY` steps later.
    MapReadback {
        /// The readback ring's buffer.
        ring: usize,
    },
    /// The key pass's uniform: the camera's eye and the network's size.
    WriteSortView {
        /// The eye the keys measure distances from.
        eye: [f32; 3],
        /// The network's size this frame.
        size: u32,
        /// The `SortView` uniform's bytes.
        bytes: Vec<u8>,
    },
    /// Positions of the sort order reset to the identity (the network's
    /// size changed).
    SortReset {
        /// The positions reset.
        positions: std::ops::Range<u32>,
    },
    /// The sort order compacted after the network shrank: positions
    /// `0..size` keep, in order, the slots below `size` of `0..from`.
    SortCompact {
        /// The old size.
        from: u32,
        /// The new size.
        size: u32,
    },
    /// This frame's part of the sort network.
    SortPasses {
        /// The frame's size, passes and dispatches ([`crate::sort`]'s plan).
        frame: SortFrame,
        /// The network's passes at this size.
        total: u32,
    },
    /// Where the next frame's sort continues.
    SortCursor {
        /// The cursor after this frame's passes.
        cursor: Cursor,
    },
    /// The buffer written this step is read next step.
    Swap {
        /// The buffer the next step reads.
        current: State,
    },
}

/// How many steps a readback may take before the CPU needs it: the
/// runtime keeps at most this many steps in flight.
pub const READBACK_DELAY: u32 = 2;
/// Readback slots: in flight plus the one being filled.
pub const READBACK_RING: usize = READBACK_DELAY as usize + 1;

/// This step's numbers and data, decided by the CPU before planning.
#[derive(Clone, Debug, PartialEq)]
pub struct StepInput {
    /// The step's number.
    pub step: u32,
    /// Simulated seconds at the start of the step.
    pub time: f32,
    /// The step's length in seconds.
    pub dt: f32,
    /// Slots the per-particle passes cover (CPU heap; capacity otherwise).
    pub range: u32,
    /// Births this step.
    pub spawn_total: u32,
    /// The globals uniform's bytes.
    pub globals: Vec<u8>,
    /// The params uniform's bytes, when they changed.
    pub params: Option<Vec<u8>>,
    /// Slots for this step's births (CPU heap; empty otherwise).
    pub spawn_slots: Vec<u32>,
}

/// The commands of one simulation step (pure: no GPU).
pub fn plan_step(desc: &PipelineDesc, input: &StepInput, frame: &FrameState) -> Vec<Command> {
    let mut out = vec![Command::WriteGlobals {
        step: input.step,
        time: input.time,
        dt: input.dt,
        range: input.range,
        spawn_total: input.spawn_total,
        bytes: input.globals.clone(),
    }];
    if let Some(bytes) = &input.params
        && desc.params_size > 0
    {
        out.push(Command::WriteParams {
            bytes: bytes.clone(),
        });
    }
    let heap = desc.allocator == AllocatorDesc::CpuHeap;
    if heap && !input.spawn_slots.is_empty() {
        out.push(Command::UploadSpawnSlots {
            slots: input.spawn_slots.clone(),
        });
    }
    out.push(Command::ClearCounters);
    let current = frame.current;
    let state = |r: Resource| match r {
        Resource::StateCurrent => Some(current),
        Resource::StateNext => Some(current.other()),
        _ => None,
    };
    let mut swap = false;
    let mut key_pass = None;
    for (i, p) in desc.passes.iter().enumerate() {
        let PassKind::Compute { dispatch, .. } = p.kind else {
            continue;
        };
        let size = match dispatch {
            // The sort runs after the step's passes (below).
            Dispatch::SortPositions => {
                key_pass = Some((i, p.name.clone()));
                continue;
            }
            Dispatch::SortPairs | Dispatch::SortBlocks => continue,
            Dispatch::Births if input.spawn_total == 0 => continue,
            Dispatch::Births => Size::Invocations(input.spawn_total),
            Dispatch::LiveRange if input.range == 0 => continue,
            Dispatch::LiveRange => Size::Invocations(input.range),
            Dispatch::Indirect => Size::Indirect,
            Dispatch::EventArgs(n) => Size::EventArgs(n),
            Dispatch::Single => Size::Invocations(1),
            Dispatch::Fixed(n) => Size::Invocations(n),
            // A renderer's pass, never part of a step.
            Dispatch::DrawRange
            | Dispatch::DrawPositions
            | Dispatch::TileRuns
            | Dispatch::PerTile
            | Dispatch::TileGrid => {
                continue;
            }
        };
        let bound = |name: &str| {
            p.bindings
                .iter()
                .find(|b| b.name == name)
                .and_then(|b| state(b.resource))
        };
        let (reads, writes) = (bound("src"), bound("dst"));
        match p.role {
            // Births write the buffer the update reads; they end nothing.
            PassRole::Birth => {}
            // The simulation pass that writes "next" last decides where
            // the step ends.
            PassRole::Update | PassRole::Velocity | PassRole::Position => {
                swap = writes == Some(current.other());
            }
            _ => {}
        }
        out.push(Command::Dispatch {
            pass: i,
            role: p.role,
            name: p.name.clone(),
            size,
            bind: current,
            reads,
            writes,
        });
    }
    if let (Some(mode), Some((index, name))) = (sort_mode(desc), key_pass) {
        // The sort ends the step: keys of the state the step wrote, then
        // the next passes of the network, continuing where it stopped.
        let after = if swap { current.other() } else { current };
        let mut cursor = frame.sort_cursor;
        let f = cursor.frame(input.range, mode, frame.sort_local);
        out.push(Command::WriteSortView {
            eye: frame.eye,
            size: f.size,
            bytes: sort_view_bytes(frame.eye, f.size),
        });
        let reset = f.resize.reset(f.size);
        if !reset.is_empty() {
            out.push(Command::SortReset { positions: reset });
        }
        if let Some(from) = f.resize.compacted_from() {
            out.push(Command::SortCompact { from, size: f.size });
        }
        out.push(Command::Dispatch {
            pass: index,
            role: PassRole::SortStage,
            name,
            size: Size::Invocations(f.size),
            bind: after,
            reads: Some(after),
            writes: None,
        });
        if !f.dispatches.is_empty() {
            out.push(Command::SortPasses {
                total: crate::sort::pass_count(f.size),
                frame: f,
            });
        }
        out.push(Command::SortCursor { cursor });
    }
    let ring = (input.step as usize) % READBACK_RING;
    out.push(Command::CopyToReadback { ring });
    out.push(Command::Submit);
    out.push(Command::MapReadback { ring });
    if swap {
        out.push(Command::Swap {
            current: current.other(),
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
                bytes,
            } => write!(
                f,
                "write globals        step={step} time={time:.4} dt={dt:.5} range={range} births={spawn_total} ({} bytes)",
                bytes.len()
            ),
            Command::WriteParams { bytes } => {
                write!(f, "write params         ({} bytes)", bytes.len())
            }
            Command::UploadSpawnSlots { slots } => {
                write!(f, "upload spawn_slots   {} slots", slots.len())?;
                if let (Some(lo), Some(hi)) = (slots.iter().min(), slots.iter().max()) {
                    write!(f, " ({lo}..={hi})")?;
                }
                Ok(())
            }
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
                    Size::EventArgs(n) => format!("indirect (event dispatch {n})"),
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
            Command::WriteSortView { eye, size, bytes } => write!(
                f,
                "write sort_view      eye=({:.2}, {:.2}, {:.2}) size={size} ({} bytes)",
                eye[0],
                eye[1],
                eye[2],
                bytes.len()
            ),
            Command::SortReset { positions } => write!(
                f,
                "sort order identity  positions {}..{}",
                positions.start, positions.end
            ),
            Command::SortCompact { from, size } => write!(
                f,
                "sort order compact   slots below {size} of positions 0..{from}, in order"
            ),
            Command::SortPasses { frame, total } => {
                let local = frame
                    .dispatches
                    .iter()
                    .filter(|d| matches!(d, crate::sort::Dispatch::Local { .. }))
                    .count();
                write!(
                    f,
                    "sort passes          {}..{} of {total} (n={}): {} dispatches ({} global, {} fused)",
                    frame.passes.start,
                    frame.passes.end,
                    frame.size,
                    frame.dispatches.len(),
                    frame.dispatches.len() - local,
                    local
                )?;
                if frame.ends_cycle {
                    write!(f, ", ends the cycle")?;
                }
                Ok(())
            }
            Command::SortCursor { cursor } => write!(
                f,
                "sort cursor          next frame starts at pass {} (n={})",
                cursor.next(),
                cursor.size()
            ),
            Command::Swap { current } => write!(f, "swap: next step reads {current}"),
        }
    }
}

/// The key pass's `SortView` uniform: `eye` (vec4), then the size.
pub fn sort_view_bytes(eye: [f32; 3], size: u32) -> Vec<u8> {
    let view = crate::structs::SortView {
        eye: [eye[0], eye[1], eye[2], 0.0],
        size,
        pad0: 0,
        pad1: 0,
        pad2: 0,
    };
    bytemuck::bytes_of(&view).to_vec()
}

/// A printable plan: one line per command.
pub fn render(plan: &[Command]) -> String {
    plan.iter().map(|c| format!("  {c}\n")).collect()
}
