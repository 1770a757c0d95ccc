//! The CPU's decisions for a step, apart from the GPU: which births, which
//! slots and lifetimes, which slots the step frees, and what a readback
//! reports. Pure Rust over the allocator; no wgpu here, so every decision
//! is a function of the inputs and the readbacks collected at a fixed
//! delay, never of GPU timing.

use super::alloc::CpuHeap;
use super::births::cpu_lifetime;
use crate::codegen::desc::PipelineDesc;
use crate::ir;
use crate::structs::{Counters, FreeListHeader, GpuStruct};

/// What happened in one step, known once its readback has arrived.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepStats {
    /// The step's number (0 first).
    pub step: u32,
    /// Particles born.
    pub spawned: u32,
    /// Births refused because every slot was taken. [`COUNT_PAST_RANGE`]
    /// when more were asked for than a `u64` counts (a rate past 1e21/s).
    pub dropped: u64,
    /// Particles that died during the step.
    pub died: u32,
    /// Live after the step.
    pub live: u32,
    /// Events the sub-emitters recorded (their births are in `spawned`,
    /// those without a free slot in `dropped`).
    pub events: u32,
    /// Events past a sub-emitter's capacity for one step, not recorded.
    pub events_dropped: u32,
    /// Particles whose neighbour loop the adapter ended early (the step
    /// that reads this back fails).
    pub neighbors_cut: u32,
}

/// This step's births, decided on the CPU.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Births {
    /// Slots for the births, in birth order (CPU heap; empty otherwise).
    pub spawn_slots: Vec<u32>,
    /// Per emitter: its first birth index and how many it has.
    pub starts: Vec<(u32, u32)>,
    /// Births the step runs, all emitters together.
    pub spawn_total: u32,
    /// Births refused on the CPU: the CPU heap was full, or (GPU free list)
    /// past the [`GPU_BIRTHS_OVER_CAPACITY`] the GPU is asked for beyond
    /// the capacity.
    pub dropped: u64,
    /// Slots asked of the CPU heap: the work of the births, at most one
    /// past the free slots per emitter however many births were due.
    pub heap_requests: u32,
}

/// A count that saturated: more than a `u64` holds.
pub const COUNT_PAST_RANGE: u64 = u64::MAX;

/// The time of a step and the effect's seed, for the CPU's lifetime
/// evaluation.
#[derive(Clone, Copy, Debug)]
pub struct StepTime {
    /// The effect's random seed.
    pub seed: u32,
    /// The step's number.
    pub step: u32,
    /// Simulated seconds at the start of the step.
    pub time: f32,
    /// The step's length in seconds.
    pub dt: f32,
}

/// With the GPU free list, the births a step asks the GPU for beyond
/// `capacity` (which it counts as dropped): exact counts up to a million
/// surplus births a step (60 million a second at 60 steps a second).
pub const GPU_BIRTHS_OVER_CAPACITY: u32 = 1 << 20;

/// Slots and lifetimes for `counts[e]` births per emitter. With the CPU
/// heap, slots are the lowest free ones and lifetimes the CPU can compute
/// schedule the slot's release; with the GPU free list the GPU picks slots.
pub fn decide_births(
    desc: &PipelineDesc,
    fx: &ir::System,
    heap: Option<&mut CpuHeap>,
    counts: &[u64],
    params: &[[f32; 4]],
    t: StepTime,
) -> Births {
    let mut b = Births {
        starts: Vec::with_capacity(counts.len()),
        ..Default::default()
    };
    match heap {
        Some(heap) => {
            for (e, &n) in counts.iter().enumerate() {
                let first = b.spawn_total;
                for i in 0..n {
                    b.heap_requests += 1;
                    let Some(slot) = heap.allocate(t.step) else {
                        // Full, and nothing frees a slot during births: the
                        // rest are dropped at once (a rate of 3e38/s asks
                        // for u64::MAX a step; counting them one by one
                        // would take ages).
                        b.dropped = b.dropped.saturating_add(n - i);
                        break;
                    };
                    if desc.deaths.cpu_lifetimes {
                        let life = cpu_lifetime(
                            fx,
                            e,
                            params,
                            t.seed,
                            t.step,
                            b.spawn_total,
                            t.time,
                            t.dt,
                        )
                        .unwrap_or(f32::MAX);
                        heap.schedule_death_at(slot, life, t.time);
                    }
                    b.spawn_slots.push(slot);
                    b.spawn_total += 1;
                }
                b.starts.push((first, b.spawn_total - first));
            }
        }
        None => {
            // At most `capacity` births can find a slot in one step; the
            // GPU counts the rest as dropped. It is asked for at most
            // GPU_BIRTHS_OVER_CAPACITY more than that (3e38/s would be
            // u32::MAX threads, minutes of dispatch); births past that are
            // dropped here, in `Births::dropped`.
            let most = desc.capacity.saturating_add(GPU_BIRTHS_OVER_CAPACITY);
            for &n in counts {
                let take = n.min((most - b.spawn_total) as u64) as u32;
                b.starts.push((b.spawn_total, take));
                b.spawn_total += take;
                b.dropped = b.dropped.saturating_add(n - take as u64);
            }
        }
    }
    // More births due than a u64 counts (the clock saturated): the drops
    // are past the counter's range too, whatever fitted.
    if counts.contains(&COUNT_PAST_RANGE) {
        b.dropped = COUNT_PAST_RANGE;
    }
    b
}

