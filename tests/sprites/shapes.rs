//! Sprites beyond the round camera-facing disc: `orient: AlongVelocity`
//! (a streak along the screen-space velocity), `rotation` and a vec2
//! `size` (an oblong turned by its angle), `orient: Fixed(normal)` (seen
//! face on or edge on) and flipbooks (`frames`, `frame`, `blend_frames`:
//! frame k shows atlas cell k). Each is measured in the picture: the lit
//! pixels' principal axis and elongation, the centre pixel's colour.

use std::path::{Path, PathBuf};

use crate::common::gpu;
use crate::measure::{angle_between, principal_axis, quads_picture};
use glam::Vec3;
use snowdrift::render::{Image, RenderOptions};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, SourceFile};

const W: u32 = 160;
const H: u32 = 120;

/// One particle at (0, 1, 0) with `velocity`, never dying, no forces,
/// drawn by `render`.
fn one_sprite(velocity: &str, render: &str) -> String {
    format!(
        r#"Effect(
    name: "one",
    capacity: 64,
    seed: 1,
    params: {{ "k": F32(0.0) }},
    nodes: {{
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 1.0, 0.0)),
            init: {{ "velocity": {velocity}, "lifetime": 100.0 }},
        ),
        "expire": Kill(Age),
    }},
    update: ["expire"],
    integrate: SemiImplicitEuler,
    render: {render},
)"#
    )
}

fn compile_in(dir: &Path, text: &str) -> Compiled {
    let path = dir.join("effect.ron");
    std::fs::write(&path, text).expect("write the effect");
    let file = SourceFile::read(&path).expect("the effect file");
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowdrift-shapes-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// The sprite after one tiny step, seen from (0, 1, 4) looking at it
/// (right is +x, up is +y), `k` set first.
fn draw(compiled: &Compiled, k: f32) -> Image {
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, compiled).expect("simulation");
    sim.set_param("k", &[k]).expect("param k");
    let (eye, target) = (Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 1.0, 0.0));
    sim.set_camera(eye);
    sim.step(1e-4).expect("step");
    let options = RenderOptions {
        width: W,
        height: H,
        ..Default::default()
    };
    let what = "shaped sprites are drawn as quads";
    quads_picture(compiled, &mut sim, options, (eye, target), what)
}

#[test]
fn a_stretched_sprite_lies_along_its_screen_velocity() {
    let dir = temp_dir("stretch");
    // Velocity (1, 0.5, 0) is in the camera's plane: on screen it points
    // right and up at atan(0.5).
    for (velocity, expected) in [
        ("(1.0, 0.5, 0.0)", 0.5f64.atan()),
        ("(-0.3, 1.0, 2.0)", (1.0f64).atan2(-0.3)),
    ] {
        let text = one_sprite(
            velocity,
            r#"Sprites(size: 0.12, blend: Additive, orient: AlongVelocity(stretch: "4.0"))"#,
        );
        let img = draw(&compile_in(&dir, &text), 0.0);
        let (angle, elongation) = principal_axis(&img, 20);
        assert!(
            angle_between(angle, expected) < 3f64.to_radians(),
            "{velocity}: axis at {:.1} degrees, velocity at {:.1}",
            angle.to_degrees(),
            expected.to_degrees()
        );
        assert!(
            elongation > 3.0,
            "{velocity}: only {elongation:.2} times longer than wide"
        );
    }
    // Unstretched, the same sprite is round.
    let text = one_sprite(
        "(1.0, 0.5, 0.0)",
        r#"Sprites(size: 0.12, blend: Additive, orient: AlongVelocity(stretch: "1.0"))"#,
    );
    let (_, elongation) = principal_axis(&draw(&compile_in(&dir, &text), 0.0), 20);
    assert!(
        elongation < 1.15,
        "a stretch of 1 is round: {elongation:.2}"
    );
}

