//! The CPU heap allocator (the paper's): free slots come out lowest first,
//! so live particles stay packed at the front of the buffer and passes only
//! dispatch over `0..range()`.
//!
//! Slots come back two ways:
//! - **on time**, when the CPU computed the particle's lifetime at birth.
//!   Particles born in one step form a cohort whose age the CPU advances
//!   with the same f32 additions the GPU makes (`age += dt`), so the CPU
//!   frees a slot in exactly the step the GPU's `age > lifetime` kills it;
//! - **reported**, when the GPU decided (a collision kill, a kill volume):
//!   the slot arrives in a dead list read back a few steps later.
//!
//! A report can be stale: the CPU may have freed and reused the slot on
//! time meanwhile. Every occupant is tagged with its birth step, and a
//! report for step `s` frees the slot only if the occupant was born at or
//! before `s`. No GPU, no wgpu: unit-tested here.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Marks a free slot in `born`.
const FREE: u32 = u32::MAX;

/// The CPU heap: which slots are free, who occupies the rest (by birth
/// step), and when the occupants with known lifetimes die.
#[derive(Debug, Clone)]
pub struct CpuHeap {
    capacity: u32,
    /// Freed slots below `fresh`.
    free: BinaryHeap<Reverse<u32>>,
    /// Slots from here up have never been used.
    fresh: u32,
    /// Birth step of each slot's occupant, or `FREE`.
    born: Vec<u32>,
    live: u32,
    /// One past the highest occupied slot.
    high: u32,
    /// Particles with lifetimes known on the CPU, by birth step.
    cohorts: VecDeque<Cohort>,
}

/// Particles born in one step: they share an age.
#[derive(Debug, Clone)]
struct Cohort {
    born: u32,
    /// Time of birth as the GPU has it (f32), for stateless effects.
    born_time: f32,
    age: f32,
    /// (lifetime bits, slot), shortest first. Lifetimes are positive, so
    /// their bit patterns order like the numbers.
    lifetimes: BinaryHeap<Reverse<(u32, u32)>>,
}

impl CpuHeap {
    /// An empty heap of `capacity` slots.
    pub fn new(capacity: u32) -> Self {
        CpuHeap {
            capacity,
            free: BinaryHeap::new(),
            fresh: 0,
            born: vec![FREE; capacity as usize],
            live: 0,
            high: 0,
            cohorts: VecDeque::new(),
        }
    }

    /// Slots the CPU believes occupied (GPU deaths not yet reported count).
    pub fn live(&self) -> u32 {
        self.live
    }

    /// One past the highest occupied slot: the range passes dispatch over.
    pub fn range(&self) -> u32 {
        self.high
    }

    /// Slots the CPU believes free: `capacity - live()`.
    pub fn free_slots(&self) -> u32 {
        self.capacity - self.live
    }

    /// The lowest free slot, for a particle born at `step`; `None` when full.
    pub fn allocate(&mut self, step: u32) -> Option<u32> {
        let slot = match self.free.peek() {
            Some(Reverse(s)) if *s < self.fresh => {
                let s = *s;
                self.free.pop();
                s
            }
            _ if self.fresh < self.capacity => {
                self.fresh += 1;
                self.fresh - 1
            }
            _ => return None,
        };
        self.born[slot as usize] = step;
        self.live += 1;
        self.high = self.high.max(slot + 1);
        Some(slot)
    }

    /// Records the lifetime of the particle just allocated in `slot`.
    pub fn schedule_death(&mut self, slot: u32, lifetime: f32) {
        self.schedule_death_at(slot, lifetime, 0.0);
    }

    /// [`Self::schedule_death`] for a particle born at `born_time` seconds
    /// (as the GPU's f32), for [`Self::free_expired_at`].
    pub fn schedule_death_at(&mut self, slot: u32, lifetime: f32, born_time: f32) {
        let born = self.born[slot as usize];
        if self.cohorts.back().is_none_or(|c| c.born != born) {
            self.cohorts.push_back(Cohort {
                born,
                born_time,
                age: 0.0,
                lifetimes: BinaryHeap::new(),
            });
        }
        let cohort = self.cohorts.back_mut().expect("pushed above");
        cohort
            .lifetimes
            .push(Reverse((lifetime.max(0.0).to_bits(), slot)));
    }

    /// After a step of `dt` ran on the GPU: ages every cohort as the GPU
    /// did and frees the slots whose `age > lifetime`. Returns how many.
    pub fn age_and_free(&mut self, dt: f32) -> u32 {
        for c in &mut self.cohorts {
            c.age += dt;
        }
        self.free_expired()
    }

    /// Stateless effects store no age: the GPU computes it when it
    /// evaluates, as `now - birth time` in f32, which is not the sum of the
    /// steps' dt. Ages every cohort that way at time `now` and frees the
    /// slots whose `age > lifetime`, so the CPU frees a slot exactly when
    /// the evaluation at `now` finds it dead. Returns how many.
    pub fn free_expired_at(&mut self, now: f32) -> u32 {
        for c in &mut self.cohorts {
            c.age = now - c.born_time;
        }
        self.free_expired()
    }

    fn free_expired(&mut self) -> u32 {
        let mut freed = 0;
        let mut expired = Vec::new();
        for c in &mut self.cohorts {
            while let Some(Reverse((bits, slot))) = c.lifetimes.peek().copied() {
                // The GPU's test, `age > lifetime`, exactly.
                let dies = c.age > f32::from_bits(bits);
                if !dies {
                    break;
                }
                c.lifetimes.pop();
                expired.push((slot, c.born));
            }
        }
        self.cohorts.retain(|c| !c.lifetimes.is_empty());
        for (slot, born) in expired {
            // Skip when a report freed the slot already (maybe reused).
            if self.born[slot as usize] == born {
                self.release(slot);
                freed += 1;
            }
        }
        freed
    }

