//! How many particles each emitter spawns in a step, and the CPU's view of
//! each newborn's lifetime. Pure arithmetic: no wgpu here.

use crate::codegen::desc::{BurstDesc, EmitterDesc, RateDesc};
use crate::ir::eval::{Env, birth_key, eval, rand01};
use crate::ir::{self, AttrRole, Builtin, Handle};

/// Keeps each emitter's fractional births and burst schedule across steps.
#[derive(Debug, Clone)]
pub struct BirthClock {
    carry: Vec<f64>,
    /// Bursts fired so far, per emitter and burst.
    fired: Vec<Vec<u32>>,
    /// Repeat times evaluated so far: the work of counting bursts.
    evaluations: u64,
}

impl BirthClock {
    /// A clock at time 0 for `emitters`: no fraction carried, no burst
    /// fired.
    pub fn new(emitters: &[EmitterDesc]) -> Self {
        BirthClock {
            carry: vec![0.0; emitters.len()],
            fired: emitters.iter().map(|e| vec![0; e.bursts.len()]).collect(),
            evaluations: 0,
        }
    }

    /// Repeat times evaluated so far: at most two per repeating burst per
    /// [`Self::counts`], however many repeats were due (the work is
    /// arithmetic, never a loop over repeats).
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Births per emitter for the step `[t0, t0 + dt)`. `param` gives a
    /// parameter's current value by name (for `rate: Param(..)`); `moved`
    /// how far each emitter's anchor moved in the step, in metres (for
    /// `per_meter`; missing entries count as 0).
    pub fn counts(
        &mut self,
        emitters: &[EmitterDesc],
        param: &dyn Fn(&str) -> f32,
        moved: &[f64],
        t0: f64,
        dt: f64,
    ) -> Vec<u64> {
        let t1 = t0 + dt;
        emitters
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let value = |r: &RateDesc| match r {
                    RateDesc::None => 0.0,
                    RateDesc::Const(r) => *r as f64,
                    RateDesc::Param(name) => param(name).max(0.0) as f64,
                };
                let per_meter = e.per_meter.as_ref().map_or(0.0, |p| value(&p.rate));
                let metres = moved.get(i).copied().unwrap_or(0.0);
                // Whole particles now; the fraction carries to the next step.
                self.carry[i] += value(&e.rate) * dt + per_meter * metres;
                let whole = self.carry[i].floor();
                self.carry[i] -= whole;
                // Saturates at u64::MAX births a step (a rate past 1e21/s):
                // the count the stats then call past their range.
                let mut n = whole as u64;
                for (b, burst) in e.bursts.iter().enumerate() {
                    n = n.saturating_add(self.fire(i, b, burst, t1));
                }
                n
            })
            .collect()
    }

    /// Particles from bursts due before `t1` that have not fired yet.
    ///
    /// Counted arithmetically, not one period at a time, so a burst with
    /// a tiny `every` costs the same as any other: the repeats due before
    /// `t1` are those `k` with `at + k * every < t1`.
    fn fire(&mut self, emitter: usize, index: usize, b: &BurstDesc, t1: f64) -> u64 {
        let fired = &mut self.fired[emitter][index];
        let at = b.at as f64;
        let due: u64 = match b.every.map(|e| e as f64) {
            None => u64::from(at < t1),
            // A non-positive or non-finite period (the IR rejects them):
            // fire once, as if it did not repeat.
            Some(every) if !(every.is_finite() && every > 0.0) => u64::from(at < t1),
            Some(every) => {
                if at >= t1 {
                    0
                } else {
                    // Smallest k with at + k * every >= t1, i.e. the number of
                    // repeats strictly before t1, fixed up for rounding (at
                    // most a step each way: the estimate is off by one at most).
                    let mut k = ((t1 - at) / every).ceil().clamp(1.0, u32::MAX as f64) as u64;
                    let time = |k: u64| at + every * (k as f64);
                    self.evaluations += 2;
                    if k > 1 && time(k - 1) >= t1 {
                        k -= 1;
                    }
                    if k < u32::MAX as u64 && time(k) < t1 {
                        k += 1;
                    }
                    k
                }
            }
        };
        let max = match (b.every, b.times) {
            (None, _) => 1,
            (Some(_), Some(t)) => t as u64,
            (Some(_), None) => u32::MAX as u64,
        };
        let due = due.min(max);
        let new = due.saturating_sub(*fired as u64);
        *fired = due.max(*fired as u64) as u32;
        new * b.count as u64
    }
}

