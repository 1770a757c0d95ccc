//! The tile compositor (`DrawPath::Tiles`, ordered `blend: Alpha`): each
//! picture is held against the sorted quads' picture of the same
//! simulation state, and the compositor's own counts (`tile_stats`) say the
//! tiles drew it (or, for a large sprite, that the frame fell back to the
//! quads).
//!
//! - Exact order: with `sort: Full`, overlapping coloured layers whose
//!   composite is right only back to front (drawn in slot order it is far
//!   off); front to back with early termination is the quads' back to
//!   front "over" to within one 8-bit step.
//! - A list far longer than a batch (one tile holding thousands of
//!   sprites) still draws the quads' picture.
//! - A visible sprite larger than the compositor's radius: the frame is the
//!   quads' own, byte for byte.
//! - Snow and the paper's configuration B at their golden frame and camera:
//!   within the golden tolerance over the lit pixels.
//!
//! - A sprite's colour packed into its record (`pack_paint`, run on the
//!   GPU against its unpacking) is back to within 1/65534 of its largest
//!   channel, HDR and negative colours included; its depth key exactly.
//!
//! Every test of the tiles runs each composite form (`TileForm::Staged`,
//! batches in workgroup memory; `TileForm::Direct`, one invocation walking
//! each tile's list), and the two forms' pictures are the same.
//!
//! Pictures are written to `target/render-tiles/` to look at.

mod common;

use common::{compile, gpu};
use glam::Vec3;
use snowdrift::render::{
    Camera, DrawPath, DrawPaths, Image, RenderOptions, Renderer, TileForm, TileStats,
};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, SourceFile};

fn write(name: &str, img: &Image) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/render-tiles");
    std::fs::create_dir_all(&dir).expect("dir");
    snowdrift::io::write_atomic(&dir.join(name), &img.to_png().expect("png")).expect("write");
}

/// The simulation after `steps` steps, seen from `eye`.
fn simulate(c: &Compiled, steps: u32, eye: Vec3) -> Simulation {
    let mut sim = common::sim(c);
    sim.set_camera(eye);
    common::steps(&mut sim, steps, c.time_step);
    sim
}

/// The tiles' composite forms, each test runs both.
const FORMS: [TileForm; 2] = [TileForm::Staged, TileForm::Direct];

/// The same state drawn by `path` (the tiles in the form `run` picks); with
/// the tiles, their counts.
fn draw(
    c: &Compiled,
    sim: &mut Simulation,
    view: (Vec3, Vec3),
    size: (u32, u32),
    colliders: bool,
    path: DrawPath,
) -> (Image, Option<TileStats>) {
    draw_form(c, sim, view, size, colliders, path, TileForm::Auto)
}

/// The state drawn by the tiles in `form`, with their counts.
fn tiles(
    c: &Compiled,
    sim: &mut Simulation,
    view: (Vec3, Vec3),
    size: (u32, u32),
    colliders: bool,
    form: TileForm,
) -> (Image, TileStats) {
    let (img, stats) = draw_form(c, sim, view, size, colliders, DrawPath::Tiles, form);
    let stats = stats.expect("the tiles' counts");
    assert_eq!(stats.form, form, "composited in the form asked for");
    (img, stats)
}

fn draw_form(
    c: &Compiled,
    sim: &mut Simulation,
    (eye, target): (Vec3, Vec3),
    size: (u32, u32),
    colliders: bool,
    path: DrawPath,
    form: TileForm,
) -> (Image, Option<TileStats>) {
    let options = RenderOptions {
        width: size.0,
        height: size.1,
        background: [0.02, 0.02, 0.04],
        colliders,
    };
    let paths = DrawPaths::from(path).with_tile_form(form);
    let mut r = Renderer::with_path(gpu(), c, options, paths).expect("renderer");
    assert_eq!(
        r.path(common::one(c).name()),
        Some(path),
        "drawn by the path asked for"
    );
    let cam = Camera::look_at(eye, target, size.0 as f32 / size.1 as f32);
    let img = r.render(sim, &cam).expect("render");
    let stats = r
        .tile_stats(common::one(c).name())
        .map(|s| s.expect("tile stats"));
    (img, stats)
}

