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
    assert!(is_solid(&behind, 48, 48), "{:?}", behind.pixel(48, 48));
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
    let max = gpu.device().limits().max_texture_dimension_2d;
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

/// Whether pixel (x, y) shows the lit grey solid (not the dark background
/// or a red sprite).
fn is_solid(img: &Image, x: u32, y: u32) -> bool {
    let [r, g, b, _] = img.pixel(x, y);
    r > 40 && r.abs_diff(g) < 20 && g.abs_diff(b) < 30
}

/// The x of the middle of the pixels in row `y` that show the solid, or
/// `None` when the row has none.
fn solid_middle(img: &Image, y: u32) -> Option<f32> {
    let xs: Vec<u32> = (0..img.width).filter(|&x| is_solid(img, x, y)).collect();
    (!xs.is_empty()).then(|| xs.iter().sum::<u32>() as f32 / xs.len() as f32)
}

/// A few sprites above collider node `collider` (RON, named by `name` in
/// `update`), one step taken, and a 96x96 renderer for it.
fn collider_scene(gpu: &Gpu, name: &str, collider: &str) -> (Simulation, Renderer) {
    let text = format!(
        r#"Effect(
    name: "colliders",
    capacity: 64,
    nodes: {{
        "dust": Spawn(
            bursts: [Burst(at: 0.0, count: 8)],
            shape: Point((0.0, 3.0, 0.0)),
            init: {{ "lifetime": 100.0 }},
        ),
        "{name}": {collider},
    }},
    update: ["{name}"],
    render: Sprites(size: 0.01, color: (1.0, 0.0, 0.0, 1.0), blend: Additive),
)"#
    );
    let c = match snowdrift::compile_str("colliders.ron", &text) {
        Ok(c) => c.compiled,
        Err((f, d)) => panic!("{}", snowdrift::diag::render_all(&d, &f)),
    };
    let mut sim = Simulation::new(gpu, &c).expect("simulation");
    sim.step(1.0 / 60.0).expect("step");
    let options = RenderOptions {
        width: 96,
        height: 96,
        ..Default::default()
    };
    let r = Renderer::new(gpu, &c, options).expect("renderer");
    (sim, r)
}

/// A collider the app moves (`movable: true`, `set_collider_transform`) is
/// drawn where it is now, not where the file put it.
#[test]
fn a_moved_collider_is_drawn_where_it_is() {
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter");
    let block =
        "Collide(shape: Box(center: (0.0, 1.0, 0.0), half: (0.4, 0.4, 0.4)), movable: true)";
    let (mut sim, mut r) = collider_scene(&gpu, "block", block);
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), 1.0);
    let before = r.render(&mut sim, &cam).expect("render");
    let at_rest = solid_middle(&before, 48).expect("the box is drawn");
    assert!((at_rest - 48.0).abs() < 3.0, "the box at x = {at_rest}");
    // One unit to the right (the camera sees about 4.1 units across at the
    // box's distance, 96 pixels: about 23 pixels).
    sim.set_collider_transform("block", glam::Mat4::from_translation(Vec3::X))
        .expect("a movable collider");
    sim.step(1.0 / 60.0).expect("step");
    let after = r.render(&mut sim, &cam).expect("render");
    let moved = solid_middle(&after, 48).expect("the moved box is drawn");
    assert!(
        (moved - at_rest - 23.2).abs() < 3.0,
        "moved from x = {at_rest} to {moved}"
    );
    // Where it was (inside the old box, outside the new one) the box was
    // drawn before and is not now.
    let x = at_rest.round() as u32 - 5;
    assert!(is_solid(&before, x, 48), "the box did not cover x = {x}");
    assert!(
        !is_solid(&after, x, 48),
        "the box is still drawn at x = {x}"
    );
}

/// A mesh collider rebaked with new vertices (`Simulation::rebake`) is
/// drawn with them: a sphere halved is drawn half as wide.
#[test]
fn a_rebaked_mesh_is_drawn_with_its_new_vertices() {
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter");
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/sphere.obj");
    let ball = format!("Collide(shape: Mesh(file: \"{file}\"))");
    let (mut sim, mut r) = collider_scene(&gpu, "ball", &ball);
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 1.0);
    let width = |img: &Image| (0..img.width).filter(|&x| is_solid(img, x, 48)).count();
    let before = width(&r.render(&mut sim, &cam).expect("render"));
    let sphere = snowdrift::mesh::load(std::path::Path::new(file), &Default::default())
        .expect("the shipped sphere")
        .mesh;
    let halved: Vec<Vec3> = sphere.positions.iter().map(|p| *p * 0.5).collect();
    sim.rebake("ball", &halved).expect("rebake");
    sim.step(1.0 / 60.0).expect("step");
    let after = width(&r.render(&mut sim, &cam).expect("render"));
    // Radius 1 at distance 5 spans about a fifth of the view, radius 0.5
    // half that.
    assert!(before > 15, "the sphere is {before} pixels wide");
    let ratio = after as f32 / before as f32;
    assert!((ratio - 0.5).abs() < 0.1, "{before} -> {after} pixels wide");
}
