//! Golden images: each shipped effect drawn at a fixed seed (the file's),
//! frame and camera, 160x90, compared with `tests/golden/<effect>.png`
//! with a tolerance (pixels whose largest channel differs by more than
//! [`TOLERANCE`], at most [`MAX_FRACTION`] of the pixels lit in either
//! picture, so a sparse effect cannot lose its sprites unseen), not bytes.
//!
//! On a mismatch the picture drawn and a diff image (differing pixels in
//! red) are written to `target/render-golden/`. After an intended change,
//! look at the new pictures and update them with
//!
//! ```text
//! SNOWDRIFT_BLESS=1 cargo test --test render_golden
//! ```

mod common;

use std::path::{Path, PathBuf};

use common::app::TestApp;
use common::gpu;
use glam::Vec3;
use snowdrift::render::{
    Camera, CameraMatrices, DrawPath, DrawPaths, EffectRenderer, EmbedOptions, Image,
    RenderOptions, Renderer,
};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, Overrides, SourceFile};

const WIDTH: u32 = 160;
const HEIGHT: u32 = 90;
/// Per channel, out of 255.
const TOLERANCE: u8 = 24;
/// Of the pixels lit in either picture (`Image::compare`), not of the frame.
const MAX_FRACTION: f64 = 0.01;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bless() -> bool {
    std::env::var_os("SNOWDRIFT_BLESS").is_some_and(|v| v != "0" && !v.is_empty())
}

fn compile(name: &str, overrides: &Overrides) -> Compiled {
    let rel = format!("pipelines/{name}.ron");
    let text = std::fs::read_to_string(root().join(&rel)).expect("the effect file");
    compile_text(rel, text, overrides)
}

fn compile_text(rel: String, text: String, overrides: &Overrides) -> Compiled {
    let file = SourceFile::new(rel, text);
    match snowdrift::compile_with(&file, overrides) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

/// Each shipped effect, its frame and its camera (eye, target).
fn scenes() -> Vec<(&'static str, u32, Vec3, Vec3)> {
    vec![
        (
            "fountain",
            90,
            Vec3::new(0.0, 2.5, 7.0),
            Vec3::new(0.0, 1.4, 0.0),
        ),
        (
            "snow",
            150,
            Vec3::new(0.0, 4.5, 9.0),
            Vec3::new(0.0, 1.8, 0.0),
        ),
        (
            "fireworks",
            150,
            Vec3::new(0.0, 5.0, 36.0),
            Vec3::new(0.0, 12.0, 0.0),
        ),
        (
            "sparks_stateless",
            60,
            Vec3::new(1.5, 1.5, 5.0),
            Vec3::new(1.5, 0.8, 0.0),
        ),
        (
            "comets",
            120,
            Vec3::new(0.0, 3.5, 11.0),
            Vec3::new(0.0, 2.5, 0.0),
        ),
        (
            "welding",
            120,
            Vec3::new(2.2, 1.8, 3.4),
            Vec3::new(0.0, 0.6, 0.0),
        ),
        (
            "smoke",
            240,
            Vec3::new(0.9, 1.6, 5.2),
            Vec3::new(1.0, 1.4, 0.0),
        ),
        (
            "sparks",
            90,
            Vec3::new(-0.9, 2.4, 4.4),
            Vec3::new(-0.2, 0.3, 0.2),
        ),
        (
            "statue_dust",
            180,
            Vec3::new(2.4, 2.6, 4.6),
            Vec3::new(-0.3, 1.2, 0.0),
        ),
        (
            "leaves",
            300,
            Vec3::new(2.4, 2.4, 4.4),
            Vec3::new(-0.1, 1.1, 0.0),
        ),
        (
            "flock",
            220,
            Vec3::new(2.6, 2.8, 5.0),
            Vec3::new(0.0, 1.4, 0.0),
        ),
        (
            "splash",
            300,
            Vec3::new(0.55, 0.5, 0.95),
            Vec3::new(0.0, 0.16, 0.0),
        ),
        (
            "statue_fountain",
            150,
            Vec3::new(2.4, 2.6, 4.6),
            Vec3::new(-0.3, 1.2, 0.0),
        ),
    ]
}

fn draw(compiled: &Compiled, steps: u32, eye: Vec3, target: Vec3) -> Image {
    draw_at(compiled, steps, eye, target, (WIDTH, HEIGHT))
}

fn draw_at(compiled: &Compiled, steps: u32, eye: Vec3, target: Vec3, size: (u32, u32)) -> Image {
    draw_by(compiled, steps, eye, target, size, DrawPath::Auto)
}

fn draw_by(
    compiled: &Compiled,
    steps: u32,
    eye: Vec3,
    target: Vec3,
    size: (u32, u32),
    path: DrawPath,
) -> Image {
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, compiled).expect("simulation");
    sim.set_camera(eye);
    for _ in 0..steps {
        sim.step(compiled.time_step).expect("step");
    }
    let options = RenderOptions {
        width: size.0,
        height: size.1,
        ..Default::default()
    };
    let mut r = Renderer::with_path(gpu, compiled, options, path).expect("renderer");
    let camera = Camera::look_at(eye, target, size.0 as f32 / size.1 as f32);
    r.render(&mut sim, &camera).expect("render")
}

