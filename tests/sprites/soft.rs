//! Soft sprites (`soft: d`): a sprite `z` in front of a wall adds
//! `min(z / d, 1)` of what the same sprite adds when it is not soft, by
//! every draw path (quads, the compute splat and its large quads, the tile
//! compositor in both forms), measured in linear light (the picture's
//! pixels through the tone curve's inverse) at the sprite's centre.

use crate::common::gpu;
use glam::Vec3;
use snowdrift::codegen::post::tone;
use snowdrift::render::{Camera, DrawPath, DrawPaths, Image, RenderOptions, Renderer, TileForm};
use snowdrift::runtime::Simulation;

const W: u32 = 160;
const H: u32 = 120;
/// The wall is the plane z = 0; the camera looks at it from z = 4.
const EYE: f32 = 4.0;

/// One sprite at (x, 0, z) in front of the wall, drawn by `render`.
fn effect(x: f32, z: f32, render: &str) -> String {
    format!(
        r#"Effect(
    name: "soft",
    capacity: 16,
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point(({x:?}, 0.0, {z:?})),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0 }},
        ),
        "wall": Collide(shape: Plane(normal: (0.0, 0.0, 1.0), offset: 0.0)),
        "expire": Kill(Age),
    }},
    update: ["wall", "expire"],
    sort: Full,
    render: {render},
)"#
    )
}

/// The picture of `text` by `path` (the tiles in `form`), after one step.
fn draw(text: &str, path: DrawPath, form: TileForm, colliders: bool) -> Image {
    let compiled = crate::common::compile(text);
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, &compiled).expect("simulation");
    let (eye, target) = (Vec3::new(0.0, 0.0, EYE), Vec3::ZERO);
    sim.set_camera(eye);
    sim.step(1e-3).expect("step");
    let options = RenderOptions {
        width: W,
        height: H,
        background: [0.0; 3],
        colliders,
    };
    let paths = DrawPaths::from(path).with_tile_form(form);
    let mut r = Renderer::with_path(gpu, &compiled, options, paths).expect("renderer");
    r.render(&mut sim, &Camera::look_at(eye, target, W as f32 / H as f32))
        .expect("render")
}

/// The linear light of an 8-bit channel: the tone curve inverted.
fn linear(v: u8) -> f64 {
    let want = v as f32 / 255.0;
    let (mut lo, mut hi) = (0.0f32, 64.0f32);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if tone(mid) < want {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi) as f64
}

/// The centre's light, red channel, linear.
fn centre(img: &Image) -> f64 {
    // Average the four pixels round the centre (the sprite sits on their
    // shared corner).
    let (x, y) = (W / 2, H / 2);
    [(x - 1, y - 1), (x, y - 1), (x - 1, y), (x, y)]
        .iter()
        .map(|&(x, y)| linear(img.pixel(x, y)[0]))
        .sum::<f64>()
        / 4.0
}

#[test]
fn soft_sprites_fade_by_their_distance_to_the_wall() {
    let soft = 0.4f32;
    // Large sprites (about 29 px of radius) for the quads and the splat's
    // large quads; small ones (about 6 px) for the splat and the tiles.
    let cases = [
        // (Colours that keep the sum below 1, where the tone curve is
        // steep enough for 8 bits to resolve it.)
        ("quads", DrawPath::Quads, TileForm::Auto, "Additive", 0.4),
        (
            "large quads",
            DrawPath::Splat,
            TileForm::Auto,
            "Additive",
            0.4,
        ),
        ("splat", DrawPath::Splat, TileForm::Auto, "Additive", 0.08),
        (
            "staged tiles",
            DrawPath::Tiles,
            TileForm::Staged,
            "Alpha",
            0.08,
        ),
        (
            "direct tiles",
            DrawPath::Tiles,
            TileForm::Direct,
            "Alpha",
            0.08,
        ),
    ];
    for (name, path, form, blend, size) in cases {
        let c = if blend == "Alpha" { 0.9 } else { 0.5 };
        let render = |soft: Option<f32>| {
            let soft = soft.map_or(String::new(), |d| format!(", soft: {d:?}"));
            format!(
                r#"Sprites(size: {size:?}, color: "vec4({c:?}, {c:?}, {c:?}, 0.8)", blend: {blend}{soft})"#
            )
        };
        // The wall alone: the sprite behind the camera.
        let wall = centre(&draw(
            &effect(0.0, 2.0 * EYE, &render(None)),
            path,
            form,
            true,
        ));
        for z in [0.05f32, 0.15, 0.3, 0.6] {
            let hard = centre(&draw(&effect(0.0, z, &render(None)), path, form, true)) - wall;
            let faded = centre(&draw(
                &effect(0.0, z, &render(Some(soft))),
                path,
                form,
                true,
            )) - wall;
            assert!(
                hard.abs() > 0.05,
                "{name}: the sprite adds nothing ({hard})"
            );
            let want = (z / soft).min(1.0) as f64;
            let got = faded / hard;
            assert!(
                (got - want).abs() < 0.02,
                "{name}: a sprite {z} in front of the wall keeps {got:.3} of its light; \
                 min(z / soft, 1) is {want:.3}"
            );
        }
    }
}

#[test]
fn without_a_scene_soft_sprites_do_not_fade() {
    // No colliders drawn: nothing behind the sprite, which stays whole.
    let text = |soft: &str| {
        effect(
            0.0,
            0.05,
            &format!(
                r#"Sprites(size: 0.4, color: "vec4(0.9, 0.9, 0.9, 0.8)", blend: Additive{soft})"#
            ),
        )
    };
    for path in [DrawPath::Quads, DrawPath::Splat] {
        let hard = centre(&draw(&text(""), path, TileForm::Auto, false));
        let soft = centre(&draw(&text(", soft: 0.4"), path, TileForm::Auto, false));
        assert!(hard > 0.05, "{path:?}: the sprite is not drawn");
        assert!(
            (soft / hard - 1.0).abs() < 0.02,
            "{path:?}: with nothing behind it, a soft sprite keeps {:.3} of its light",
            soft / hard
        );
    }
}
