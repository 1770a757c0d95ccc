//! snowdrift's fountain beside bevy_hanabi's, in the same Bevy app on the
//! same adapter, one run: the frame time of a lit scene (ground, sphere,
//! light, an HDR camera, a window of each `--windows` size) with no effect, with
//! snowdrift's `pipelines/fountain.ron` and with an equivalent hanabi
//! fountain, at each particle count.
//!
//! ```text
//! xvfb-run -a cargo +nightly run --release --ignore-rust-version -p snowdrift-bevy \
//!     --features hanabi --example bevy_vs_hanabi -- \
//!     [--sizes 65536,262144,1048576] [--frames 30] [--out FILE.md] \
//!     [--windows 1280x720,640x360] [--pictures DIR] [--write-hanabi FILE.effect]
//! ```
//!
//! The hanabi fountain is built by [`hanabi_fountain`] (`--write-hanabi`
//! writes it as hanabi's own effect file; the repository keeps it as
//! `bevy/examples/hanabi_fountain.effect`): the same emitter (a disc of
//! radius 0.05 at y = 0.1, directions within 8 degrees of up, speed 7.5 x
//! U(0.9, 1.1)), lifetime U(3, 4) s, gravity 9.81, linear drag 0.1, sprites
//! 0.04 across (snowdrift's `size: 0.02` is the half width), round, the
//! same colour over life, additive. hanabi has no colliders, so its drops
//! fall through the ground where snowdrift's bounce: snowdrift does more.
//! Both emit `n / 3.5` a second into `n` slots, so about `n` are alive.
//!
//! One app, one window (resized for each `--windows` size in turn), Bevy's
//! own frame loop (pipelined rendering on, no vsync): each configuration
//! spawns its effect, runs 70 warm-up frames of
//! 1/15 s of effect time (the effects fill), 5 frames of 1/60 s, then
//! `--frames` timed frames of 1/60 s, and despawns it. A frame's time is
//! the wall time between two frames' `Update`s: in the steady state that
//! is the slowest of the main world, the render world and the GPU (Bevy
//! waits for a surface texture when the GPU falls two frames behind), the
//! frame an app sees. (A headless app rendering into an image is not used:
//! hanabi 0.20 draws only its newest particles there on lavapipe.)

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use bevy::camera::Hdr;
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::prelude::*;
use bevy::render::renderer::RenderAdapterInfo;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy::time::TimeUpdateStrategy;
use bevy::window::{PresentMode, WindowResolution};
use bevy_hanabi::prelude as hanabi;
use snowdrift_bevy::{EffectParams, EffectStats, ParticleEffect, SnowdriftPlugin};

const EYE: Vec3 = Vec3::new(3.2, 2.4, 6.4);
const TARGET: Vec3 = Vec3::new(0.0, 1.4, 0.0);
/// Mean lifetime of both fountains (uniform in 3 to 4 s).
const MEAN_LIFE: f32 = 3.5;
const WARMUP_FRAMES: u32 = 70;
const SETTLE_FRAMES: u32 = 5;
/// Frames left for a screenshot to be written before the next phase.
const SHOT_FRAMES: u32 = 4;

#[derive(Clone, Copy, PartialEq, Debug)]
enum Kind {
    None,
    Snowdrift,
    Hanabi,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::None => "no effect",
            Kind::Snowdrift => "snowdrift",
            Kind::Hanabi => "bevy_hanabi",
        }
    }
}

struct Args {
    sizes: Vec<u32>,
    frames: u32,
    out: Option<PathBuf>,
    pictures: Option<PathBuf>,
    write_hanabi: Option<PathBuf>,
    windows: Vec<(u32, u32)>,
}

