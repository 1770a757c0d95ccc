//! Sprites are depth-tested against the colliders drawn as solids: a
//! cloud of red sprites behind a sphere is hidden by it, and in front of
//! it covers it.

use glam::Vec3;
use snowdrift::render::{Camera, Image, RenderOptions, Renderer};
use snowdrift::runtime::{Backend, Gpu, Simulation};

fn effect(z: f32) -> String {
    format!(
        r#"Effect(
    name: "depth",
    capacity: 1024,
    nodes: {{
        "cloud": Spawn(
            bursts: [Burst(at: 0.0, count: 400)],
            shape: Sphere(center: (0.0, 1.0, {z}), radius: 0.3),
            init: {{ "lifetime": 100.0 }},
        ),
        "rock": Collide(shape: Sphere(center: (0.0, 1.0, 0.0), radius: 0.8)),
    }},
    update: ["rock"],
    render: Sprites(size: 0.1, color: (1.0, 0.0, 0.0, 1.0), blend: Additive),
)"#
    )
}

fn draw(gpu: &Gpu, z: f32, colliders: bool) -> Image {
    let c = match snowdrift::compile_str("depth.ron", &effect(z)) {
        Ok(c) => c.compiled,
        Err((f, d)) => panic!("{}", snowdrift::diag::render_all(&d, &f)),
    };
    let mut sim = Simulation::new(gpu, &c).expect("simulation");
    for _ in 0..3 {
        sim.step(1.0 / 60.0).expect("step");
    }
    let options = RenderOptions {
        width: 96,
        height: 96,
        colliders,
        ..Default::default()
    };
    let mut r = Renderer::new(gpu, &c, options).expect("renderer");
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), 1.0);
    r.render(&mut sim, &cam).expect("render")
}

/// Pixels in the middle 16x16 where red clearly dominates.
fn red_in_the_middle(img: &Image) -> usize {
    let mut n = 0;
    for y in 40..56 {
        for x in 40..56 {
            let [r, g, b, _] = img.pixel(x, y);
            if r > 100 && r as u32 > 2 * (g as u32 + 1) && r as u32 > 2 * (b as u32 + 1) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn sprites_behind_a_collider_are_hidden_and_in_front_are_not() {
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter");
    // Behind the rock, seen from +z: hidden by it; without the solids, seen.
    let behind = draw(&gpu, -2.0, true);
    let behind_no_solids = draw(&gpu, -2.0, false);
    assert_eq!(
        red_in_the_middle(&behind),
        0,
        "sprites show through the rock"
    );
    assert!(
        red_in_the_middle(&behind_no_solids) > 50,
        "no sprites drawn at all"
    );
    // The rock itself is drawn: grey, lit, in the middle.
    let [r, g, b, _] = behind.pixel(48, 48);
    assert!(
        r > 40 && r.abs_diff(g) < 20 && g.abs_diff(b) < 30,
        "{:?}",
        (r, g, b)
    );
    // In front of the rock: drawn over it.
    let front = draw(&gpu, 1.5, true);
    assert!(
        red_in_the_middle(&front) > 50,
        "sprites in front are hidden"
    );
}

#[test]
fn a_size_beyond_the_device_is_a_clear_error() {
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter");
    let c = snowdrift::compile_str("depth.ron", &effect(0.0))
        .map_err(|_| "compiles")
        .expect("compiles")
        .compiled;
    let max = gpu.device.limits().max_texture_dimension_2d;
    let options = RenderOptions {
        width: max + 1,
        height: 8,
        ..Default::default()
    };
    let e = Renderer::new(&gpu, &c, options)
        .err()
        .expect("too wide")
        .to_string();
    assert!(
        e.starts_with("--size") && e.contains(&max.to_string()),
        "{e}"
    );
    let zero = RenderOptions {
        width: 0,
        ..Default::default()
    };
    let e = Renderer::new(&gpu, &c, zero)
        .err()
        .expect("zero")
        .to_string();
    assert!(e.contains("at least 1 pixel"), "{e}");
}