fn write(path: &Path, img: &Image) {
    std::fs::create_dir_all(path.parent().expect("a parent")).expect("dir");
    snowdrift::io::write_atomic(path, &img.to_png().expect("png")).expect("write");
}

#[test]
fn every_shipped_effect_matches_its_golden_image() {
    let out = root().join("target/render-golden");
    let mut failures = Vec::new();
    for ((name, steps, eye, target), path) in scenes().into_iter().flat_map(|s| {
        [
            (s, DrawPath::Quads),
            (s, DrawPath::Splat),
            (s, DrawPath::Tiles),
        ]
    }) {
        let compiled = compile(name, &Overrides::default());
        if compiled.systems.iter().any(|s| path.resolve(s).is_err()) {
            // Alpha blending has no splat path, additive blending no tiles.
            continue;
        }
        // Every draw path must match the same golden image (blessed from
        // the quads).
        let img = draw_by(&compiled, steps, eye, target, (WIDTH, HEIGHT), path);
        let name = &*format!("{name}.{}", path.name());
        // Never bless a blank picture.
        assert!(
            img.lit_pixels(8) > 40,
            "{name}: the picture is almost blank"
        );
        let stem = name.split('.').next().unwrap_or(name);
        let golden = root().join(format!("tests/golden/{stem}.png"));
        if bless() {
            if path != DrawPath::Quads {
                continue;
            }
            write(&golden, &img);
            continue;
        }
        let bytes = std::fs::read(&golden).unwrap_or_else(|e| {
            panic!(
                "{}: {e}; create it with SNOWDRIFT_BLESS=1 cargo test --test render_golden",
                golden.display()
            )
        });
        let want = Image::from_png(&bytes).expect("the golden image decodes");
        // Every picture drawn is kept, to look at beside the golden one.
        write(&out.join(format!("{name}.png")), &img);
        let d = img.compare(&want, TOLERANCE);
        let ok = d.is_some_and(|d| d.fraction <= MAX_FRACTION);
        if !ok {
            write(&out.join(format!("{name}.png")), &img);
            if let Some(diff) = img.diff_image(&want, TOLERANCE) {
                write(&out.join(format!("{name}.diff.png")), &diff);
            }
            failures.push(format!(
                "{name}: {d:?} (at most {MAX_FRACTION} of the pixels may differ by more \
                 than {TOLERANCE}); see {}/{name}.png and {name}.diff.png",
                out.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The same frame drawn into a test app's own frame (`common::app`: its
/// HDR target, depth texture and pass) by `EffectRenderer`, colliders
/// included, every system by `path`.
fn draw_embedded(
    compiled: &Compiled,
    steps: u32,
    eye: Vec3,
    target: Vec3,
    path: DrawPath,
) -> Image {
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, compiled).expect("simulation");
    sim.set_camera(eye);
    for _ in 0..steps {
        sim.step(compiled.time_step).expect("step");
    }
    let app = TestApp::new(gpu, (WIDTH, HEIGHT), compiled.bloom);
    let options = EmbedOptions {
        paths: path.into(),
        colliders: true,
    };
    let mut effect =
        EffectRenderer::new(gpu, compiled, app.target(), &options).expect("effect renderer");
    let camera = Camera::look_at(eye, target, WIDTH as f32 / HEIGHT as f32);
    app.frame(gpu, &mut effect, &sim, &CameraMatrices::of(&camera), 1.0)
}

#[test]
fn every_shipped_effect_drawn_into_an_app_frame_matches_its_golden_image() {
    let out = root().join("target/render-golden");
    let mut failures = Vec::new();
    let mut drawn = Vec::new();
    for (name, steps, eye, target) in scenes() {
        let compiled = compile(name, &Overrides::default());
        for path in [DrawPath::Quads, DrawPath::Splat, DrawPath::Tiles] {
            if compiled.systems.iter().any(|s| path.resolve(s).is_err()) {
                continue;
            }
            let img = draw_embedded(&compiled, steps, eye, target, path);
            let name = format!("{name}.app.{}", path.name());
            let golden = root().join(format!(
                "tests/golden/{}.png",
                name.split('.').next().unwrap_or(&name)
            ));
            let want = Image::from_png(&std::fs::read(&golden).expect("the golden image"))
                .expect("the golden image decodes");
            let d = img.compare(&want, TOLERANCE);
            if !d.is_some_and(|d| d.fraction <= MAX_FRACTION) {
                write(&out.join(format!("{name}.png")), &img);
                failures.push(format!("{name}: {d:?}; see {}/{name}.png", out.display()));
            }
            drawn.push(name);
        }
    }
    // Every path was drawn into the app at least once.
    for path in ["quads", "splat", "tiles"] {
        assert!(
            drawn.iter().any(|n| n.ends_with(path)),
            "no effect drawn by {path}: {drawn:?}"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn several_systems_each_by_its_own_path_in_an_app_frame() {
    // The fireworks' stars by quads, every other system by the splat: the
    // same picture as the golden (additive: order-free).
    let (name, steps, eye, target) = scenes()
        .into_iter()
        .find(|s| s.0 == "fireworks")
        .expect("the fireworks' scene");
    let compiled = compile(name, &Overrides::default());
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, &compiled).expect("simulation");
    for _ in 0..steps {
        sim.step(compiled.time_step).expect("step");
    }
    let app = TestApp::new(gpu, (WIDTH, HEIGHT), compiled.bloom);
    let options = EmbedOptions {
        paths: DrawPaths::from(DrawPath::Splat).with("stars", DrawPath::Quads),
        colliders: true,
    };
    let mut effect =
        EffectRenderer::new(gpu, &compiled, app.target(), &options).expect("effect renderer");
    assert_eq!(
        effect.paths(),
        [
            ("rockets", DrawPath::Splat),
            ("exhaust", DrawPath::Splat),
            ("stars", DrawPath::Quads),
            ("crackle", DrawPath::Splat)
        ]
    );
    let camera = Camera::look_at(eye, target, WIDTH as f32 / HEIGHT as f32);
    let img = app.frame(gpu, &mut effect, &sim, &CameraMatrices::of(&camera), 1.0);
    let golden = root().join("tests/golden/fireworks.png");
    let want = Image::from_png(&std::fs::read(&golden).expect("golden")).expect("decodes");
    let d = img.compare(&want, TOLERANCE).expect("same size");
    assert!(d.fraction <= MAX_FRACTION, "{d:?}");
}

#[test]
fn the_comparison_sees_a_different_picture() {
    // The golden test can fail: a frame a second later is not the same
    // picture as the fountain's golden frame.
    let (name, steps, eye, target) = scenes()[0];
    let c = compile(name, &Overrides::default());
    let a = draw(&c, steps, eye, target);
    let b = draw(&c, steps + 60, eye, target);
    let d = a.compare(&b, TOLERANCE).expect("same size");
    assert!(d.fraction > MAX_FRACTION, "{d:?}");
}

#[test]
fn the_comparison_sees_a_sparse_picture_lose_sprites() {
    // The fireworks' golden frame is sparse (a few hundred lit pixels of
    // 14400). Without every third one of them it must not match, though
    // the pixels lost are under 1% of the frame.
    let golden = root().join("tests/golden/fireworks.png");
    let golden = Image::from_png(&std::fs::read(&golden).expect("the golden image"))
        .expect("the golden image decodes");
    let bg = golden.pixel(0, 0);
    let mut thinned = golden.clone();
    let mut lit = 0usize;
    for p in thinned.rgba.chunks_exact_mut(4) {
        if (0..3).any(|c| p[c].abs_diff(bg[c]) > TOLERANCE) {
            lit += 1;
            if lit.is_multiple_of(3) {
                p[..3].copy_from_slice(&bg[..3]);
            }
        }
    }
    let frame = (WIDTH * HEIGHT) as f64;
    let d = thinned.compare(&golden, TOLERANCE).expect("same size");
    assert!(
        d.pixels as f64 / frame <= MAX_FRACTION,
        "no longer sparse ({lit} lit pixels): this test needs a sparser picture"
    );
    assert!(
        d.fraction > MAX_FRACTION,
        "a third of the sprites lost and {d:?}"
    );
}

/// Averages `f`x`f` blocks: the stateless closed form and stepped
/// integration place a particle a fraction of a pixel apart.
fn downsample(img: &Image, f: u32) -> Image {
    let (w, h) = (img.width / f, img.height / f);
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0u32; 4];
            for dy in 0..f {
                for dx in 0..f {
                    let p = img.pixel(x * f + dx, y * f + dy);
                    for c in 0..4 {
                        sum[c] += p[c] as u32;
                    }
                }
            }
            rgba.extend(sum.map(|s| (s / (f * f)) as u8));
        }
    }
    Image::new(w, h, rgba).expect("sized")
}

/// Sum of |a - b| over the colour channels, over the sum of a's light
/// above the background.
fn relative_l1(a: &Image, b: &Image) -> f64 {
    let bg = a.pixel(0, 0);
    let (mut diff, mut light) = (0u64, 0u64);
    for (p, q) in a.rgba.chunks_exact(4).zip(b.rgba.chunks_exact(4)) {
        for c in 0..3 {
            diff += p[c].abs_diff(q[c]) as u64;
            light += p[c].saturating_sub(bg[c]) as u64;
        }
    }
    diff as f64 / light.max(1) as f64
}

#[test]
fn a_stateless_effect_and_the_same_forced_stateful_draw_the_same_picture() {
    let (name, steps, eye, target) = scenes()[3];
    let stateless = compile(name, &Overrides::default());
    assert!(common::one(&stateless).desc.is_stateless());
    // The GPU free list needs a pass of its own, so the effect is stepped.
    let stateful = compile(
        name,
        &Overrides {
            allocator: Some(snowdrift::effect::Allocator::GpuFreeList),
            ..Default::default()
        },
    );
    assert!(!common::one(&stateful).desc.is_stateless());
    // Sprites a few pixels wide (at 160x90 they are under a pixel, and
    // which pixel centres they cover is noise), compared in 8x8 blocks.
    let size = (640, 360);
    let a = draw_at(&stateless, steps, eye, target, size);
    let b = draw_at(&stateful, steps, eye, target, size);
    assert!(
        a.lit_pixels(8) > 100,
        "the stateless picture is almost blank"
    );
    let (sa, sb) = (downsample(&a, 8), downsample(&b, 8));
    let near = relative_l1(&sa, &sb);
    // Pictures of other moments, for scale: the tolerance below must tell
    // them apart from the same moment.
    let earlier = relative_l1(
        &sa,
        &downsample(&draw_at(&stateless, steps / 3, eye, target, size), 8),
    );
    let reseeded = relative_l1(
        &sa,
        &downsample(
            &draw_at(&stateless.clone().with_seed(99), steps, eye, target, size),
            8,
        ),
    );
    eprintln!(
        "relative L1 in 8x8 blocks: stateful {near:.3}, earlier frame {earlier:.3}, other seed {reseeded:.3}"
    );
    // Measured on lavapipe: 0.23 stateful, 0.48 earlier, 0.41 another seed.
    assert!(near <= 0.3, "stateless vs stateful differ by {near:.3}");
    assert!(
        earlier > 0.3 && earlier > near * 1.5,
        "earlier {earlier:.3} vs {near:.3}"
    );
}

#[test]
fn the_splat_and_the_quads_draw_the_same_picture_at_full_size() {
    // At 640x360 the fountain's sprites are about a pixel and a quarter in
    // radius: the splat's kernel at pixel centres must match the quads'.
    let (name, steps, eye, target) = scenes()[0];
    let c = compile(name, &Overrides::default());
    let size = (640, 360);
    let quads = draw_by(&c, steps, eye, target, size, DrawPath::Quads);
    let splat = draw_by(&c, steps, eye, target, size, DrawPath::Splat);
    let out = root().join("target/render-golden");
    write(&out.join("fountain.640.quads.png"), &quads);
    write(&out.join("fountain.640.splat.png"), &splat);
    assert!(
        quads.lit_pixels(8) > 400,
        "the quads picture is almost blank"
    );
    let d = splat.compare(&quads, TOLERANCE).expect("same size");
    assert!(d.fraction <= MAX_FRACTION, "{d:?}");
    // And the splat did draw: a picture without the sprites is far off.
    let bare = draw_by(&c, 0, eye, target, size, DrawPath::Splat);
    let far = bare.compare(&quads, TOLERANCE).expect("same size");
    assert!(far.fraction > MAX_FRACTION, "{far:?}");
}

#[test]
fn large_sprites_go_through_the_quads_of_the_splat_path() {
    // Close up and twice their size, the fountain's sprites are about 6 px
    // in radius at the jet (3 m away), 4 px at the far side of the splash
    // and over 10 px at the near side, so on both sides of 8 px:
    // some splatted, the rest drawn as quads from the splat's list.
    assert_eq!(
        snowdrift::codegen::wgsl::SPLAT_MAX_RADIUS_PX,
        8.0,
        "rescale this scene"
    );
    let (name, steps, _, target) = scenes()[0];
    let rel = format!("pipelines/{name}.ron");
    let text = std::fs::read_to_string(root().join(&rel)).expect("the effect file");
    assert!(
        text.contains("size: 0.02,"),
        "the fountain's sprite size changed"
    );
    let c = compile_text(
        rel,
        common::replace_once(&text, "size: 0.02,", "size: 0.04,"),
        &Overrides::default(),
    );
    let eye = Vec3::new(0.0, 1.6, 3.0);
    let size = (640, 360);
    let quads = draw_by(&c, steps, eye, target, size, DrawPath::Quads);
    let splat = draw_by(&c, steps, eye, target, size, DrawPath::Splat);
    let out = root().join("target/render-golden");
    write(&out.join("fountain.close.quads.png"), &quads);
    write(&out.join("fountain.close.splat.png"), &splat);
    assert!(
        quads.lit_pixels(8) > 1000,
        "the quads picture is almost blank"
    );
    let d = splat.compare(&quads, TOLERANCE).expect("same size");
    assert!(d.fraction <= MAX_FRACTION, "{d:?}");
}