fn args() -> Result<Args, String> {
    let mut a = Args {
        sizes: vec![1 << 16, 1 << 18, 1 << 20],
        frames: 30,
        out: None,
        pictures: None,
        write_hanabi: None,
        windows: vec![(1280, 720), (640, 360)],
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--sizes" => {
                a.sizes = value()?
                    .split(',')
                    .map(|s| {
                        s.trim()
                            .parse::<u32>()
                            .map_err(|e| format!("--sizes: `{s}`: {e}"))
                    })
                    .collect::<Result<_, _>>()?
            }
            "--frames" => a.frames = value()?.parse().map_err(|e| format!("--frames: {e}"))?,
            "--out" => a.out = Some(value()?.into()),
            "--pictures" => a.pictures = Some(value()?.into()),
            "--write-hanabi" => a.write_hanabi = Some(value()?.into()),
            "--windows" => {
                a.windows = value()?
                    .split(',')
                    .map(|v| {
                        let parsed = v
                            .trim()
                            .split_once('x')
                            .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
                        match parsed {
                            Some((w, h)) if w > 0 && h > 0 => Ok((w, h)),
                            _ => Err(format!("--windows: `{v}` is not WIDTHxHEIGHT")),
                        }
                    })
                    .collect::<Result<_, _>>()?;
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    if a.frames == 0 || a.sizes.contains(&0) || a.windows.is_empty() {
        return Err("--frames and every --sizes must be at least 1".into());
    }
    Ok(a)
}

/// The hanabi fountain with `n` slots emitting `n / MEAN_LIFE` a second.
fn hanabi_fountain(n: u32) -> hanabi::EffectAsset {
    use hanabi::*;
    let w = ExprWriter::new();
    let init_pos = SetPositionCircleModifier {
        center: w.lit(Vec3::new(0.0, 0.1, 0.0)).expr(),
        axis: w.lit(Vec3::Y).expr(),
        radius: w.lit(0.05).expr(),
        dimension: ShapeDimension::Volume,
    };
    // A direction uniform in the cone of 8 degrees about +Y: cos(theta)
    // uniform in [cos 8deg, 1], phi uniform around.
    let cos_theta = w.lit(8f32.to_radians().cos()).uniform(w.lit(1.0));
    let sin_theta = (w.lit(1.0) - cos_theta.clone() * cos_theta.clone()).sqrt();
    let phi = w.lit(0.0).uniform(w.lit(std::f32::consts::TAU));
    let dir = (sin_theta.clone() * phi.clone().cos()).vec3(cos_theta, sin_theta * phi.sin());
    let speed = w.lit(7.5) * w.lit(0.9).uniform(w.lit(1.1));
    let init_vel = SetAttributeModifier::new(Attribute::VELOCITY, (dir * speed).expr());
    let init_age = SetAttributeModifier::new(Attribute::AGE, w.lit(0.0).expr());
    let init_life =
        SetAttributeModifier::new(Attribute::LIFETIME, w.lit(3.0).uniform(w.lit(4.0)).expr());
    let gravity = AccelModifier::new(w.lit(Vec3::new(0.0, -9.81, 0.0)).expr());
    let drag = LinearDragModifier::new(w.lit(0.1).expr());
    let mut module = w.finish();
    let round = RoundModifier::constant(&mut module, 1.0);
    let mut color = Gradient::new();
    color.add_key(0.0, Vec4::new(0.6, 0.8, 1.0, 0.9));
    color.add_key(1.0, Vec4::new(0.6, 0.8, 1.0, 0.0));
    EffectAsset::new(
        n,
        SpawnerSettings::rate((n as f32 / MEAN_LIFE).into()),
        module,
    )
    .with_name("fountain")
    .with_alpha_mode(AlphaMode::Add)
    .init(init_pos)
    .init(init_vel)
    .init(init_age)
    .init(init_life)
    .update(gravity)
    .update(drag)
    .render(ColorOverLifetimeModifier::new(color))
    .render(SetSizeModifier {
        size: Vec3::splat(0.04).into(),
    })
    .render(OrientModifier::new(OrientMode::FaceCameraPosition))
    .render(round)
}

/// The snowdrift fountain at `n` slots, compiled as the plugin's loader
/// compiles it.
fn snowdrift_fountain(n: u32) -> Result<snowdrift_bevy::EffectAsset, String> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../pipelines/fountain.ron");
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let source = snowdrift::SourceFile::new("pipelines/fountain.ron", text);
    let overrides = snowdrift::Overrides {
        capacity: Some(n),
        movable_colliders: true,
        ..Default::default()
    };
    let compiled = snowdrift::compile_with(&source, &overrides)
        .map_err(|d| snowdrift::diag::render_all(&d, &source))?
        .compiled;
    Ok(snowdrift_bevy::EffectAsset {
        compiled: Arc::new(compiled),
        warnings: String::new(),
    })
}

