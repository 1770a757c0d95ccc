//! The plugin in a headless Bevy app on the Vulkan adapter (lavapipe in
//! CI): no window, a camera drawing into an HDR image that is read back
//! each frame, one frame per `update` of exactly 1/60 s. Fails, never
//! skips, without an adapter.
//!
//! - the fountain drawn by Bevy is the picture snowdrift's own renderer
//!   draws of the same effect, camera and steps (the lit pixels' box, and
//!   their light);
//! - so are the leaves (mesh particles) and the smoke (soft sprites);
//! - a Bevy sphere in front of the jet hides the particles behind it;
//! - moving the entity moves the particles;
//! - a parameter set from a Bevy system reaches the effect, and
//!   despawning frees its GPU buffers;
//! - saving the file reloads it (a changed rate changes the live count),
//!   and a broken edit is reported at its line and column while the last
//!   good effect keeps running.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bevy::asset::LoadState;
use bevy::camera::{Hdr, RenderTarget};
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::prelude::*;
use bevy::render::gpu_readback::{Readback, ReadbackComplete};
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::renderer::RenderDevice;
use bevy::render::settings::WgpuSettings;
use bevy::render::{RenderApp, RenderPlugin};
use bevy::time::TimeUpdateStrategy;
use bevy::window::ExitCondition;
use snowdrift::render::{Camera as SnowCamera, Image as SnowImage, RenderOptions, Renderer};
use snowdrift::runtime::{Backend, Gpu, Simulation};
use snowdrift_bevy::{EffectParams, EffectStats, ParticleEffect, SnowdriftPlugin};

const W: u32 = 320;
const H: u32 = 192;
/// snowdrift's renderer's default background, linear.
const BACKGROUND: [f32; 3] = [0.02, 0.02, 0.04];
const EYE: Vec3 = Vec3::new(0.0, 2.5, 7.0);
const TARGET: Vec3 = Vec3::new(0.0, 1.4, 0.0);

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// wgpu as Bevy sets it up in a release build: without wgpu-core's
/// indirect-draw validation, which (on in debug builds) keeps the
/// resources of the last indirect draw it checked alive until the next
/// one, so the buffer count after a despawn would be off by one effect's.
fn release_wgpu() -> WgpuSettings {
    let mut settings = WgpuSettings::default();
    settings
        .instance_flags
        .remove(wgpu::InstanceFlags::VALIDATION_INDIRECT_CALL);
    settings
}

/// The latest frame read back, as RGBA16F bytes.
#[derive(Resource, Clone, Default)]
struct Frame(Arc<Mutex<Option<Vec<u8>>>>);

/// A headless app whose assets are under `assets`, its camera drawing into
/// an HDR image read back every frame.
fn app(assets: &Path, watch: bool) -> App {
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(AssetPlugin {
                file_path: assets.to_string_lossy().into_owned(),
                watch_for_changes_override: Some(watch),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            })
            .set(RenderPlugin {
                render_creation: release_wgpu().into(),
                ..default()
            })
            .disable::<bevy::winit::WinitPlugin>()
            .disable::<bevy::render::pipelined_rendering::PipelinedRenderingPlugin>(),
    )
    .add_plugins(SnowdriftPlugin)
    .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )))
    .insert_resource(ClearColor(Color::linear_rgb(
        BACKGROUND[0],
        BACKGROUND[1],
        BACKGROUND[2],
    )));
    app.finish();
    app.cleanup();
    let frame = Frame::default();
    app.insert_resource(frame.clone());
    let world = app.world_mut();
    let mut image = Image::new_target_texture(W, H, TextureFormat::Rgba16Float, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    let handle = world.resource_mut::<Assets<Image>>().add(image);
    world.spawn((
        Camera3d::default(),
        Hdr,
        Msaa::Off,
        Tonemapping::None,
        RenderTarget::Image(handle.clone().into()),
        Transform::from_translation(EYE).looking_at(TARGET, Vec3::Y),
    ));
    let sink = frame.0.clone();
    world
        .spawn(Readback::texture(handle))
        .observe(move |ev: On<ReadbackComplete>| {
            if let Ok(mut f) = sink.lock() {
                *f = Some(ev.data.clone());
            }
        });
    app
}

/// Runs `n` frames.
fn frames(app: &mut App, n: u32) {
    for _ in 0..n {
        app.update();
    }
}

