//! Embedding snowdrift with nothing but its library API: compile an effect,
//! run it on a device, change a parameter and move the emitter while it
//! runs, then read the particles back.
//!
//! `cargo run --example headless [EFFECT.ron]`
//!
//! An app with its own renderer would create the `Gpu` from its device
//! (`Gpu::from_device(device, queue)`), build the sprite pipeline for its
//! target with `sim.render_pipeline(color_format, depth_format)` and bind
//! `sim.render_bind_group(..)` (or `sim.state_buffer()` in a pipeline of
//! its own) instead of reading particles back. An app that must never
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
    println!("{}", snowdrift::summary(&compiled));

    // 2. A device: the best adapter there is (lavapipe when there is no GPU).
    let gpu = Gpu::headless(Backend::Vulkan)?;
    println!("adapter: {}", gpu.adapter_name());

    // 3. Instantiate and step. Parameters and transforms change between steps.
    let mut sim = Simulation::new(&gpu, &compiled)?;
    let dt = compiled.desc.time_step;
    let has = |name: &str| compiled.desc.params.iter().any(|p| p.name == name);
    for frame in 0..240 {
        if frame == 120 && has("gravity") {
            sim.set_param("gravity", &[0.0, -3.0, 0.0])?; // the moon
        }
        if let Some(emitter) = compiled.desc.emitters.first() {
            let x = (frame as f32 * dt).sin();
            sim.set_emitter_transform(
                &emitter.name,
                Mat4::from_translation(Vec3::new(x, 0.0, 0.0)),
            )?;
        }
        sim.step(dt)?;
    }

    // 4. Stats arrive a couple of steps late; `finish` waits for the rest.
    let stats = sim.finish()?;
    let last = stats.last().copied().unwrap_or_default();
    println!(
        "after {} steps: {} live, {} born in the last step",
        sim.steps(),
        last.live,
        last.spawned
    );

    // 5. Read the particles back (a renderer would bind sim.state_buffer()).
    let particles = sim.particles()?;
    let highest = (0..particles.len())
        .map(|i| particles.position(i)[1])
        .fold(f32::MIN, f32::max);
    println!(
        "{} particles read back; the highest is at y = {highest:.3}",
        particles.len()
    );
    Ok(())
}
