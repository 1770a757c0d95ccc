//! Embedding snowdrift with nothing but its library API: compile an effect,
//! run it on a device, change a parameter and move the emitter while it
//! runs, then read the particles back.
//!
//! `cargo run --example headless [EFFECT.ron]`
//!
//! An app with its own renderer would create the `Gpu` from its device
//! (`Gpu::from_device(device, queue)`) and draw with
//! `snowdrift::render::EffectRenderer`, or build each system's sprite
//! pipeline for its target with `system.render_pipeline(color_format,
//! depth_format)` and bind `system.render_bind_group(..)` (or
//! `system.state_buffer()` in a pipeline of its own) instead of reading
//! particles back. An app that must never
//! block (a browser) calls `sim.try_step(dt)` each frame instead of
//! `sim.step(dt)`, which waits when a readback is late.

use std::process::ExitCode;

use glam::{Mat4, Vec3};
use snowdrift::runtime::{Backend, Gpu, Simulation};

fn main() -> ExitCode {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "pipelines/fountain.ron".into());
    match run(&path) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{path}: error: {e}");
            ExitCode::from(1)
        }
    }
}

fn run(path: &str) -> Result<(), Box<dyn std::error::Error>> {
    // 1. Compile: RON -> checked IR -> naga-validated WGSL per pass.
    let file = snowdrift::SourceFile::read(path.as_ref())?;
    let compilation =
        snowdrift::compile(&file).map_err(|diags| snowdrift::diag::render_all(&diags, &file))?;
    let compiled = compilation.compiled;
    print!("{}", snowdrift::summary(&compiled));

    // 2. A device: the best adapter there is (lavapipe when there is no GPU).
    let gpu = Gpu::headless(Backend::Vulkan)?;
    println!("adapter: {}", gpu.adapter_name());

    // 3. Instantiate and step. Parameters and transforms change between steps.
    let mut sim = Simulation::new(&gpu, &compiled)?;
    let dt = compiled.time_step;
    let has = |name: &str| compiled.params.iter().any(|p| p.name == name);
    // Every emitter of every system, by name (names are unique in an effect).
    let emitters: Vec<String> = compiled
        .systems
        .iter()
        .flat_map(|s| s.desc.emitters.iter().map(|e| e.name.clone()))
        .collect();
    for frame in 0..240 {
        if frame == 120 && has("gravity") {
            sim.set_param("gravity", &[0.0, -3.0, 0.0])?; // the moon
        }
        let x = (frame as f32 * dt).sin();
        for name in &emitters {
            sim.set_emitter_transform(name, Mat4::from_translation(Vec3::new(x, 0.0, 0.0)))?;
        }
        sim.step(dt)?;
    }

    // 4. Stats arrive a couple of steps late; `finish` waits for the rest.
    // Each system has its own; `live()` is all of them together.
    sim.finish()?;
    for sys in sim.systems() {
        let last = sys.stats().last().copied().unwrap_or_default();
        println!(
            "system {}: {} live, {} born in the last step",
            sys.name(),
            last.live,
            last.spawned
        );
    }
    println!("after {} steps: {} live in all", sim.steps(), sim.live());

    // 5. Read each system's particles back (a renderer would bind its
    // state_buffer()).
    for sys in sim.systems_mut() {
        let particles = sys.particles()?;
        let highest = (0..particles.len())
            .map(|i| particles.position(i)[1])
            .fold(f32::MIN, f32::max);
        println!(
            "system {}: {} particles read back; the highest is at y = {highest:.3}",
            sys.name(),
            particles.len()
        );
    }
    Ok(())
}