#[test]
fn rotation_turns_an_oblong_sprite() {
    let dir = temp_dir("rotation");
    for angle in [0.0f64, 0.7, -1.2] {
        let text = one_sprite(
            "(0.0, 0.0, 0.0)",
            &format!(r#"Sprites(size: (0.3, 0.06), blend: Additive, rotation: "{angle:?}")"#),
        );
        let (axis, elongation) = principal_axis(&draw(&compile_in(&dir, &text), 0.0), 20);
        assert!(
            angle_between(axis, angle) < 2f64.to_radians(),
            "rotation {angle}: axis at {:.1} degrees",
            axis.to_degrees()
        );
        assert!(
            elongation > 3.5,
            "half extents 0.3 by 0.06: {elongation:.2}"
        );
    }
}

#[test]
fn a_fixed_sprite_is_seen_face_on_or_edge_on() {
    let dir = temp_dir("fixed");
    let lit = |normal: &str| {
        let text = one_sprite(
            "(0.0, 0.0, 0.0)",
            &format!(r#"Sprites(size: 0.3, blend: Additive, orient: Fixed({normal}))"#),
        );
        draw(&compile_in(&dir, &text), 0.0).lit_pixels(8)
    };
    let facing = lit("(0.0, 0.0, 1.0)");
    let tilted = lit("(0.0, 0.70710678, 0.70710678)");
    let edge_on = lit("(1.0, 0.0, 0.0)");
    // A disc of about 11 px radius.
    assert!(facing > 300, "face on: {facing} pixels");
    // Tilted by 45 degrees: about cos(45) of the area.
    let ratio = tilted as f64 / facing as f64;
    assert!(
        (0.6..0.8).contains(&ratio),
        "tilted 45 degrees: {ratio:.2} of the area"
    );
    assert!(
        edge_on * 20 < facing,
        "edge on: {edge_on} pixels of {facing}"
    );
}

/// A 4 x 2 atlas of 8 px cells, each one flat colour (cell k at column
/// k % 4, row k / 4).
fn atlas(dir: &Path) -> [[u8; 3]; 8] {
    let colours: [[u8; 3]; 8] = std::array::from_fn(|k| {
        let k = k as u8;
        [
            20 + 30 * k,
            235 - 30 * k,
            if k.is_multiple_of(2) { 40 } else { 220 },
        ]
    });
    let (w, h) = (32u32, 16u32);
    let mut rgba = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let k = (y / 8 * 4 + x / 8) as usize;
            rgba.extend_from_slice(&colours[k]);
            rgba.push(255);
        }
    }
    let png = Image::new(w, h, rgba)
        .expect("atlas")
        .to_png()
        .expect("png");
    std::fs::write(dir.join("atlas.png"), png).expect("write the atlas");
    colours
}

fn centre(img: &Image) -> [f64; 3] {
    let p = img.pixel(W / 2, H / 2);
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

fn distance(a: [f64; 3], b: [u8; 3]) -> f64 {
    (0..3)
        .map(|i| (a[i] - b[i] as f64).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A still sprite showing cell `params.k` of the [`atlas`] (written into
/// a temporary folder `name`), cross-fading when `blend`.
fn flipbook(name: &str, blend: bool) -> (Compiled, [[u8; 3]; 8]) {
    let dir = temp_dir(name);
    let colours = atlas(&dir);
    let render = format!(
        r#"Sprites(size: 0.4, blend: Opaque, texture: "atlas.png", frames: (4, 2), frame: "params.k", blend_frames: {blend})"#
    );
    (
        compile_in(&dir, &one_sprite("(0.0, 0.0, 0.0)", &render)),
        colours,
    )
}

#[test]
fn flipbook_frame_k_shows_atlas_cell_k() {
    let (compiled, colours) = flipbook("flipbook", false);
    // Frame 8 and -1 wrap to cells 0 and 7.
    for (frame, cell) in [
        (0.0, 0),
        (1.0, 1),
        (3.0, 3),
        (4.0, 4),
        (6.5, 6),
        (7.0, 7),
        (8.0, 0),
        (-1.0, 7),
    ] {
        let got = centre(&draw(&compiled, frame));
        let nearest = (0..8)
            .min_by(|&a, &b| distance(got, colours[a]).total_cmp(&distance(got, colours[b])))
            .unwrap();
        assert_eq!(nearest, cell, "frame {frame}: centre {got:?}");
        assert!(
            distance(got, colours[cell]) < 12.0,
            "frame {frame}: {got:?} against {:?}",
            colours[cell]
        );
    }
}

#[test]
fn blended_frames_cross_fade_into_the_next_cell() {
    let (compiled, colours) = flipbook("blend", true);
    for (frame, a, b, t) in [
        (2.25f32, 2usize, 3usize, 0.25f64),
        (3.5, 3, 4, 0.5),
        (7.75, 7, 0, 0.75),
    ] {
        let got = centre(&draw(&compiled, frame));
        let want: [f64; 3] =
            std::array::from_fn(|i| colours[a][i] as f64 * (1.0 - t) + colours[b][i] as f64 * t);
        let off = (0..3)
            .map(|i| (got[i] - want[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(off < 6.0, "frame {frame}: {got:?}, expected {want:?}");
    }
}