/// Six overlapping sprites, one per layer from z = 1 (near, born first)
/// to z = -1 (far, born last), each its own colour, `sort` as given.
fn layers(sort: &str, size: f32) -> Compiled {
    let colours = [
        (1.0, 0.1, 0.1),
        (0.1, 1.0, 0.1),
        (0.1, 0.2, 1.0),
        (1.0, 1.0, 0.1),
        (0.1, 1.0, 1.0),
        (1.0, 0.2, 1.0),
    ];
    let nodes: String = colours
        .iter()
        .enumerate()
        .map(|(i, (r, g, b))| {
            let z = 1.0 - 0.4 * i as f32;
            let x = -0.25 + 0.1 * i as f32;
            format!(
                r#"        "layer{i}": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point(({x}, 0.0, {z})),
            init: {{ "velocity": (0.0, 0.0, 0.0), "lifetime": 100.0, "tint": ({r}, {g}, {b}, 0.7) }},
        ),
"#
            )
        })
        .collect();
    compile(&format!(
        r#"Effect(
    name: "layers",
    capacity: 64,
    seed: 1,
    attributes: {{ "tint": Vec4 }},
    nodes: {{
{nodes}    }},
    update: [],
    {sort}
    render: Sprites(size: {size}, color: Attr("tint"), blend: Alpha),
)"#
    ))
}

const EYE: Vec3 = Vec3::new(0.0, 0.0, 5.0);

#[test]
fn sorted_layers_are_the_quads_picture_within_one_step() {
    let c = layers("sort: Full,", 0.25);
    let mut sim = simulate(&c, 3, EYE);
    let view = (EYE, Vec3::ZERO);
    let (quads, _) = draw(&c, &mut sim, view, (96, 96), false, DrawPath::Quads);
    write("layers.quads.png", &quads);
    assert!(quads.lit_pixels(8) > 200, "the layers are drawn");
    for form in FORMS {
        let (tiles, stats) = tiles(&c, &mut sim, view, (96, 96), false, form);
        write(&format!("layers.tiles-{}.png", form.name()), &tiles);
        assert!(!stats.fell_back(), "the tiles drew it: {stats:?}");
        assert!(
            stats.longest >= 4,
            "the layers overlap in a tile: {stats:?}"
        );
        let d = tiles.compare(&quads, 1).expect("same size");
        assert_eq!(
            d.pixels, 0,
            "{form:?}: within one 8-bit step of the quads: {d:?}"
        );
    }

    // The test can fail: the same layers in slot order (near first) are a
    // different picture.
    let unsorted = layers("", 0.25);
    let mut sim = simulate(&unsorted, 3, EYE);
    let (slot_order, _) = draw(&unsorted, &mut sim, view, (96, 96), false, DrawPath::Quads);
    write("layers.slot_order.png", &slot_order);
    let d = slot_order.compare(&quads, 24).expect("same size");
    assert!(d.fraction > 0.2, "order matters in this scene: {d:?}");
}

#[test]
fn the_direct_forms_tiles_grow_on_a_large_target() {
    // 4x4 tiles at 640x360 (14400 tiles, 72 runs of the histogram); at
    // 1280x720 that would leave 18 runs, so the tiles are 8x8 there, and
    // the picture is still the quads' (small layers: at most 6.5 px of
    // radius at 1280x720).
    let c = layers("sort: Full,", 0.03);
    let mut sim = simulate(&c, 3, EYE);
    let view = (EYE, Vec3::ZERO);
    let (_, small) = tiles(&c, &mut sim, view, (640, 360), false, TileForm::Direct);
    assert_eq!(small.tiles, (160, 90), "{small:?}");
    let (quads, _) = draw(&c, &mut sim, view, (1280, 720), false, DrawPath::Quads);
    let (large, stats) = tiles(&c, &mut sim, view, (1280, 720), false, TileForm::Direct);
    assert_eq!(stats.tiles, (160, 90), "8x8 tiles: {stats:?}");
    assert!(!stats.fell_back(), "{stats:?}");
    let d = large.compare(&quads, 1).expect("same size");
    assert_eq!(d.pixels, 0, "{d:?}");
}

