//! `blend: Alpha, order: Weighted`: weighted blended order-independent
//! transparency on the compute splat. One layer is exact (its composite is
//! the sorted quads' to within the fixed point); the picture does not
//! depend on the order the sprites are in (the same particles in other
//! slots draw the same bytes); snow drawn this way stays close to snow
//! drawn sorted, and the effect's sort is not needed.

mod common;

use common::{compile, gpu};
use glam::Vec3;
use snowdrift::Compiled;
use snowdrift::render::{Camera, DrawPath, Image, RenderOptions, Renderer};

fn draw(c: &Compiled, steps: u32, eye: Vec3, target: Vec3, path: DrawPath) -> Image {
    let mut sim = common::sim(c);
    sim.set_camera(eye);
    common::steps(&mut sim, steps, c.time_step);
    let options = RenderOptions {
        width: 160,
        height: 90,
        colliders: false,
        ..Default::default()
    };
    let mut r = Renderer::with_path(gpu(), c, options, path).expect("renderer");
    assert_eq!(
        r.path(common::one(c).name()),
        Some(path),
        "drawn by the path asked for"
    );
    let cam = Camera::look_at(eye, target, 160.0 / 90.0);
    r.render(&mut sim, &cam).expect("render")
}

/// Sprites on a wall at z = 0, `count` of them, `allocator` as given.
fn wall(order: &str, allocator: &str, count: u32, alpha: f32) -> Compiled {
    compile(&format!(
        r#"Effect(
    name: "wall",
    capacity: 4096,
    seed: 9,
    {allocator}
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: {count})],
            shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 0.6, 0.0)),
            init: {{ "lifetime": 100.0 }},
        ),
    }},
    render: Sprites(size: 0.05, color: (1.0, 0.4, 0.1, {alpha}), blend: Alpha{order}),
)"#
    ))
}

const EYE: Vec3 = Vec3::new(0.0, 0.0, 3.0);

#[test]
fn one_layer_of_weighted_sprites_is_the_quads_picture() {
    // Sparse sprites that hardly overlap: each pixel has one layer, where
    // the weighted average is that layer's colour and its coverage alpha.
    let sorted = draw(&wall("", "", 40, 0.6), 2, EYE, Vec3::ZERO, DrawPath::Quads);
    let weighted = draw(
        &wall(", order: Weighted", "", 40, 0.6),
        2,
        EYE,
        Vec3::ZERO,
        DrawPath::Splat,
    );
    assert!(sorted.lit_pixels(8) > 100, "the sprites are drawn");
    let d = weighted.compare(&sorted, 3).expect("same size");
    assert!(d.fraction < 0.02, "{d:?}");
}

#[test]
fn the_weighted_picture_does_not_depend_on_the_slots() {
    // The same particles, placed in slots by the CPU heap (in birth order)
    // and by the GPU free list (in thread order): integer sums, the same
    // bytes.
    let heap = draw(
        &wall(", order: Weighted", "", 3000, 0.3),
        3,
        EYE,
        Vec3::ZERO,
        DrawPath::Splat,
    );
    let free = draw(
        &wall(", order: Weighted", "allocator: GpuFreeList,", 3000, 0.3),
        3,
        EYE,
        Vec3::ZERO,
        DrawPath::Splat,
    );
    assert!(heap.lit_pixels(8) > 1000, "a dense wall");
    let d = heap.compare(&free, 0).expect("same size");
    assert_eq!(d.max, 0, "{d:?}");
}

#[test]
fn weighted_snow_stays_close_to_sorted_snow() {
    let root = env!("CARGO_MANIFEST_DIR");
    let read = |p: &str| std::fs::read_to_string(format!("{root}/{p}")).expect(p);
    let sorted = compile(&read("pipelines/snow.ron"));
    let weighted = compile(&read("benches/effects/snow_weighted.ron"));
    let (eye, target) = (Vec3::new(0.0, 4.5, 9.0), Vec3::new(0.0, 1.8, 0.0));
    let a = draw(&sorted, 150, eye, target, DrawPath::Quads);
    let b = draw(&weighted, 150, eye, target, DrawPath::Splat);
    let d = b.compare(&a, 24).expect("same size");
    eprintln!("weighted against sorted snow: {d:?}");
    assert!(d.fraction < 0.05, "{d:?}");
}

#[test]
fn a_weighted_effect_warns_that_its_sort_is_unused() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/snow.ron"))
        .expect("snow");
    let text = common::replace_once(&text, "blend: Alpha,", "blend: Alpha, order: Weighted,");
    let file = snowdrift::SourceFile::new("snow.ron", text);
    let out = snowdrift::compile_with(&file, &Default::default()).expect("compiles");
    let warnings = snowdrift::diag::render_all(&out.warnings, &file);
    assert!(warnings.contains("the sort is not used"), "{warnings}");
}
