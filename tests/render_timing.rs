//! A quick measurement, not a check: the time to draw the fountain's
//! sprites at 2^16, 2^18 and 2^20 live particles, 640x360, on this adapter.
//! Run it by hand:
//!
//! ```text
//! cargo test --release --test render_timing -- --ignored --nocapture
//! ```

use std::time::{Duration, Instant};

use glam::Vec3;
use snowdrift::render::{Camera, RenderOptions, Renderer};
use snowdrift::runtime::{Backend, Gpu, Simulation};
use snowdrift::{Overrides, SourceFile};

#[test]
#[ignore = "a measurement; run by hand with --ignored --nocapture"]
fn fountain_draw_time() {
    let gpu = Gpu::headless(Backend::Vulkan).expect("an adapter");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/fountain.ron");
    let file = SourceFile::new(
        "pipelines/fountain.ron",
        std::fs::read_to_string(path).expect("file"),
    );
    println!("adapter: {}", gpu.adapter_name());
    for log2 in [16u32, 18, 20] {
        let n = 1u32 << log2;
        let overrides = Overrides {
            capacity: Some(n),
            ..Default::default()
        };
        let compiled = snowdrift::compile_with(&file, &overrides)
            .expect("compiles")
            .compiled;
        let mut sim = Simulation::new(&gpu, &compiled).expect("sim");
        // Lifetimes are 3-4 s: births at n / 2.5 per second fill every slot.
        sim.set_param("rate", &[n as f32 / 2.5]).expect("rate");
        let dt = compiled.time_step;
        for _ in 0..300 {
            sim.step(dt).expect("step");
        }
        sim.finish().expect("finish");
        let live = sim.live();
        let mut r = Renderer::new(&gpu, &compiled, RenderOptions::default()).expect("renderer");
        let camera = Camera::look_at(
            Vec3::new(0.0, 2.5, 7.0),
            Vec3::new(0.0, 1.4, 0.0),
            640.0 / 360.0,
        );
        // Warm up, then time each draw to completion.
        r.draw(&mut sim, &camera).expect("draw");
        r.wait().expect("wait");
        let mut times: Vec<Duration> = (0..10)
            .map(|_| {
                let t = Instant::now();
                r.draw(&mut sim, &camera).expect("draw");
                r.wait().expect("wait");
                t.elapsed()
            })
            .collect();
        times.sort();
        let step = {
            let t = Instant::now();
            for _ in 0..10 {
                sim.step(dt).expect("step");
            }
            sim.finish().expect("finish");
            t.elapsed() / 10
        };
        println!(
            "fountain 2^{log2}: {live} live, draw 640x360 median {:.2} ms (min {:.2}, max {:.2}); a simulation step {:.2} ms",
            times[5].as_secs_f64() * 1e3,
            times[0].as_secs_f64() * 1e3,
            times[9].as_secs_f64() * 1e3,
            step.as_secs_f64() * 1e3
        );
        assert!(live > 0);
    }
}