#[test]
fn unsorted_layers_follow_the_slots_as_the_quads_do() {
    // No sort: the tiles composite in slot order (a later slot in front),
    // as the quads draw.
    let c = layers("", 0.25);
    let mut sim = simulate(&c, 3, EYE);
    let view = (EYE, Vec3::ZERO);
    let (quads, _) = draw(&c, &mut sim, view, (96, 96), false, DrawPath::Quads);
    for form in FORMS {
        let (tiles, stats) = tiles(&c, &mut sim, view, (96, 96), false, form);
        assert!(!stats.fell_back(), "{stats:?}");
        let d = tiles.compare(&quads, 1).expect("same size");
        assert_eq!(d.pixels, 0, "{form:?}: {d:?}");
    }
}

#[test]
fn a_tile_listing_thousands_of_sprites_draws_the_quads_picture() {
    // 20000 faint sprites in a small box: a few tiles list thousands each,
    // far more than one batch of the workgroup, and early termination stops
    // the pixels the cloud covers fully.
    let c = compile(
        r#"Effect(
    name: "cloud",
    capacity: 32768,
    seed: 3,
    attributes: { "tint": Vec4 },
    nodes: {
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: 20000)],
            shape: Box(center: (0.0, 0.0, 0.0), half: (0.15, 0.15, 0.3)),
            init: { "lifetime": 100.0,
                    "tint": "vec4(0.4 + 0.6 * rand(), 0.3 + 0.5 * rand(), 0.2 + 0.8 * rand(), 0.05 + 0.3 * rand())" },
        ),
    },
    sort: Full,
    render: Sprites(size: 0.02, color: Attr("tint"), blend: Alpha),
)"#,
    );
    let mut sim = simulate(&c, 2, EYE);
    let view = (EYE, Vec3::ZERO);
    let (quads, _) = draw(&c, &mut sim, view, (128, 128), false, DrawPath::Quads);
    write("cloud.quads.png", &quads);
    let mut pictures = Vec::new();
    for form in FORMS {
        let (tiles, stats) = tiles(&c, &mut sim, view, (128, 128), false, form);
        write(&format!("cloud.tiles-{}.png", form.name()), &tiles);
        assert!(!stats.fell_back(), "{stats:?}");
        assert!(stats.longest > 2000, "a tile lists thousands: {stats:?}");
        assert!(stats.pairs >= 20000, "{stats:?}");
        let d = tiles.compare(&quads, 1).expect("same size");
        eprintln!("cloud: {stats:?}, {d:?}");
        assert!(d.fraction < 0.01 && d.max <= 3, "{form:?}: {d:?}");
        pictures.push(tiles);
    }
    // The two forms composite the same sprites in the same order with the
    // same arithmetic.
    let d = pictures[0].compare(&pictures[1], 0).expect("same size");
    assert_eq!(d.pixels, 0, "staged and direct: {d:?}");
}