    /// A death the GPU reported during `step`; returns whether it freed the slot.
    pub fn report_death(&mut self, slot: u32, step: u32) -> bool {
        let Some(&born) = self.born.get(slot as usize) else {
            return false;
        };
        if born == FREE || born > step {
            return false; // already freed, or a newer occupant
        }
        self.release(slot);
        true
    }

    fn release(&mut self, slot: u32) {
        self.born[slot as usize] = FREE;
        self.live -= 1;
        self.free.push(Reverse(slot));
        while self.high > 0 && self.born[self.high as usize - 1] == FREE {
            self.high -= 1;
        }
    }

    /// Whether a slot is occupied, for tests and dumps.
    pub fn is_live(&self, slot: u32) -> bool {
        self.born.get(slot as usize).is_some_and(|b| *b != FREE)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hands_out_lowest_free_slot_first() {
        let mut h = CpuHeap::new(8);
        let s: Vec<u32> = (0..4).map(|_| h.allocate(0).unwrap()).collect();
        assert_eq!(s, [0, 1, 2, 3]);
        assert!(h.report_death(1, 0));
        assert!(h.report_death(2, 0));
        assert_eq!(h.allocate(1), Some(1));
        assert_eq!(h.allocate(1), Some(2));
        assert_eq!(h.allocate(1), Some(4));
        assert_eq!(h.range(), 5);
    }

    #[test]
    fn range_shrinks_when_the_top_frees() {
        let mut h = CpuHeap::new(8);
        for _ in 0..5 {
            h.allocate(0);
        }
        h.report_death(4, 0);
        h.report_death(3, 0);
        assert_eq!(h.range(), 3);
        h.report_death(0, 0);
        assert_eq!(h.range(), 3, "a hole below the top keeps the range");
        assert_eq!(h.live(), 2);
    }

    #[test]
    fn full_heap_refuses() {
        let mut h = CpuHeap::new(2);
        assert!(h.allocate(0).is_some());
        assert!(h.allocate(0).is_some());
        assert_eq!(h.allocate(0), None);
        assert_eq!(h.free_slots(), 0);
    }

    #[test]
    fn scheduled_deaths_free_on_time_and_stale_reports_are_ignored() {
        let mut h = CpuHeap::new(4);
        let a = h.allocate(0).unwrap();
        h.schedule_death(a, 1.0);
        assert_eq!(h.age_and_free(0.5), 0);
        assert_eq!(h.age_and_free(0.5), 0, "age 1.0 is not past lifetime 1.0");
        assert_eq!(h.age_and_free(0.5), 1);
        // Reused at step 10; a report from step 5 is about the old occupant.
        assert_eq!(h.allocate(10), Some(a));
        assert!(!h.report_death(a, 5));
        assert!(h.is_live(a));
        assert!(h.report_death(a, 10));
        assert!(!h.is_live(a));
    }

    #[test]
    fn a_report_before_the_schedule_cancels_it() {
        let mut h = CpuHeap::new(4);
        let a = h.allocate(0).unwrap();
        h.schedule_death(a, 2.0);
        assert!(h.report_death(a, 1));
        let b = h.allocate(3).unwrap();
        assert_eq!(a, b);
        // The old schedule must not free the new occupant.
        assert_eq!(h.age_and_free(5.0), 0);
        assert!(h.is_live(b));
    }

    #[test]
    fn ages_add_up_in_f32_like_the_gpu() {
        let mut h = CpuHeap::new(2);
        let s = h.allocate(0).unwrap();
        let dt = 1.0f32 / 60.0;
        // The GPU's age after n steps is n f32 additions of dt.
        let mut age = 0.0f32;
        let mut n = 0;
        while age <= 0.5 {
            age += dt;
            n += 1;
        }
        h.schedule_death(s, 0.5);
        let steps = (1..1000).find(|_| h.age_and_free(dt) == 1).unwrap();
        assert_eq!(steps, n);
    }

    #[test]
    fn stateless_ages_are_now_minus_birth_time() {
        let mut h = CpuHeap::new(2);
        let dt = 1.0f32 / 60.0;
        let born = 0.3f32;
        let s = h.allocate(0).unwrap();
        h.schedule_death_at(s, 0.5, born);
        // Freed at the first step end `now` where the f32 difference, as
        // the evaluate pass computes it, passes the lifetime.
        let (mut t, mut prev) = (born as f64, born);
        for _ in 0..100 {
            t += dt as f64;
            let now = t as f32;
            if h.free_expired_at(now) == 1 {
                assert!(now - born > 0.5 && prev - born <= 0.5);
                break;
            }
            prev = now;
        }
        assert!(!h.is_live(s));
    }

    #[test]
    fn conserves_slots_under_churn() {
        let mut h = CpuHeap::new(64);
        let mut rng = 12345u32;
        for step in 0..5000u32 {
            rng ^= rng << 13;
            rng ^= rng >> 17;
            rng ^= rng << 5;
            if rng.is_multiple_of(3) {
                let _ = h.report_death(rng % 64, step);
            } else if let Some(s) = h.allocate(step) {
                h.schedule_death(s, (rng % 7) as f32 + 0.5);
            }
            h.age_and_free(1.0);
            let occupied = (0..64).filter(|s| h.is_live(*s)).count() as u32;
            assert_eq!(occupied, h.live());
            assert!((0..64).filter(|s| h.is_live(*s)).all(|s| s < h.range()));
        }
    }
}