/// Runs frames until `done` or `seconds` of wall time have passed.
fn until(app: &mut App, seconds: u64, what: &str, mut done: impl FnMut(&mut App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(
            start.elapsed() < Duration::from_secs(seconds),
            "{what}: not within {seconds} s"
        );
        app.update();
    }
}

/// The stats of the effect on `entity`.
fn stats(app: &mut App, entity: Entity) -> EffectStats {
    app.world()
        .get::<EffectStats>(entity)
        .copied()
        .unwrap_or_default()
}

/// The latest frame, tone-mapped by snowdrift's curve into 8-bit RGBA.
fn picture(app: &App) -> SnowImage {
    let frame = app
        .world()
        .resource::<Frame>()
        .0
        .lock()
        .expect("frame")
        .clone();
    let bytes = frame.expect("a frame was read back");
    assert_eq!(
        bytes.len(),
        (W * H * 8) as usize,
        "rows unpadded at this width"
    );
    let mut rgba = Vec::with_capacity((W * H * 4) as usize);
    for px in bytes.chunks_exact(8) {
        for c in 0..3 {
            let h = u16::from_le_bytes([px[2 * c], px[2 * c + 1]]);
            let x = half_to_f32(h);
            rgba.push((snowdrift::codegen::post::tone(x) * 255.0).round() as u8);
        }
        rgba.push(255);
    }
    SnowImage::new(W, H, rgba).expect("size")
}

fn half_to_f32(h: u16) -> f32 {
    let sign = if h >> 15 == 1 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f32;
    sign * match exp {
        0 => frac * 2f32.powi(-24),
        31 => f32::INFINITY,
        _ => (1.0 + frac / 1024.0) * 2f32.powi(exp - 15),
    }
}

/// Pixels brighter than the background: their bounding box (x0, y0, x1,
/// y1) and their summed light above it.
fn lit(img: &SnowImage) -> (Option<(u32, u32, u32, u32)>, f64) {
    let bg = img.pixel(0, 0);
    let (mut bbox, mut light) = (None::<(u32, u32, u32, u32)>, 0.0);
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.pixel(x, y);
            let above: i32 = (0..3).map(|c| p[c] as i32 - bg[c] as i32).sum();
            if above > 24 {
                light += above as f64;
                bbox = Some(match bbox {
                    None => (x, y, x, y),
                    Some((a, b, c, d)) => (a.min(x), b.min(y), c.max(x), d.max(y)),
                });
            }
        }
    }
    (bbox, light)
}

/// Keeps a picture the test drew, to look at: `bevy-tests/NAME.png` in
/// cargo's folder for tests' files (under the target folder).
fn save(name: &str, img: &SnowImage) {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bevy-tests");
    std::fs::create_dir_all(&dir).expect("the tests' folder");
    let png = img.to_png().expect("png");
    snowdrift::io::write_atomic(&dir.join(format!("{name}.png")), &png).expect("write");
}

fn iou(a: (u32, u32, u32, u32), b: (u32, u32, u32, u32)) -> f64 {
    let area = |r: (u32, u32, u32, u32)| ((r.2 - r.0 + 1) * (r.3 - r.1 + 1)) as f64;
    let (x0, y0, x1, y1) = (a.0.max(b.0), a.1.max(b.1), a.2.min(b.2), a.3.min(b.3));
    if x1 < x0 || y1 < y0 {
        return 0.0;
    }
    let inter = area((x0, y0, x1, y1));
    inter / (area(a) + area(b) - inter)
}

/// snowdrift's own picture of `file` after `steps` steps from `EYE`.
fn native(file: &str, steps: u32) -> SnowImage {
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter (lavapipe)");
    let path = root().join(file);
    let text = std::fs::read_to_string(&path).expect("the effect");
    // By its whole path: the meshes it names are found beside it.
    let source = snowdrift::SourceFile::new(path.to_string_lossy().into_owned(), text);
    let compiled = snowdrift::compile(&source).expect("compiles").compiled;
    let mut sim = Simulation::new(&gpu, &compiled).expect("simulation");
    sim.set_camera(glam::Vec3::from_array(EYE.to_array()));
    for _ in 0..steps {
        sim.step(compiled.time_step).expect("step");
    }
    let options = RenderOptions {
        width: W,
        height: H,
        background: BACKGROUND,
        colliders: false,
    };
    let mut r = Renderer::new(&gpu, &compiled, options).expect("renderer");
    let camera = SnowCamera::look_at(
        glam::Vec3::from_array(EYE.to_array()),
        glam::Vec3::from_array(TARGET.to_array()),
        W as f32 / H as f32,
    );
    r.render(&mut sim, &camera).expect("render")
}