/// One configuration's timing.
struct Row {
    kind: Kind,
    n: u32,
    window: (u32, u32),
    median_ms: f64,
    mean_ms: f64,
    /// snowdrift's live count at the end (hanabi reports none).
    live: Option<u64>,
}

/// The run: the phases, where it is, what it measured.
#[derive(Resource)]
struct Bench {
    /// What each phase plays, at how many slots, in what window size.
    phases: Vec<(Kind, u32, (u32, u32))>,
    at: usize,
    frame: u32,
    entity: Option<Entity>,
    last: Option<Instant>,
    times: Vec<f64>,
    rows: Vec<Row>,
    frames: u32,
    pictures: Option<PathBuf>,
    out: Option<PathBuf>,
    error: Option<String>,
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(20.0, 20.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.25, 0.27, 0.3))),
        // Below the fountain's ground plane, which its drops bounce on.
        Transform::from_xyz(0.0, -0.01, 0.0),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Sphere::new(0.8).mesh().uv(48, 24))),
        MeshMaterial3d(materials.add(Color::srgb(0.75, 0.3, 0.2))),
        Transform::from_xyz(-2.0, 0.8, -1.5),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 6000.0,
            ..default()
        },
        Transform::from_xyz(4.0, 10.0, 6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.spawn((
        Camera3d::default(),
        Hdr,
        Msaa::Off,
        Tonemapping::AcesFitted,
        Transform::from_translation(EYE).looking_at(TARGET, Vec3::Y),
    ));
}

fn step_time(world: &mut World, seconds: f64) {
    world.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        seconds,
    )));
}

/// Spawns the effect of `kind` with `n` slots; its entity.
fn spawn(world: &mut World, kind: Kind, n: u32) -> Result<Option<Entity>, String> {
    match kind {
        Kind::None => Ok(None),
        Kind::Snowdrift => {
            let asset = snowdrift_fountain(n)?;
            let handle = world
                .resource_mut::<Assets<snowdrift_bevy::EffectAsset>>()
                .add(asset);
            let mut params = EffectParams::default();
            params.set("rate", &[n as f32 / MEAN_LIFE]);
            Ok(Some(
                world.spawn((ParticleEffect::new(handle), params)).id(),
            ))
        }
        Kind::Hanabi => {
            let handle = world
                .resource_mut::<Assets<hanabi::EffectAsset>>()
                .add(hanabi_fountain(n));
            Ok(Some(world.spawn(hanabi::ParticleEffect::new(handle)).id()))
        }
    }
}

/// Runs the phases, one frame at a time.
fn drive(world: &mut World) {
    let now = Instant::now();
    let mut b = world.remove_resource::<Bench>().expect("the bench");
    if let Err(e) = drive_frame(world, &mut b, now) {
        b.error = Some(e);
    }
    let done = b.error.is_some() || b.at == b.phases.len();
    if done {
        finish(world, &b);
    }
    world.insert_resource(b);
}

