//! Sprite textures (`texture: "file.png"` in `Sprites(..)`): a golden image
//! of a textured effect (`tests/in/textured_sprites.ron`, the shipped
//! `pipelines/textures/flake.png`), and the errors for a missing file or a
//! file that is not a PNG (at the string, `file:line:col`).
//!
//! The texture's origin: [`flake`] below draws it, and a test checks the
//! shipped file is that drawing.
//!
//! Update the golden image and the shipped texture after an intended
//! change (look at them first): `SNOWDRIFT_BLESS=1 cargo test --test
//! render_texture`.

mod common;

use std::path::PathBuf;

use common::gpu;
use glam::Vec3;
use snowdrift::render::{Camera, DrawPath, Image, RenderOptions, Renderer};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, SourceFile};

const TOLERANCE: u8 = 24;
const MAX_FRACTION: f64 = 0.01;

fn bless() -> bool {
    std::env::var_os("SNOWDRIFT_BLESS").is_some_and(|v| v != "0" && !v.is_empty())
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn compile_file(rel: &str) -> Compiled {
    let path = root().join(rel);
    let file = SourceFile::read(&path).expect("the effect file");
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn draw(compiled: &Compiled, path: DrawPath) -> Image {
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, compiled).expect("simulation");
    let (eye, target) = (Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 1.0, 0.0));
    sim.set_camera(eye);
    for _ in 0..60 {
        sim.step(compiled.time_step).expect("step");
    }
    let options = RenderOptions {
        width: 160,
        height: 90,
        ..Default::default()
    };
    let mut r = Renderer::with_path(gpu, compiled, options, path).expect("renderer");
    assert_eq!(
        r.path(common::one(compiled).name()),
        Some(DrawPath::Quads),
        "textured sprites are drawn as quads"
    );
    r.render(&mut sim, &Camera::look_at(eye, target, 160.0 / 90.0))
        .expect("render")
}

#[test]
fn a_textured_effect_matches_its_golden_image() {
    let compiled = compile_file("tests/in/textured_sprites.ron");
    let tex = common::one(&compiled)
        .ir
        .render
        .as_ref()
        .and_then(|r| r.texture.as_ref());
    assert!(tex.is_some_and(|t| t.name.ends_with("/pipelines/textures/flake.png")));
    // Additive, but textured: no splat path.
    assert!(DrawPath::Splat.resolve(common::one(&compiled)).is_err());
    let img = draw(&compiled, DrawPath::Auto);
    assert!(img.lit_pixels(8) > 200, "the picture is almost blank");
    let golden = root().join("tests/golden/textured_sprites.png");
    let out = root().join("target/render-golden/textured_sprites.png");
    std::fs::create_dir_all(out.parent().expect("a parent")).expect("dir");
    snowdrift::io::write_atomic(&out, &img.to_png().expect("png")).expect("write");
    if bless() {
        snowdrift::io::write_atomic(&golden, &img.to_png().expect("png")).expect("write");
        return;
    }
    let want = Image::from_png(&std::fs::read(&golden).expect("the golden image"))
        .expect("the golden image decodes");
    let d = img.compare(&want, TOLERANCE);
    assert!(
        d.is_some_and(|d| d.fraction <= MAX_FRACTION),
        "{d:?}; see {}",
        out.display()
    );
}

#[test]
fn the_texture_changes_the_picture() {
    // The same effect without `texture:` (the soft round mask) differs.
    let text = std::fs::read_to_string(root().join("tests/in/textured_sprites.ron"))
        .expect("the effect file");
    let plain = common::replace_once(
        &text,
        "texture: \"../../pipelines/textures/flake.png\",",
        "",
    );
    let file = SourceFile::new(
        root().join("tests/in/plain.ron").display().to_string(),
        plain,
    );
    let plain = snowdrift::compile(&file).expect("compiles").compiled;
    let a = draw(
        &compile_file("tests/in/textured_sprites.ron"),
        DrawPath::Quads,
    );
    let b = draw(&plain, DrawPath::Quads);
    let d = a.compare(&b, TOLERANCE).expect("same size");
    assert!(d.fraction > 0.01, "{d:?}");
}