fn spawn_fountain(app: &mut App, at: Vec3) -> Entity {
    spawn_effect(app, "pipelines/fountain.ron", at)
}

fn spawn_effect(app: &mut App, file: &'static str, at: Vec3) -> Entity {
    let handle = app.world().resource::<AssetServer>().load(file);
    app.world_mut()
        .spawn((ParticleEffect::new(handle), Transform::from_translation(at)))
        .id()
}

/// Frames until the fountain has stepped `steps` times.
fn run_to(app: &mut App, fx: Entity, steps: u32) {
    until(app, 300, "the steps", |app| stats(app, fx).steps >= steps);
    // The frame read back is a frame or two behind.
    frames(app, 3);
}

#[test]
fn the_fountain_in_bevy_is_snowdrifts_picture_of_it() {
    let mut app = app(&root(), false);
    let fx = spawn_fountain(&mut app, Vec3::ZERO);
    run_to(&mut app, fx, 180);
    let steps = stats(&mut app, fx).steps;
    let got = picture(&app);
    let want = native("pipelines/fountain.ron", steps);
    let (a, la) = lit(&got);
    let (b, lb) = lit(&want);
    let (a, b) = (
        a.expect("Bevy drew the fountain"),
        b.expect("snowdrift drew it"),
    );
    let overlap = iou(a, b);
    let ratio = la / lb;
    save("fountain.bevy", &got);
    save("fountain.snowdrift", &want);
    eprintln!(
        "after {steps} steps: lit boxes {a:?} (Bevy) and {b:?} (snowdrift), IoU {overlap:.3}; light ratio {ratio:.3}"
    );
    assert!(overlap > 0.8, "lit boxes {a:?} and {b:?}: IoU {overlap:.3}");
    assert!(
        (0.9..=1.1).contains(&ratio),
        "light {la:.0} in Bevy, {lb:.0} in snowdrift ({ratio:.3})"
    );
}

#[test]
fn mesh_particles_and_soft_sprites_in_bevy_are_snowdrifts_pictures_of_them() {
    // The leaves (mesh particles, lit, writing depth) and the smoke (soft,
    // flipbook, sorted alpha), each in its own app, against snowdrift's
    // own renderer after as many steps.
    for (file, name) in [
        ("pipelines/leaves.ron", "leaves"),
        ("pipelines/smoke.ron", "smoke"),
    ] {
        let mut app = app(&root(), false);
        let fx = spawn_effect(&mut app, file, Vec3::ZERO);
        run_to(&mut app, fx, 120);
        let steps = stats(&mut app, fx).steps;
        let got = picture(&app);
        let want = native(file, steps);
        let (a, la) = lit(&got);
        let (b, lb) = lit(&want);
        let (a, b) = (
            a.unwrap_or_else(|| panic!("Bevy drew nothing of {name}")),
            b.unwrap_or_else(|| panic!("snowdrift drew nothing of {name}")),
        );
        save(&format!("{name}.bevy"), &got);
        save(&format!("{name}.snowdrift"), &want);
        let overlap = iou(a, b);
        let ratio = la / lb;
        eprintln!("{name} after {steps} steps: IoU {overlap:.3}, light ratio {ratio:.3}");
        assert!(
            overlap > 0.8,
            "{name}: lit boxes {a:?} and {b:?}: IoU {overlap:.3}"
        );
        assert!(
            (0.9..=1.1).contains(&ratio),
            "{name}: light {la:.0} in Bevy, {lb:.0} in snowdrift ({ratio:.3})"
        );
    }
}