/// Slots the step's own passes free by age (CPU heap): this step's update
/// kills these, so they are free for the next step's births, which run
/// after it on the queue. Stateless effects die when evaluated at a time
/// past their lifetime, so they are freed by that age (`time - birth`, f32).
/// Returns how many died.
pub fn free_after_step(desc: &PipelineDesc, heap: &mut CpuHeap, time_after: f64, dt: f32) -> u32 {
    if desc.is_stateless() {
        heap.free_expired_at(time_after as f32)
    } else {
        heap.age_and_free(dt)
    }
}

/// Takes in a readback of step `step`: `words` are the counters (dead
/// count, spawned, dropped, died), then the dead list (CPU heap) or the
/// free list's head (count, high water). Updates `live` and the stats.
pub fn apply_readback(
    desc: &PipelineDesc,
    heap: Option<&mut CpuHeap>,
    dead_capacity: u32,
    step: u32,
    words: &[u32],
    stats: &mut StepStats,
    live: &mut u32,
) {
    // `Counters`, then the dead list (CPU heap) or the free list's header.
    let n = COUNTER_WORDS;
    let counters: Counters = read_struct(words);
    debug_assert_eq!(Counters::size() as usize, n * 4);
    stats.neighbors_cut = counters.neighbors_cut;
    let rest = words.get(n..).unwrap_or(&[]);
    match heap {
        Some(heap) => {
            let reported = counters.dead_count.min(dead_capacity) as usize;
            let listed = rest.get(..reported).unwrap_or(&[]);
            for &slot in listed {
                // A report about an older occupant of the slot is ignored.
                if heap.report_death(slot, step) {
                    stats.died += 1;
                }
            }
            *live = (*live + stats.spawned).saturating_sub(stats.died);
            stats.live = *live;
        }
        None => {
            stats.spawned = counters.spawned;
            // Those the GPU found no slot for, and those never asked for
            // (decided on the CPU, already in `stats` when the step
            // records them there).
            stats.dropped = (counters.dropped as u64).saturating_add(stats.dropped);
            stats.died = counters.died;
            stats.events = counters.events;
            stats.events_dropped = counters.events_dropped;
            let free = read_struct::<FreeListHeader>(rest).count;
            stats.live = desc.capacity - (free.max(0) as u32).min(desc.capacity);
            *live = stats.live;
        }
    }
}

/// Words of [`Counters`] at the start of a step's readback.
pub const COUNTER_WORDS: usize = std::mem::size_of::<Counters>() / 4;

/// A shared struct from the first words of `words` (zero where a short
/// readback has none).
fn read_struct<T: bytemuck::Pod>(words: &[u32]) -> T {
    let mut v = T::zeroed();
    let bytes: &[u8] = bytemuck::cast_slice(words);
    let dst = bytemuck::bytes_of_mut(&mut v);
    let n = dst.len().min(bytes.len());
    dst[..n].copy_from_slice(&bytes[..n]);
    v
}