/// A transform `t` of the way from `a` to `b` (scale and translation
/// linear, rotation by the shorter arc): where an app that runs several
/// steps in one frame puts a moving emitter before each, so that every
/// step carries its share of the frame's motion.
pub fn transform_between(a: glam::Mat4, b: glam::Mat4, t: f32) -> glam::Mat4 {
    let (sa, ra, ta) = a.to_scale_rotation_translation();
    let (sb, rb, tb) = b.to_scale_rotation_translation();
    glam::Mat4::from_scale_rotation_translation(sa.lerp(sb, t), ra.slerp(rb, t), ta.lerp(tb, t))
}

/// What a newborn's lifetime expression can read on the CPU.
struct BirthEnv<'a> {
    params: &'a [[f32; 4]],
    time: f32,
    dt: f32,
    key: u32,
}

impl Env for BirthEnv<'_> {
    fn param(&self, h: Handle<ir::Param>) -> Option<[f32; 4]> {
        self.params.get(h.index()).copied()
    }
    fn builtin(&self, b: Builtin) -> Option<[f32; 4]> {
        match b {
            Builtin::Time => Some([self.time, 0.0, 0.0, 0.0]),
            Builtin::Dt => Some([self.dt, 0.0, 0.0, 0.0]),
            Builtin::Direction
            | Builtin::EmitterVelocity
            | Builtin::TrailU
            | Builtin::Parent(_)
            | Builtin::Other(_)
            | Builtin::Offset
            | Builtin::Distance
            | Builtin::NeighborSum(_)
            | Builtin::OtherSum(_) => None,
        }
    }
    fn rand(&self, site: u32) -> Option<f32> {
        Some(rand01(self.key, site))
    }
}

