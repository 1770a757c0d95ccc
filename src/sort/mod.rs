//! Back-to-front order for alpha blending: Batcher's odd-even merge sort
//! network, pure Rust (no wgpu), after Kolb, Latta and Rezk-Salama (2004).
//!
//! - [`keys`]: floats as order-preserving `u32` keys; dead slots sort last.
//! - [`network`]: the pass list for n = 2^k, which index compares with
//!   which, and a CPU version running the same passes.
//! - [`fuse`]: which passes share one workgroup-memory dispatch.
//! - [`schedule`]: the cursor that spreads the network across frames, and
//!   what happens when the occupied range grows or shrinks.
//!
//! The GPU side is [`crate::codegen::sort`] (the WGSL) and
//! [`crate::runtime::sort`] (buffers and dispatches); both follow the
//! pass list and the dispatch grouping defined here, so the CPU model is
//! the specification the GPU tests compare with.

pub mod fuse;
pub mod keys;
pub mod network;
pub mod schedule;

pub use fuse::{Dispatch, LOCAL, UNFUSED, dispatches, dispatches_for};
pub use keys::{DEAD, Direction, order_key, sort_key};
pub use network::{Pass, inversions, pass_at, pass_count, passes, sort_pairs, sortedness};
pub use schedule::{Cursor, Frame, Mode, Resize, padded};

/// One line for `snowdrift check`, e.g. `sort: odd-even merge, 210 passes,
/// 4 per frame, a full cycle every 53 frames`. `capacity` is the effect's
/// capacity: the network's size when every slot is occupied.
pub fn summary(capacity: u32, mode: Mode) -> String {
    let n = padded(capacity);
    let passes = pass_count(n);
    let plural = |c: u32, one: &str, many: &str| {
        if c == 1 {
            format!("{c} {one}")
        } else {
            format!("{c} {many}")
        }
    };
    match mode {
        Mode::Full => format!(
            "sort: odd-even merge, {}, all in one frame as {}",
            plural(passes, "pass", "passes"),
            plural(dispatches(n, LOCAL).len() as u32, "dispatch", "dispatches"),
        ),
        Mode::Amortised { passes_per_frame } => {
            let p = passes_per_frame.max(1);
            let frames = passes.div_ceil(p).max(1);
            format!(
                "sort: odd-even merge, {}, {p} per frame, a full cycle every {}",
                plural(passes, "pass", "passes"),
                plural(frames, "frame", "frames"),
            )
        }
    }
}