#[test]
fn a_bevy_sphere_in_front_of_the_jet_hides_it_and_moving_the_entity_moves_the_particles() {
    let mut app = app(&root(), false);
    let fx = spawn_fountain(&mut app, Vec3::ZERO);
    run_to(&mut app, fx, 150);
    let open = picture(&app);
    // An unlit red sphere between the camera and the jet.
    let centre = Vec3::new(0.0, 1.2, 3.5);
    let world = app.world_mut();
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Sphere::new(0.45).mesh().uv(32, 16));
    let material = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::linear_rgb(0.8, 0.0, 0.0),
            unlit: true,
            ..default()
        });
    let sphere = world
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(material),
            Transform::from_translation(centre),
        ))
        .id();
    // Until Bevy has made the sphere's pipeline and drawn it.
    let (cx, cy) = project(centre);
    until(&mut app, 120, "the sphere drawn", |app| {
        let p = picture(app).pixel(cx, cy);
        p[0] > 150 && p[2] < 60
    });
    frames(&mut app, 3);
    let hidden = picture(&app);
    save("sphere.open", &open);
    save("sphere.hidden", &hidden);
    // The sphere's middle on screen: water there before, red now.
    let water = |img: &SnowImage| {
        let mut n = 0;
        for y in cy.saturating_sub(8)..cy + 8 {
            for x in cx.saturating_sub(8)..cx + 8 {
                let p = img.pixel(x, y);
                if p[2] as i32 > p[0] as i32 + 20 {
                    n += 1;
                }
            }
        }
        n
    };
    assert!(water(&open) > 40, "the jet is behind where the sphere goes");
    assert_eq!(water(&hidden), 0, "water drawn over the sphere");
    let red = hidden.pixel(cx, cy);
    assert!(
        red[0] > 150 && red[2] < 60,
        "the sphere at its middle: {red:?}"
    );
    app.world_mut().despawn(sphere);

    // The entity moved 1.5 to the right: the jet's box moves right.
    let (before, _) = lit(&open);
    let before = before.expect("lit");
    app.world_mut()
        .entity_mut(fx)
        .insert(Transform::from_xyz(1.5, 0.0, 0.0));
    // The particles born before stay; after the longest lifetime (4 s)
    // every one is the moved emitter's.
    let now = stats(&mut app, fx).steps;
    run_to(&mut app, fx, now + 260);
    let moved = picture(&app);
    save("moved", &moved);
    let (after, _) = lit(&moved);
    let after = after.expect("lit");
    let mid = |r: (u32, u32, u32, u32)| (r.0 + r.2) as f32 / 2.0;
    let shift = mid(after) - mid(before);
    // 1.5 m at 7 m: about a fifth of the width.
    assert!(
        shift > W as f32 * 0.1,
        "the jet's middle moved {shift:.1} px: {before:?} -> {after:?}"
    );
}

/// Where a world point lands in the picture (the test camera).
fn project(p: Vec3) -> (u32, u32) {
    let cam = SnowCamera::look_at(
        glam::Vec3::from_array(EYE.to_array()),
        glam::Vec3::from_array(TARGET.to_array()),
        W as f32 / H as f32,
    );
    let clip = cam.view_proj() * glam::Vec4::new(p.x, p.y, p.z, 1.0);
    let ndc = clip.truncate() / clip.w;
    (
        ((ndc.x * 0.5 + 0.5) * W as f32) as u32,
        ((0.5 - ndc.y * 0.5) * H as f32) as u32,
    )
}

/// A system of the app's own that sets the fountain's rate.
#[derive(Resource)]
struct Rate(f32);

fn set_rate(rate: Res<Rate>, mut effects: Query<&mut EffectParams>) {
    for mut p in &mut effects {
        p.set("rate", &[rate.0]);
    }
}

/// Bytes of GPU buffers the device holds (wgpu's counters), once the GPU
/// is done with the frames so far and wgpu has freed what was dropped.
fn buffer_bytes(app: &App) -> i64 {
    let device = app
        .get_sub_app(RenderApp)
        .expect("a render app")
        .world()
        .resource::<RenderDevice>()
        .wgpu_device();
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .expect("poll");
    device.get_internal_counters().hal.buffer_memory.read() as i64
}