/// The lifetime the birth pass will give spawn `index` of `step` from
/// emitter `emitter`, computed with the GPU's random numbers. `None` when
/// the lifetime reads something only the GPU knows.
#[allow(clippy::too_many_arguments)] // one value per input of the birth rule
pub fn cpu_lifetime(
    fx: &ir::System,
    emitter: usize,
    params: &[[f32; 4]],
    seed: u32,
    step: u32,
    index: u32,
    time: f32,
    dt: f32,
) -> Option<f32> {
    let lifetime = fx.builtin_attr(AttrRole::Lifetime);
    let (_, expr) = fx.emitters[emitter]
        .init
        .iter()
        .find(|(a, _)| *a == lifetime)?;
    let env = BirthEnv {
        params,
        time,
        dt,
        key: birth_key(seed, step, index),
    };
    // The birth pass clamps the same way.
    eval(fx, *expr, &env).map(|v| v[0].max(1e-6))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn emitter(rate: f32, bursts: Vec<BurstDesc>) -> EmitterDesc {
        EmitterDesc {
            name: "e".into(),
            rate: RateDesc::Const(rate),
            per_meter: None,
            bursts,
        }
    }

    #[test]
    fn rate_times_time_to_within_one() {
        let e = [emitter(1234.5, vec![])];
        let mut c = BirthClock::new(&e);
        let dt = 1.0 / 60.0;
        let total: u64 = (0..600)
            .map(|k| c.counts(&e, &|_| 0.0, &[], k as f64 * dt, dt)[0])
            .sum();
        let expected = 1234.5 * 10.0;
        assert!(
            (total as f64 - expected).abs() <= 1.0,
            "{total} vs {expected}"
        );
    }

    #[test]
    fn bursts_fire_once_per_period_and_stop_after_times() {
        let e = [emitter(
            0.0,
            vec![BurstDesc {
                at: 0.55,
                count: 100,
                every: Some(1.0),
                times: Some(3),
            }],
        )];
        let mut c = BirthClock::new(&e);
        let dt = 0.1;
        let per_step: Vec<u64> = (0..60)
            .map(|k| c.counts(&e, &|_| 0.0, &[], k as f64 * dt, dt)[0])
            .collect();
        assert_eq!(per_step.iter().sum::<u64>(), 300);
        // Fired in the steps containing t = 0.55, 1.55 and 2.55.
        let steps: Vec<usize> = per_step
            .iter()
            .enumerate()
            .filter(|(_, n)| **n > 0)
            .map(|(k, _)| k)
            .collect();
        assert_eq!(steps, [5, 15, 25]);
    }

    #[test]
    fn a_single_burst_fires_once() {
        let e = [emitter(
            0.0,
            vec![BurstDesc {
                at: 0.0,
                count: 7,
                every: None,
                times: None,
            }],
        )];
        let mut c = BirthClock::new(&e);
        let total: u64 = (0..10)
            .map(|k| c.counts(&e, &|_| 0.0, &[], k as f64, 1.0)[0])
            .sum();
        assert_eq!(total, 7);
    }

    #[test]
    fn a_burst_with_a_tiny_period_is_counted_not_looped() {
        // One repeat every nanosecond: 10^8 repeats in the first 0.1 s,
        // counted exactly.
        let e = [emitter(
            0.0,
            vec![BurstDesc {
                at: 0.0,
                count: 1,
                every: Some(1e-9),
                times: None,
            }],
        )];
        let mut c = BirthClock::new(&e);
        let first = c.counts(&e, &|_| 0.0, &[], 0.0, 0.1)[0];
        let second = c.counts(&e, &|_| 0.0, &[], 0.1, 0.1)[0];
        let expect = 0.1 / (1e-9f32 as f64);
        assert!(
            (first as f64 - expect).abs() / expect < 1e-6,
            "{first} vs {expect}"
        );
        assert!(
            (second as f64 - expect).abs() / expect < 1e-6,
            "{second} vs {expect}"
        );
        // A step far beyond the u32 range saturates, never overflows.
        let big = [emitter(
            0.0,
            vec![BurstDesc {
                at: 0.0,
                count: 1000,
                every: Some(1e-9),
                times: None,
            }],
        )];
        let mut c = BirthClock::new(&big);
        // 10^15 repeats in 10^6 s, counted up to u32::MAX repeats of 1000
        // births each: past a u32 of births, held in the u64 count.
        let n = c.counts(&big, &|_| 0.0, &[], 0.0, 1e6)[0];
        assert_eq!(n, u32::MAX as u64 * 1000);
    }

    #[test]
    fn repeats_are_counted_at_once_however_many_are_due() {
        // 1000 bursts, each due u32::MAX times (its most) in the first
        // step: a loop per repeat would run 4.3e12 times (an hour at a
        // nanosecond each). The work is what is measured: the repeat
        // times evaluated, at most two per burst per step.
        const BURSTS: u32 = 1000;
        let e = vec![emitter(
            0.0,
            (0..BURSTS)
                .map(|b| BurstDesc {
                    at: b as f32 * 1e-3,
                    count: 1,
                    every: Some(1e-30),
                    times: None,
                })
                .collect(),
        )];
        let mut c = BirthClock::new(&e);
        let first = c.counts(&e, &|_| 0.0, &[], 0.0, 2.0)[0];
        assert!(c.evaluations() <= 2 * BURSTS as u64, "{}", c.evaluations());
        let fired = c.fired[0].clone();
        let second = c.counts(&e, &|_| 0.0, &[], 2.0, 1e6)[0];
        assert!(c.evaluations() <= 4 * BURSTS as u64, "{}", c.evaluations());
        // Every burst reached its u32::MAX repeats (the limit without
        // `times`), all counted in the step's u64 total, and no burst fires
        // again.
        assert!(fired.iter().all(|&f| f == u32::MAX), "{fired:?}");
        assert_eq!(first, BURSTS as u64 * u32::MAX as u64);
        assert_eq!(second, 0);
    }

    #[test]
    fn bursts_limited_by_times_count_each_repeat_once() {
        let e = [emitter(
            0.0,
            vec![BurstDesc {
                at: 1.0,
                count: 5,
                every: Some(0.25),
                times: Some(6),
            }],
        )];
        let mut c = BirthClock::new(&e);
        // [0, 1): nothing yet; [1, 1.6): repeats at 1.0, 1.25, 1.5.
        assert_eq!(c.counts(&e, &|_| 0.0, &[], 0.0, 1.0)[0], 0);
        assert_eq!(c.counts(&e, &|_| 0.0, &[], 1.0, 0.6)[0], 15);
        // [1.6, 100): the other three, then the limit.
        assert_eq!(c.counts(&e, &|_| 0.0, &[], 1.6, 98.4)[0], 15);
        assert_eq!(c.counts(&e, &|_| 0.0, &[], 100.0, 1.0)[0], 0);
    }

    #[test]
    fn param_rates_follow_the_parameter() {
        let e = [EmitterDesc {
            name: "e".into(),
            rate: RateDesc::Param("r".into()),
            per_meter: None,
            bursts: vec![],
        }];
        let mut c = BirthClock::new(&e);
        assert_eq!(c.counts(&e, &|_| 100.0, &[], 0.0, 1.0)[0], 100);
        assert_eq!(c.counts(&e, &|_| -5.0, &[], 1.0, 1.0)[0], 0);
    }

    #[test]
    fn transforms_between_two_interpolate_each_part() {
        use glam::{Mat4, Quat, Vec3};
        let a = Mat4::from_translation(Vec3::new(1.0, 0.0, 0.0));
        let b = Mat4::from_scale_rotation_translation(
            Vec3::splat(3.0),
            Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::new(5.0, 2.0, 0.0),
        );
        let m = transform_between(a, b, 0.5);
        let (s, r, t) = m.to_scale_rotation_translation();
        assert!((s - Vec3::splat(2.0)).length() < 1e-5, "{s}");
        assert!((t - Vec3::new(3.0, 1.0, 0.0)).length() < 1e-5, "{t}");
        let angle = r.angle_between(Quat::IDENTITY);
        assert!(
            (angle - std::f32::consts::FRAC_PI_4).abs() < 1e-5,
            "{angle}"
        );
        assert!(transform_between(a, b, 0.0).abs_diff_eq(a, 1e-5));
        assert!(transform_between(a, b, 1.0).abs_diff_eq(b, 1e-5));
    }

    #[test]
    fn per_meter_counts_the_distance_moved_with_the_rate() {
        let e = [EmitterDesc {
            name: "e".into(),
            rate: RateDesc::Const(10.0),
            per_meter: Some(crate::codegen::desc::PerMeterDesc {
                rate: RateDesc::Const(40.0),
                anchor: [0.0; 3],
            }),
            bursts: vec![],
        }];
        let mut c = BirthClock::new(&e);
        // 0.5 s at rate 10 and 0.25 m at 40 a metre: 5 + 10.
        assert_eq!(c.counts(&e, &|_| 0.0, &[0.25], 0.0, 0.5)[0], 15);
        // Standing still: the rate alone.
        assert_eq!(c.counts(&e, &|_| 0.0, &[0.0], 0.5, 0.5)[0], 5);
        // 1/64 m in each of 100 steps of no time (0.625 births a step):
        // 62 births, the fractions carried from step to step.
        let total: u64 = (0..100)
            .map(|k| c.counts(&e, &|_| 0.0, &[1.0 / 64.0], 1.0 + k as f64 * 1e-9, 0.0)[0])
            .sum();
        assert_eq!(total, 62);
    }
}
