//! A lit Bevy scene (a ground, a sphere, a light) with three snowdrift
//! effects played by entities: the fountain, the statue fountain and the
//! fireworks, seen through an orbit camera. Drag to orbit, scroll to zoom,
//! `R` restarts the effects.
//!
//! ```text
//! cargo +nightly run -p snowdrift-bevy --ignore-rust-version --example bevy_scene \
//!     [-- --frames N --screenshot PATH]
//! ```
//!
//! The assets are the repository's own files (`pipelines/`, `meshes/`):
//! saving an effect file while it runs reloads it.

use std::path::PathBuf;

use bevy::camera::Hdr;
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll};
use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use snowdrift_bevy::{ParticleEffect, SnowdriftPlugin};

/// `--frames N`: run N frames, then exit (after `--screenshot PATH`).
#[derive(Resource, Default)]
struct Script {
    frames: Option<u32>,
    screenshot: Option<PathBuf>,
    done: u32,
}

/// The orbit camera's state.
#[derive(Component)]
struct Orbit {
    target: Vec3,
    yaw: f32,
    pitch: f32,
    distance: f32,
}

fn main() {
    let mut script = Script::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--frames" => script.frames = args.next().and_then(|n| n.parse().ok()),
            "--screenshot" => script.screenshot = args.next().map(PathBuf::from),
            other => {
                eprintln!("error: unknown argument `{other}`; use --frames N [--screenshot PATH]");
                std::process::exit(1);
            }
        }
    }
    let root = format!("{}/..", env!("CARGO_MANIFEST_DIR"));
    App::new()
        .add_plugins(DefaultPlugins.set(AssetPlugin {
            file_path: root,
            ..default()
        }))
        .add_plugins(SnowdriftPlugin)
        .insert_resource(script)
        .insert_resource(ClearColor(Color::srgb(0.02, 0.02, 0.05)))
        .add_systems(Startup, setup)
        .add_systems(Update, (orbit, restart, run_script))
        .run();
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    assets: Res<AssetServer>,
) {
    commands.spawn((
        Mesh3d(meshes.add(Plane3d::default().mesh().size(60.0, 60.0))),
        MeshMaterial3d(materials.add(Color::srgb(0.25, 0.27, 0.3))),
        // A hair below the statue fountain's own ground (drawn with its
        // colliders), so the two never fight for a pixel.
        Transform::from_xyz(0.0, -0.01, 0.0),
    ));
    commands.spawn((
        Mesh3d(meshes.add(Sphere::new(1.0).mesh().uv(48, 24))),
        MeshMaterial3d(materials.add(Color::srgb(0.75, 0.3, 0.2))),
        Transform::from_xyz(-0.5, 1.0, 3.0),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 6000.0,
            ..default()
        },
        Transform::from_xyz(4.0, 10.0, 6.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    let orbit = Orbit {
        target: Vec3::new(0.0, 3.0, -4.0),
        yaw: 0.0,
        pitch: -0.12,
        distance: 22.0,
    };
    commands.spawn((
        Camera3d::default(),
        Hdr,
        Msaa::Off,
        Tonemapping::AcesFitted,
        orbit_transform(&orbit),
        orbit,
    ));
    // The effects, each placed by its entity.
    commands.spawn((
        ParticleEffect::new(assets.load("pipelines/fountain.ron")),
        Transform::from_xyz(-3.5, 0.0, 1.0),
    ));
    commands.spawn((
        // Its statue is a mesh of the effect's own: drawn with it.
        ParticleEffect::new(assets.load("pipelines/statue_fountain.ron")).with_colliders(),
        Transform::from_xyz(2.5, 0.0, -3.0),
    ));
    commands.spawn((
        ParticleEffect::new(assets.load("pipelines/fireworks.ron")),
        Transform::from_xyz(0.0, 0.0, -30.0),
    ));
}

fn orbit_transform(o: &Orbit) -> Transform {
    let rot = Quat::from_euler(EulerRot::YXZ, o.yaw, o.pitch, 0.0);
    let eye = o.target + rot * Vec3::new(0.0, 0.0, o.distance);
    Transform::from_translation(eye).looking_at(o.target, Vec3::Y)
}

fn orbit(
    buttons: Res<ButtonInput<MouseButton>>,
    motion: Res<AccumulatedMouseMotion>,
    scroll: Res<AccumulatedMouseScroll>,
    mut cameras: Query<(&mut Orbit, &mut Transform)>,
) {
    for (mut o, mut t) in &mut cameras {
        if buttons.pressed(MouseButton::Left) {
            o.yaw -= motion.delta.x * 0.005;
            o.pitch = (o.pitch - motion.delta.y * 0.005).clamp(-1.4, 1.4);
        }
        o.distance = (o.distance * (1.0 - scroll.delta.y * 0.1)).clamp(2.0, 120.0);
        *t = orbit_transform(&o);
    }
}

fn restart(keys: Res<ButtonInput<KeyCode>>, mut effects: Query<&mut ParticleEffect>) {
    if keys.just_pressed(KeyCode::KeyR) {
        for mut e in &mut effects {
            e.restart();
        }
    }
}

fn run_script(
    mut commands: Commands,
    mut script: ResMut<Script>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(frames) = script.frames else {
        return;
    };
    script.done += 1;
    if script.done == frames
        && let Some(path) = script.screenshot.clone()
    {
        commands
            .spawn(Screenshot::primary_window())
            .observe(save_to_disk(path));
    }
    // A few frames for the screenshot to be taken and written.
    if script.done >= frames + 5 {
        exit.write(AppExit::Success);
    }
}