#[test]
fn a_parameter_from_a_bevy_system_reaches_the_effect_and_despawning_frees_its_buffers() {
    let mut app = app(&root(), false);
    frames(&mut app, 30);
    let before = buffer_bytes(&app);
    app.insert_resource(Rate(0.0));
    app.add_systems(Update, set_rate);
    let quiet = spawn_fountain(&mut app, Vec3::ZERO);
    app.world_mut()
        .entity_mut(quiet)
        .insert(EffectParams::default());
    let loud = spawn_fountain(&mut app, Vec3::new(-2.0, 0.0, 0.0));
    run_to(&mut app, quiet, 60);
    run_to(&mut app, loud, 60);
    let (q, l) = (stats(&mut app, quiet), stats(&mut app, loud));
    assert_eq!(q.live, 0, "rate 0 from the app's system: {q:?}");
    assert!(l.live > 5000, "the file's rate (12000/s) elsewhere: {l:?}");
    let during = buffer_bytes(&app);
    // Two fountains of 65536 slots: two state buffers of at least 32 B a slot each.
    assert!(
        during - before > 2 * 2 * 65536 * 32,
        "{before} B of buffers before, {during} B with the effects"
    );
    app.world_mut().despawn(quiet);
    app.world_mut().despawn(loud);
    frames(&mut app, 8);
    let after = buffer_bytes(&app);
    let effects = during - before;
    // What may stay: a few small buffers Bevy or wgpu made meanwhile.
    let slack = 64 * 1024;
    assert!(
        after - before < slack,
        "{before} B before, {during} B with two effects, {after} B after despawning them"
    );
    let again = [
        spawn_fountain(&mut app, Vec3::ZERO),
        spawn_fountain(&mut app, Vec3::new(2.0, 0.0, 0.0)),
    ];
    for fx in again {
        run_to(&mut app, fx, 30);
    }
    assert!(
        buffer_bytes(&app) - before > effects / 2,
        "the second round's effects hold their buffers"
    );
    for fx in again {
        app.world_mut().despawn(fx);
    }
    frames(&mut app, 8);
    let second = buffer_bytes(&app);
    assert!(
        second - before < slack,
        "{before} B before, {after} B after one round of two effects, {second} B after a second"
    );
}

#[test]
fn saving_the_file_reloads_it_and_a_broken_edit_keeps_the_last_good_effect() {
    let dir = std::env::temp_dir().join(format!("snowdrift-bevy-reload-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = std::fs::read_to_string(root().join("pipelines/fountain.ron")).expect("fountain");
    let path = dir.join("fountain.ron");
    std::fs::write(&path, &good).expect("write");
    let mut app = app(&dir, true);
    let handle = app.world().resource::<AssetServer>().load("fountain.ron");
    let fx = app
        .world_mut()
        .spawn(ParticleEffect::new(handle.clone()))
        .id();
    run_to(&mut app, fx, 150);
    let full = stats(&mut app, fx);
    assert!(full.live > 10000, "{full:?}");
    assert_eq!(full.starts, 1);
    // A twentieth of the rate: after a reload the count stays far lower.
    let slow = good.replace("\"rate\": F32(12000.0)", "\"rate\": F32(600.0)");
    assert_ne!(
        slow, good,
        "the fountain's rate is where this test expects it"
    );
    std::fs::write(&path, &slow).expect("write");
    until(&mut app, 120, "the reload", |app| {
        stats(app, fx).starts == 2
    });
    let restarted = stats(&mut app, fx).steps;
    run_to(&mut app, fx, restarted + 150);
    let reloaded = stats(&mut app, fx);
    assert!(
        reloaded.live * 5 < full.live,
        "live {} before the edit, {} after",
        full.live,
        reloaded.live
    );
    // A broken edit: reported at its line and column; the effect runs on.
    let broken = slow.replace("Drag(0.1)", "Drag(\"slow\")");
    std::fs::write(&path, &broken).expect("write");
    let mut message = String::new();
    until(&mut app, 120, "the failed reload", |app| {
        match app
            .world()
            .resource::<AssetServer>()
            .get_load_state(&handle)
        {
            Some(LoadState::Failed(e)) => {
                message = e.to_string();
                true
            }
            _ => false,
        }
    });
    assert!(message.contains("fountain.ron:"), "{message}");
    assert!(message.contains("error"), "{message}");
    let s = stats(&mut app, fx);
    frames(&mut app, 10);
    let later = stats(&mut app, fx);
    assert_eq!(later.starts, s.starts, "a broken edit restarted the effect");
    assert!(later.steps > s.steps, "the last good effect stopped");
    let _ = std::fs::remove_dir_all(&dir);
}