fn drive_frame(world: &mut World, b: &mut Bench, now: Instant) -> Result<(), String> {
    if b.at == b.phases.len() {
        return Ok(());
    }
    let (kind, n, window) = b.phases[b.at];
    let timed_from = WARMUP_FRAMES + SETTLE_FRAMES;
    let timed_to = timed_from + b.frames;
    if b.frame == 0 {
        let mut windows = world.query::<&mut Window>();
        for mut w in windows.iter_mut(world) {
            if (w.physical_width(), w.physical_height()) != window {
                w.resolution.set_physical_resolution(window.0, window.1);
            }
        }
        b.entity = spawn(world, kind, n)?;
        b.times.clear();
        step_time(world, 1.0 / 15.0);
    } else if b.frame == WARMUP_FRAMES {
        step_time(world, 1.0 / 60.0);
    } else if b.frame > timed_from
        && b.frame <= timed_to
        && let Some(last) = b.last
    {
        b.times.push((now - last).as_secs_f64() * 1e3);
    }
    if b.frame == timed_to {
        let mut t = b.times.clone();
        let mean_ms = t.iter().sum::<f64>() / t.len() as f64;
        t.sort_by(f64::total_cmp);
        let median_ms = t[t.len() / 2];
        let live = b
            .entity
            .and_then(|e| world.get::<EffectStats>(e))
            .map(|s| s.live);
        eprintln!(
            "{}x{}: {} at {n}: median {median_ms:.2} ms, mean {mean_ms:.2} ms{}",
            window.0,
            window.1,
            kind.name(),
            live.map_or(String::new(), |l| format!(", {l} live"))
        );
        b.rows.push(Row {
            kind,
            n,
            window,
            median_ms,
            mean_ms,
            live,
        });
        if let Some(dir) = &b.pictures {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let name = format!(
                "{}x{}-{}-{n}.png",
                window.0,
                window.1,
                kind.name().replace(' ', "_")
            );
            world
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(dir.join(name)));
        }
    }
    b.last = Some(now);
    b.frame += 1;
    if b.frame > timed_to + SHOT_FRAMES {
        if let Some(e) = b.entity.take() {
            world.despawn(e);
        }
        b.at += 1;
        b.frame = 0;
        b.last = None;
    }
    Ok(())
}

/// The table (stdout, `--out`), then exit.
fn finish(world: &mut World, b: &Bench) {
    if let Some(e) = &b.error {
        eprintln!("error: {e}");
        world.write_message(AppExit::from_code(1));
        return;
    }
    let adapter = world.get_resource::<RenderAdapterInfo>().map_or_else(
        || "an unnamed adapter".to_string(),
        |info| format!("{} ({:?}, {})", info.name, info.backend, info.driver_info),
    );
    let command = std::env::args().skip(1).collect::<Vec<_>>().join(" ");
    let mut md = format!(
        "# snowdrift beside bevy_hanabi, in one Bevy app\n\n\
         Written by `bevy/examples/bevy_vs_hanabi.rs` (do not edit by hand; rerun it): \
         `xvfb-run -a cargo +nightly run --release --ignore-rust-version -p snowdrift-bevy \
         --features hanabi --example bevy_vs_hanabi -- {command}`. hanabi's fountain is \
         `bevy/examples/hanabi_fountain.effect` (its capacity and rate scale with the row). \
         One Bevy 0.20 app (HDR camera, lit ground and sphere, no MSAA), one run on \
         {adapter}; {} timed frames each after the effects filled, median ms between \
         frames. The last column leaves out the app's own frame (the mean of the two \
         `no effect` runs).\n",
        b.frames,
    );
    let mut windows: Vec<(u32, u32)> = b.phases.iter().map(|p| p.2).collect();
    windows.dedup();
    let mut sizes: Vec<u32> = b.phases.iter().map(|p| p.1).filter(|&n| n > 0).collect();
    sizes.sort_unstable();
    sizes.dedup();
    for window in windows {
        let find = |k: Kind, n: u32| {
            b.rows
                .iter()
                .find(|r| r.kind == k && r.n == n && r.window == window)
        };
        let bases: Vec<f64> = b
            .rows
            .iter()
            .filter(|r| r.kind == Kind::None && r.window == window)
            .map(|r| r.median_ms)
            .collect();
        let base = bases.iter().sum::<f64>() / bases.len().max(1) as f64;
        let shown = bases
            .iter()
            .map(|m| format!("{m:.1}"))
            .collect::<Vec<_>>()
            .join(", ");
        md.push_str(&format!(
            "\n## A {}x{} window\n\n\
             | particles | no effect (before, after) | snowdrift (live) | bevy_hanabi | \
             hanabi / snowdrift | the effects alone |\n|---|---|---|---|---|---|\n",
            window.0, window.1
        ));
        for &n in &sizes {
            let (Some(s), Some(h)) = (find(Kind::Snowdrift, n), find(Kind::Hanabi, n)) else {
                continue;
            };
            // Less than the drift of the app's own frame: no ratio to give.
            let drift = bases.iter().fold(0.0f64, |m, &x| m.max((x - base).abs()));
            let alone = if s.median_ms - base > drift.max(0.5) {
                format!("{:.2}x", (h.median_ms - base) / (s.median_ms - base))
            } else {
                "snowdrift within the app's drift".to_string()
            };
            md.push_str(&format!(
                "| {n} | {shown} | {:.1} ({}) | {:.1} | {:.2}x | {alone} |\n",
                s.median_ms,
                s.live.map_or("?".into(), |l| l.to_string()),
                h.median_ms,
                h.median_ms / s.median_ms,
            ));
        }
    }
    md.push_str("\nMeans (ms): ");
    md.push_str(
        &b.rows
            .iter()
            .map(|r| {
                let (w, h) = r.window;
                format!("{w}x{h} {} {} {:.1}", r.kind.name(), r.n, r.mean_ms)
            })
            .collect::<Vec<_>>()
            .join(", "),
    );
    md.push('\n');
    println!("{md}");
    if let Some(out) = &b.out
        && let Err(e) = snowdrift::io::write_atomic(out, md.as_bytes())
    {
        eprintln!("error: {}: {e}", out.display());
        world.write_message(AppExit::from_code(1));
        return;
    }
    world.write_message(AppExit::Success);
}

