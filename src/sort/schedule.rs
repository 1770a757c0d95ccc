//! The sort's place in its network, kept across frames.
//!
//! The network sorts the occupied range padded to the next power of two
//! of the range (not of the capacity): `size = padded(range)`. The order
//! buffer is a permutation of `0..size`, and the key pass writes a key for
//! every position: [`super::DEAD`] for a slot that is `>= range` or holds
//! no particle. So while the padded size stays the same the range can move
//! freely inside it and the cursor and the order are kept: slots that left
//! the range become dead keys that drift to the end, slots that entered it
//! get live keys and drift into place.
//!
//! When the size changes:
//!
//! - it grows at once when the range exceeds it; the order keeps its old
//!   permutation of `0..from` and positions `from..size` start as the
//!   identity (still a permutation of `0..size`: each new slot at its own
//!   position), and **the cursor carries on where it was**. A pass
//!   `(p, k)` acts within blocks of `2p` whatever the size, so the first
//!   `pass_count(from)` passes of the larger network are the smaller
//!   network's, run on each block of `from` at once: the old positions
//!   keep their progress through the cycle and reach the merges that mix
//!   them with the new ones sooner than a restart at pass 0 would let
//!   them (snow at 2^17 to 2^18: the cycle's remaining passes instead of
//!   all 171);
//! - it shrinks only when the range fits in a quarter of it (`padded(range)
//!   <= size / 4`), so a range moving back and forth across a power of two
//!   does not restart the cycle every frame; the order is compacted (the
//!   slots below the new size keep their order, those past it are dropped)
//!   and the cursor starts over at pass 0.
//!
//! Amortised mode runs the next `P` passes each frame, continuing where the
//! last frame stopped; a cycle ends with the network's last pass (that frame
//! may run fewer than `P`) and the next frame starts over at pass 0: 210
//! passes at `P = 4` are a cycle of 53 frames. Full mode runs the whole
//! network every frame and leaves the cursor at 0.

use std::ops::Range;

use super::fuse::{Dispatch, dispatches_for};
use super::network::pass_count;

/// How much of the network a frame runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// The whole network every frame (with fused dispatches).
    Full,
    /// `passes_per_frame` passes each frame, spread over a cycle of frames.
    Amortised {
        /// Passes per frame (0 counts as 1).
        passes_per_frame: u32,
    },
}

/// The network's size for an occupied range: its next power of two (1 for
/// an empty range, which has no passes).
pub fn padded(range: u32) -> u32 {
    range.max(1).next_power_of_two()
}

/// What a frame must do to the order buffer before its key pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resize {
    /// Same size: order and cursor kept.
    Kept,
    /// Grown from `from` (0 on the first frame): set positions
    /// `from..size` to the identity.
    Grew {
        /// The old size.
        from: u32,
    },
    /// Shrunk from `from`: positions `0..size` keep, in their order, the
    /// slots below `size` that positions `0..from` held (a compaction).
    Shrank {
        /// The old size.
        from: u32,
    },
}

impl Resize {
    /// The positions of the order buffer to reset to the identity (the
    /// new ones, on growth).
    pub fn reset(self, size: u32) -> Range<u32> {
        match self {
            Resize::Grew { from } => from.min(size)..size,
            Resize::Kept | Resize::Shrank { .. } => 0..0,
        }
    }

    /// On a shrink, the old size whose order is compacted into the new.
    pub fn compacted_from(self) -> Option<u32> {
        match self {
            Resize::Shrank { from } => Some(from),
            _ => None,
        }
    }
}

/// One frame's part of the sort.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frame {
    /// The network's size this frame (the key pass writes `0..size`).
    pub size: u32,
    /// What to reset in the order buffer before the key pass.
    pub resize: Resize,
    /// Pass indices run this frame.
    pub passes: Range<u32>,
    /// `passes` grouped into dispatches ([`dispatches_for`]).
    pub dispatches: Vec<Dispatch>,
    /// Whether this frame ran the network's last pass.
    pub ends_cycle: bool,
}

/// Where the sort is in its network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Cursor {
    size: u32,
    next: u32,
    cycles: u64,
}

impl Cursor {
    /// A cursor before the first frame (size 0).
    pub fn new() -> Cursor {
        Cursor::default()
    }

    /// The network's size (0 before the first frame).
    pub fn size(&self) -> u32 {
        self.size
    }

    /// The pass the next amortised frame starts with.
    pub fn next(&self) -> u32 {
        self.next
    }

    /// Cycles completed since the size last changed.
    pub fn cycles(&self) -> u64 {
        self.cycles
    }

    /// Adapts the size to this frame's occupied range (see the module):
    /// growing keeps the next pass, shrinking starts over at pass 0.
    pub fn resize(&mut self, range: u32) -> Resize {
        let want = padded(range);
        let from = self.size;
        let (change, next) = if want > from {
            (Resize::Grew { from }, self.next)
        } else if want * 4 <= from {
            (Resize::Shrank { from }, 0)
        } else {
            return Resize::Kept;
        };
        *self = Cursor {
            size: want,
            next,
            cycles: 0,
        };
        change
    }

    /// The next `p` passes (at least one), continuing where the last call
    /// stopped; after the network's last pass the next call starts over.
    pub fn next_passes(&mut self, p: u32) -> Range<u32> {
        let total = pass_count(self.size.max(1));
        if total == 0 {
            return 0..0;
        }
        let start = self.next.min(total);
        let end = (start + p.max(1)).min(total);
        if end == total {
            self.next = 0;
            self.cycles += 1;
        } else {
            self.next = end;
        }
        start..end
    }

    /// The whole network; the cursor is left at its start.
    pub fn full(&mut self) -> Range<u32> {
        let total = pass_count(self.size.max(1));
        self.next = 0;
        if total > 0 {
            self.cycles += 1;
        }
        0..total
    }

    /// This frame's plan for an occupied `range`, with `local` elements per
    /// workgroup for the fused dispatches ([`super::UNFUSED`]: none).
    pub fn frame(&mut self, range: u32, mode: Mode, local: u32) -> Frame {
        let resize = self.resize(range);
        let before = self.cycles;
        let passes = match mode {
            Mode::Full => self.full(),
            Mode::Amortised { passes_per_frame } => self.next_passes(passes_per_frame),
        };
        Frame {
            size: self.size,
            resize,
            dispatches: dispatches_for(self.size, local, passes.clone()),
            passes,
            ends_cycle: self.cycles > before,
        }
    }
}
