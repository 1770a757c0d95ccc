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
}

impl BirthClock {
    pub fn new(emitters: &[EmitterDesc]) -> Self {
        BirthClock {
            carry: vec![0.0; emitters.len()],
            fired: emitters.iter().map(|e| vec![0; e.bursts.len()]).collect(),
        }
    }

    /// Births per emitter for the step `[t0, t0 + dt)`. `param` gives a
    /// parameter's current value by name (for `rate: Param(..)`).
    pub fn counts(
        &mut self,
        emitters: &[EmitterDesc],
        param: &dyn Fn(&str) -> f32,
        t0: f64,
        dt: f64,
    ) -> Vec<u32> {
        let t1 = t0 + dt;
        emitters
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let rate = match &e.rate {
                    RateDesc::None => 0.0,
                    RateDesc::Const(r) => *r as f64,
                    RateDesc::Param(name) => param(name).max(0.0) as f64,
                };
                // Whole particles now; the fraction carries to the next step.
                self.carry[i] += rate * dt;
                let whole = self.carry[i].floor();
                self.carry[i] -= whole;
                let mut n = whole as u64;
                for (b, burst) in e.bursts.iter().enumerate() {
                    n += self.fire(i, b, burst, t1);
                }
                n.min(u32::MAX as u64) as u32
            })
            .collect()
    }

    /// Particles from bursts due before `t1` that have not fired yet.
    fn fire(&mut self, emitter: usize, index: usize, b: &BurstDesc, t1: f64) -> u64 {
        let fired = &mut self.fired[emitter][index];
        let mut n = 0;
        loop {
            let max = match (b.every, b.times) {
                (None, _) => 1,
                (Some(_), Some(t)) => t,
                (Some(_), None) => u32::MAX,
            };
            if *fired >= max {
                break;
            }
            let at = b.at as f64 + b.every.map_or(0.0, |e| e as f64) * *fired as f64;
            if at >= t1 {
                break;
            }
            *fired += 1;
            n += b.count as u64;
        }
        n
    }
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
            Builtin::Direction => None,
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
    fx: &ir::Effect,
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
            bursts,
        }
    }

    #[test]
    fn rate_times_time_to_within_one() {
        let e = [emitter(1234.5, vec![])];
        let mut c = BirthClock::new(&e);
        let dt = 1.0 / 60.0;
        let total: u64 = (0..600)
            .map(|k| c.counts(&e, &|_| 0.0, k as f64 * dt, dt)[0] as u64)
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
        let per_step: Vec<u32> = (0..60)
            .map(|k| c.counts(&e, &|_| 0.0, k as f64 * dt, dt)[0])
            .collect();
        assert_eq!(per_step.iter().sum::<u32>(), 300);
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
        let total: u32 = (0..10)
            .map(|k| c.counts(&e, &|_| 0.0, k as f64, 1.0)[0])
            .sum();
        assert_eq!(total, 7);
    }

    #[test]
    fn param_rates_follow_the_parameter() {
        let e = [EmitterDesc {
            name: "e".into(),
            rate: RateDesc::Param("r".into()),
            bursts: vec![],
        }];
        let mut c = BirthClock::new(&e);
        assert_eq!(c.counts(&e, &|_| 100.0, 0.0, 1.0)[0], 100);
        assert_eq!(c.counts(&e, &|_| -5.0, 1.0, 1.0)[0], 0);
    }
}
