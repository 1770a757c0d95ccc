//! The CPU baseline: the fountain's arithmetic as a plain multi-threaded
//! loop (glam + rayon), checked against the generated update first.

use std::time::{Duration, Instant};

use super::*;

/// One fountain particle as the GPU lays it out (two vec4 lanes).
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct CpuParticle {
    /// Position (lane 0, xyz).
    pub position: glam::Vec3,
    /// Age in seconds (lane 0, w).
    pub age: f32,
    /// Velocity (lane 1, xyz).
    pub velocity: glam::Vec3,
    /// 0 for a dead slot.
    pub lifetime: f32,
}

/// One step of `pipelines/fountain.ron`'s update on the CPU, the
/// arithmetic of its generated WGSL: gravity, drag 0.1, the ground plane
/// (restitution 0.3, friction 0.2), semi-implicit Euler, kill by age.
pub fn fountain_cpu_step(p: &mut CpuParticle, gravity: glam::Vec3, dt: f32) {
    // `!(lifetime > 0)`, as the WGSL: NaN is dead too.
    if p.lifetime.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        p.lifetime = 0.0;
        return;
    }
    let mut velocity = p.velocity + gravity * dt;
    velocity *= (-0.1 * dt).exp();
    let mut position = p.position;
    let pred = position + velocity * dt;
    if pred.y < 0.0 {
        let depth = -pred.y;
        let mut q = pred;
        let mut v = velocity;
        if velocity.y < 0.0 {
            v *= 0.8;
            v.y = -0.3 * velocity.y;
        }
        q.y += depth * 1.3;
        velocity = v;
        position = q - v * dt;
    }
    position += velocity * dt;
    let age = p.age + dt;
    if age > p.lifetime {
        p.lifetime = 0.0;
        return;
    }
    *p = CpuParticle {
        position,
        age,
        velocity,
        lifetime: p.lifetime,
    };
}

/// `steps` fountain updates of every particle, on rayon's threads.
pub fn fountain_cpu(particles: &mut [CpuParticle], gravity: glam::Vec3, dt: f32, steps: u32) {
    use rayon::prelude::*;
    particles.par_iter_mut().with_min_len(4096).for_each(|p| {
        for _ in 0..steps {
            fountain_cpu_step(p, gravity, dt);
        }
    });
}

/// The fountain's state after filling every slot (births in one step, then
/// one step without births), and the simulation.
fn filled_fountain(
    gpu: &Gpu,
    file: &SourceFile,
    n: u32,
) -> Result<(Simulation, crate::Compiled), String> {
    let e = |e: RuntimeError| e.to_string();
    let compiled = fountain(
        file,
        &Overrides {
            capacity: Some(n),
            ..Default::default()
        },
    )?;
    check_mirrors_fountain(&compiled, n)?;
    let dt = compiled.time_step;
    let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
    sim.set_param("rate", &[n as f32 / dt]).map_err(e)?;
    sim.step(dt).map_err(e)?;
    sim.set_param("rate", &[0.0]).map_err(e)?;
    sim.step(dt).map_err(e)?;
    sim.finish().map_err(e)?;
    Ok((sim, compiled))
}

fn read_particles(gpu: &Gpu, sim: &mut Simulation, n: u32) -> Result<Vec<CpuParticle>, String> {
    let sys = one_running(sim, "CPU baseline")?;
    let words = read(gpu, sys.state_buffer(), n as u64 * 32)?;
    Ok(bytemuck::pod_collect_to_vec::<f32, CpuParticle>(&words))
}

/// The fountain's gravity parameter as the effect declares it.
const GRAVITY: glam::Vec3 = glam::Vec3::new(0.0, -9.81, 0.0);

/// Largest relative difference between the CPU loop and the generated GPU
/// update after `steps` steps from the same filled state of `n` particles
/// (slots dead on both sides are skipped: the GPU leaves their other lanes).
pub fn cpu_matches_gpu(gpu: &Gpu, file: &SourceFile, n: u32, steps: u32) -> Result<f32, String> {
    let (mut sim, compiled) = filled_fountain(gpu, file, n)?;
    let mut cpu = read_particles(gpu, &mut sim, n)?;
    fountain_cpu(&mut cpu, GRAVITY, compiled.time_step, steps);
    let sys = one_running(&mut sim, "CPU baseline")?;
    time_updates(gpu, sys, steps).map_err(|e| e.to_string())?;
    let ours = read_particles(gpu, &mut sim, n)?;
    let rel = |a: f32, b: f32| (a - b).abs() / a.abs().max(1.0);
    Ok(ours
        .iter()
        .zip(&cpu)
        .filter(|(g, c)| g.lifetime > 0.0 || c.lifetime > 0.0)
        .map(|(g, c)| {
            let (g, c): (&[f32; 8], &[f32; 8]) = (bytemuck::cast_ref(g), bytemuck::cast_ref(c));
            g.iter()
                .zip(c)
                .map(|(a, b)| rel(*a, *b))
                .fold(0.0, f32::max)
        })
        .fold(0.0, f32::max))
}

/// One row of the CPU baseline (`"cpu_baseline"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CpuRow {
    /// The capacity, every slot filled before timing.
    pub particles: u32,
    /// Updates per second, median of the batches (spread: min-max).
    pub cpu_updates_per_s: Spread,
    /// The generated GPU update's updates per second, likewise.
    pub gpu_updates_per_s: Spread,
    /// rayon's threads.
    pub threads: usize,
    /// Largest relative difference of the two after the first batch's steps.
    pub max_difference: f32,
}

/// The fountain's update as a multi-threaded CPU loop (glam + rayon) beside
/// the generated GPU update, same particles and steps, interleaved batches.
pub fn cpu_baseline(
    gpu: &Gpu,
    file: &SourceFile,
    sizes: &[u32],
    steps: u32,
    batches: u32,
) -> Result<Vec<CpuRow>, String> {
    if batches == 0 || steps == 0 {
        return Err("the CPU baseline needs at least one batch of at least one step".into());
    }
    let mut rows = Vec::new();
    for &n in sizes {
        let max_difference = cpu_matches_gpu(gpu, file, n, steps)?;
        let (mut sim, compiled) = filled_fountain(gpu, file, n)?;
        let dt = compiled.time_step;
        let mut cpu = read_particles(gpu, &mut sim, n)?;
        let sys = one_running(&mut sim, "CPU baseline")?;
        let (mut cpu_t, mut gpu_t) = (Vec::new(), Vec::new());
        let rate = |d: Duration| n as f64 * steps as f64 / d.as_secs_f64();
        for _ in 0..batches {
            let t = Instant::now();
            fountain_cpu(&mut cpu, GRAVITY, dt, steps);
            cpu_t.push(rate(t.elapsed()));
            gpu_t.push(rate(
                time_updates(gpu, sys, steps).map_err(|e| e.to_string())?,
            ));
        }
        rows.push(CpuRow {
            particles: n,
            cpu_updates_per_s: Spread::of(cpu_t)?,
            gpu_updates_per_s: Spread::of(gpu_t)?,
            threads: rayon::current_num_threads(),
            max_difference,
        });
    }
    Ok(rows)
}