fn plugins((w, h): (u32, u32)) -> impl PluginGroup {
    DefaultPlugins
        .set(WindowPlugin {
            primary_window: Some(Window {
                title: "snowdrift vs bevy_hanabi".into(),
                resolution: WindowResolution::from((w, h)),
                present_mode: PresentMode::AutoNoVsync,
                ..default()
            }),
            ..default()
        })
        .set(AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/..").into(),
            ..default()
        })
}

/// hanabi's own effect file of the fountain (RON, as its asset loader reads).
fn write_hanabi(path: &std::path::Path, n: u32) -> Result<(), String> {
    // hanabi's plugin wants the renderer's resources; no window, no frame.
    let mut app = App::new();
    app.add_plugins((
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: bevy::window::ExitCondition::DontExit,
                ..default()
            })
            .disable::<bevy::winit::WinitPlugin>(),
        hanabi::HanabiPlugin,
    ));
    let registry = app.world().resource::<AppTypeRegistry>().read();
    let asset = hanabi_fountain(n);
    let ser = bevy_hanabi::EffectAssetSerializer::new(&asset, &registry);
    let text = ron::ser::to_string_pretty(&ser, ron::ser::PrettyConfig::default())
        .map_err(|e| e.to_string())?;
    snowdrift::io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}

fn main() {
    let a = match args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    if let Some(path) = &a.write_hanabi {
        if let Err(e) = write_hanabi(path, a.sizes[0]) {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
        eprintln!("wrote {}", path.display());
        return;
    }
    let mut phases = Vec::new();
    for &window in &a.windows {
        // The app alone before and after the effects: how much the frame
        // drifts over a window's run.
        phases.push((Kind::None, 0, window));
        for &n in &a.sizes {
            phases.push((Kind::Snowdrift, n, window));
            phases.push((Kind::Hanabi, n, window));
        }
        phases.push((Kind::None, 0, window));
    }
    let bench = Bench {
        phases,
        at: 0,
        frame: 0,
        entity: None,
        last: None,
        times: Vec::new(),
        rows: Vec::new(),
        frames: a.frames,
        pictures: a.pictures,
        out: a.out,
        error: None,
    };
    let exit = App::new()
        .add_plugins(plugins(a.windows[0]))
        .add_plugins((SnowdriftPlugin, hanabi::HanabiPlugin))
        .insert_resource(ClearColor(Color::srgb(0.02, 0.02, 0.05)))
        .insert_resource(bench)
        .add_systems(Startup, setup)
        .add_systems(Update, drive)
        .run();
    if exit != AppExit::Success {
        std::process::exit(1);
    }
}