#[test]
fn more_pairs_than_the_pair_buffer_holds_draw_the_frame_by_the_quads() {
    // Sprites of nearly the compositor's largest radius, each covering up
    // to 36 of the direct form's small tiles: far more pairs than the
    // buffer's room per slot, so the frame is the sorted quads' own.
    let c = compile(
        r#"Effect(
    name: "big",
    capacity: 256,
    seed: 5,
    attributes: { "tint": Vec4 },
    nodes: {
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: 256)],
            shape: Box(center: (0.0, 0.0, 0.0), half: (0.6, 0.6, 0.1)),
            init: { "lifetime": 100.0, "tint": "vec4(rand(), 0.5, 1.0 - rand(), 0.5)" },
        ),
    },
    sort: Full,
    render: Sprites(size: 0.24, color: Attr("tint"), blend: Alpha),
)"#,
    );
    let mut sim = simulate(&c, 2, EYE);
    let view = (EYE, Vec3::ZERO);
    let (quads, _) = draw(&c, &mut sim, view, (128, 128), false, DrawPath::Quads);
    let (direct, stats) = tiles(&c, &mut sim, view, (128, 128), false, TileForm::Direct);
    assert_eq!(stats.large, 0, "no sprite is too large: {stats:?}");
    assert!(stats.overflow && stats.fell_back(), "{stats:?}");
    let d = direct.compare(&quads, 0).expect("same size");
    assert_eq!(d.max, 0, "{d:?}");
    // The staged form's tiles fit the same sprites in its room.
    let (staged, stats) = tiles(&c, &mut sim, view, (128, 128), false, TileForm::Staged);
    assert!(!stats.fell_back(), "{stats:?}");
    let d = staged.compare(&quads, 1).expect("same size");
    assert!(d.fraction < 0.01, "{d:?}");
}

#[test]
fn a_sprite_too_large_for_the_tiles_draws_the_frame_by_the_quads() {
    // The layers close up: their radius is far over the compositor's 8 px,
    // so the frame is the sorted quads' own.
    let c = layers("sort: Full,", 1.5);
    let mut sim = simulate(&c, 3, EYE);
    let view = (EYE, Vec3::ZERO);
    let (quads, _) = draw(&c, &mut sim, view, (96, 96), false, DrawPath::Quads);
    for form in FORMS {
        let (tiles, stats) = tiles(&c, &mut sim, view, (96, 96), false, form);
        assert!(stats.fell_back() && stats.large > 0, "{stats:?}");
        let d = tiles.compare(&quads, 0).expect("same size");
        assert_eq!(d.max, 0, "{form:?}: {d:?}");
    }
}

/// Golden tolerance (`tests/render_golden.rs`): per channel, of 255, and
/// the fraction of the lit pixels that may differ by more.
const TOLERANCE: u8 = 24;
const MAX_FRACTION: f64 = 0.01;

fn effect_file(rel: &str) -> Compiled {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join(rel)).expect(rel);
    let file = SourceFile::new(rel, text);
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn golden_pair(rel: &str, name: &str, steps: u32, eye: Vec3, target: Vec3) {
    let c = effect_file(rel);
    assert_eq!(
        DrawPath::Auto.resolve(common::one(&c)).expect("a path"),
        DrawPath::Tiles,
        "`run` draws {name} by the tiles"
    );
    let mut sim = simulate(&c, steps, eye);
    let (quads, _) = draw(
        &c,
        &mut sim,
        (eye, target),
        (160, 90),
        true,
        DrawPath::Quads,
    );
    write(&format!("{name}.quads.png"), &quads);
    assert!(
        quads.lit_pixels(8) > 40,
        "{name}: the picture is almost blank"
    );
    for form in FORMS {
        let (tiles, stats) = tiles(&c, &mut sim, (eye, target), (160, 90), true, form);
        write(&format!("{name}.tiles-{}.png", form.name()), &tiles);
        assert!(!stats.fell_back(), "{name}: {stats:?}");
        let d = tiles.compare(&quads, TOLERANCE).expect("same size");
        let exact = tiles.compare(&quads, 1).expect("same size");
        eprintln!("{name}: {stats:?}; tolerance {TOLERANCE}: {d:?}; one step: {exact:?}");
        assert!(d.fraction <= MAX_FRACTION, "{name} {form:?}: {d:?}");
    }
}

#[test]
fn snow_by_the_tiles_is_the_quads_picture() {
    golden_pair(
        "pipelines/snow.ron",
        "snow",
        150,
        Vec3::new(0.0, 4.5, 9.0),
        Vec3::new(0.0, 1.8, 0.0),
    );
}

#[test]
fn paper_b_by_the_tiles_is_the_quads_picture() {
    golden_pair(
        "benches/effects/paper_b.ron",
        "paper_b",
        120,
        Vec3::new(0.0, 2.0, 5.0),
        Vec3::new(0.0, 1.0, 0.0),
    );
}