fn error_for(texture: &str) -> String {
    let text = format!(
        "Effect(\n    name: \"t\",\n    capacity: 16,\n    nodes: {{ \"e\": Spawn(rate: 1.0, shape: Box(center: (0.0, 0.0, 0.0), half: (0.1, 0.1, 0.1)), init: {{ \"lifetime\": 1.0 }}) }},\n    update: [],\n    render: Sprites(\n        texture: \"{texture}\",\n    ),\n)\n"
    );
    let file = SourceFile::new(root().join("tests/in/t.ron").display().to_string(), text);
    match snowdrift::compile(&file) {
        Ok(_) => panic!("`texture: \"{texture}\"` compiled"),
        Err(d) => snowdrift::diag::render_all(&d, &file),
    }
}

#[test]
fn a_missing_texture_is_an_error_at_the_string() {
    let e = error_for("no_such_flake.png");
    assert!(e.contains("cannot read the sprite texture"), "{e}");
    assert!(e.contains("no_such_flake.png"), "{e}");
    // Line 7, at the string (column 18 is its opening quote).
    assert!(e.contains("t.ron:7:18"), "{e}");
    assert!(e.contains("relative to the effect file"), "{e}");
}

#[test]
fn a_texture_that_is_not_a_png_is_an_error() {
    // This very effect file is text, not a PNG.
    let e = error_for("textured_sprites.ron");
    assert!(e.contains("is not a PNG file"), "{e}");
    assert!(e.contains("t.ron:7:18"), "{e}");
}

/// `pipelines/textures/flake.png`: a 32x32 soft six-armed snowflake
/// (white, straight alpha). Deterministic.
fn flake() -> Image {
    use std::f32::consts::PI;
    const N: u32 = 32;
    let mut rgba = Vec::with_capacity((N * N * 4) as usize);
    for y in 0..N {
        for x in 0..N {
            // Pixel centre in -1..1.
            let px = (x as f32 + 0.5) / N as f32 * 2.0 - 1.0;
            let py = (y as f32 + 0.5) / N as f32 * 2.0 - 1.0;
            let r = (px * px + py * py).sqrt();
            // Distance to the nearest of six arms.
            let sector = PI / 3.0;
            let off = (py.atan2(px).rem_euclid(sector) - sector / 2.0).abs();
            let arm_dist = (sector / 2.0 - off) * r;
            let arm = (1.0 - arm_dist / 0.09).clamp(0.0, 1.0) * (1.0 - r).clamp(0.0, 1.0);
            // A soft core, so the flake still reads at a few pixels.
            let core = (1.0 - r / 0.45).clamp(0.0, 1.0);
            let a = (arm.max(core * core) * 1.2).min(1.0);
            rgba.extend_from_slice(&[255, 255, 255, (a * 255.0).round() as u8]);
        }
    }
    Image::new(N, N, rgba).expect("32x32")
}

#[test]
fn the_shipped_flake_is_the_drawing() {
    let path = root().join("pipelines/textures/flake.png");
    let drawn = flake();
    if bless() {
        snowdrift::io::write_atomic(&path, &drawn.to_png().expect("png")).expect("write");
        return;
    }
    let shipped = Image::from_png(&std::fs::read(&path).expect("the shipped flake"))
        .expect("the shipped flake decodes");
    assert_eq!((shipped.width, shipped.height), (32, 32));
    // Not blank: the drawing has a core and arms of every alpha.
    let alphas: std::collections::BTreeSet<u8> = drawn.rgba.chunks(4).map(|p| p[3]).collect();
    assert!(alphas.contains(&0) && alphas.contains(&255) && alphas.len() > 32);
    assert!(
        shipped.rgba == drawn.rgba,
        "{} is not what `flake()` draws; bless it after an intended change",
        path.display()
    );
}
