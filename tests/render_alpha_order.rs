//! Alpha blending in draw order: a red sprite in front of a blue one, the
//! blue one born later (a higher slot). Drawn in slot order the blue one is
//! composited last and covers the red one; sorted back to front the red
//! one, nearer the camera, is on top.

mod common;

use common::gpu;
use glam::Vec3;
use snowdrift::render::{Camera, Image, RenderOptions, Renderer};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, SourceFile};

fn layers(sort: &str) -> Compiled {
    let text = format!(
        r#"Effect(
    name: "layers",
    capacity: 64,
    seed: 1,
    attributes: {{ "tint": Vec4 }},
    nodes: {{
        "near": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 0.0, 1.0)),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0, "tint": (1.0, 0.0, 0.0, 0.8) }},
        ),
        "far": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 0.0, -1.0)),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0, "tint": (0.0, 0.0, 1.0, 0.8) }},
        ),
    }},
    update: [],
    {sort}
    render: Sprites(size: 0.6, color: Attr("tint"), blend: Alpha),
)"#
    );
    let file = SourceFile::new("layers.ron", text);
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn draw(compiled: &Compiled) -> Image {
    let eye = Vec3::new(0.0, 0.0, 5.0);
    let mut sim = Simulation::new(gpu(), compiled).expect("simulation");
    sim.set_camera(eye);
    for _ in 0..3 {
        sim.step(1.0 / 60.0).expect("step");
    }
    let options = RenderOptions {
        width: 64,
        height: 64,
        background: [0.0; 3],
        colliders: false,
    };
    let mut r = Renderer::new(gpu(), compiled, options).expect("renderer");
    r.render(&mut sim, &Camera::look_at(eye, Vec3::ZERO, 1.0))
        .expect("render")
}

#[test]
fn sorted_alpha_composites_back_to_front() {
    let sorted = draw(&layers("sort: Full,")).pixel(32, 32);
    let unsorted = draw(&layers("")).pixel(32, 32);
    // Red over blue: red dominates; blue over red: blue dominates.
    assert!(sorted[0] > 2 * sorted[2], "sorted centre {sorted:?}");
    assert!(
        unsorted[2] > 2 * unsorted[0],
        "unsorted centre {unsorted:?}"
    );
    let amortised = draw(&layers("sort: OddEvenMerge(passes_per_frame: 1),")).pixel(32, 32);
    assert_eq!(amortised, sorted, "one pass sorts two particles");
}