/// Packs and unpacks each colour of `colours` with the record's paint
/// functions on the GPU: the colours and depth keys it gives back.
fn paint_round_trip(colours: &[[f32; 4]]) -> (Vec<[f32; 4]>, Vec<f32>) {
    use wgpu::util::DeviceExt;
    let kernel = format!(
        "{}\n{}\n{}",
        snowdrift::codegen::wgsl::TILE_PAINT_PACK_WGSL,
        snowdrift::codegen::wgsl::TILE_PAINT_UNPACK_WGSL,
        r#"
@group(0) @binding(0) var<storage, read> colours: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> back: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&colours) { return; }
    let q = pack_paint(colours[i], f32(i) * 0.001);
    back[2u * i] = paint_color(q);
    back[2u * i + 1u] = vec4<f32>(bitcast<f32>(q.w), 0.0, 0.0, 0.0);
}
"#
    );
    let gpu = gpu();
    let module = common::kernel::module(gpu, "paint test", &kernel);
    let input = gpu
        .device()
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(colours),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let bytes = (colours.len() * 32) as u64;
    let back = common::kernel::output(gpu, bytes);
    common::kernel::dispatch(
        gpu,
        &module,
        vec![input.as_entire_binding(), back.as_entire_binding()],
        (colours.len() as u32).div_ceil(64),
    );
    let out: Vec<[f32; 4]> = common::kernel::read(gpu, &back, bytes);
    let colours = out.iter().step_by(2).copied().collect();
    let depths = out.iter().skip(1).step_by(2).map(|d| d[0]).collect();
    (colours, depths)
}

#[test]
fn the_paint_keeps_a_colour_within_its_bound() {
    let mut rng = common::rng::Rng::new(0x7a1e_5eed);
    // Colours up to 1, HDR ones up to 100 and past, negative channels, one
    // channel far below the others, and the edge cases.
    let mut colours: Vec<[f32; 4]> = (0..40_000)
        .map(|i| {
            let scale = [1.0, 100.0, 4000.0, 1e-3][i % 4];
            let u = rng.unit();
            let c = [
                u[0] as f32,
                u[1] as f32,
                u[2] as f32,
                (u[0] * u[1]).abs() as f32,
            ];
            c.map(|v| v * scale)
        })
        .collect();
    colours.extend([
        [0.0; 4],
        [1.0, 1.0, 1.0, 1.0],
        [0.9, 0.0, 1e-9, 0.5],
        [-2.0, 0.5, 0.25, 1.0],
        [f32::NAN, 0.5, 0.5, 0.5],
        [f32::INFINITY, 0.5, 0.5, 0.5],
    ]);
    let (back, depths) = paint_round_trip(&colours);
    let mut worst = 0.0f64;
    for (i, (c, b)) in colours.iter().zip(&back).enumerate() {
        let m = c.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        if c.iter().any(|v| !v.is_finite()) {
            // Whatever it becomes, no NaN or infinity reaches the composite.
            assert!(
                b.iter().all(|v| v.is_finite()),
                "colour {c:?} came back {b:?}"
            );
            continue;
        }
        for (v, w) in c.iter().zip(b) {
            let err = (*v as f64 - *w as f64).abs();
            // The fractions' rounding, and f32 arithmetic around it.
            let bound = m as f64 / 65534.0 * (1.0 + 1e-5) + m as f64 * 1e-7;
            assert!(
                err <= bound,
                "colour {i} {c:?} came back {b:?}: {err} past {bound}"
            );
            if m > 0.0 {
                worst = worst.max(err / m as f64);
            }
        }
        assert_eq!(depths[i], i as f32 * 0.001, "colour {i}: its depth key");
    }
    println!(
        "paint: {} colours, worst error {worst:.3e} of the largest channel (bound {:.3e})",
        colours.len(),
        1.0 / 65534.0
    );
    // Rounding to 16 bits is all the error: it comes near its bound.
    assert!(
        worst > 0.5 / 65534.0,
        "worst error {worst}: suspiciously exact"
    );
}
