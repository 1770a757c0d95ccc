//! snowdrift effects in Bevy (0.20).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use snowdrift_bevy::{ParticleEffect, SnowdriftPlugin};
//!
//! fn main() {
//!     App::new()
//!         .add_plugins((DefaultPlugins, SnowdriftPlugin))
//!         .add_systems(Startup, setup)
//!         .run();
//! }
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     commands.spawn((Camera3d::default(), Msaa::Off, Transform::from_xyz(0.0, 2.0, 7.0)));
//!     commands.spawn(ParticleEffect::new(assets.load("fountain.ron")));
//! }
//! ```
//!
//! - An effect file is an asset ([`EffectAsset`], loaded by
//!   [`EffectLoader`] for the `.ron` extension). The files it names
//!   (meshes, the sprite texture) are read through the same asset server,
//!   so with Bevy's `file_watcher` saving the effect or any of them
//!   reloads it; an edit that does not compile logs its diagnostics
//!   (`file:line:col: error: ...`) and the last good effect keeps running.
//! - An entity with a [`ParticleEffect`] plays it, placed by its
//!   `GlobalTransform`: every emitter and collider moves with the entity
//!   (the particles already born stay in the world). [`EffectParams`] on
//!   the entity sets parameters by name, checked as `set_param` checks
//!   them; [`EffectStats`] is kept up to date with its live particles.
//!   Despawning the entity frees its GPU buffers.
//! - The simulation runs in Bevy's render world on Bevy's own device and
//!   queue (`snowdrift::runtime::Gpu::shared`), a step of the effect's
//!   `time_step` at a time as the frame's time passes, never waiting for
//!   the GPU (`try_step`). Each 3D camera draws every effect into its view
//!   after the main pass, by the paths `snowdrift run` has (the splat, the
//!   tiles, the quads), depth-tested against Bevy's meshes, in the view's
//!   linear colour, so the camera's tone map and bloom apply. The plugin
//!   adds `COPY_SRC` to 3D cameras' depth usages (the splat and the tiles
//!   copy the depth); a camera with MSAA on is skipped with a warning (use
//!   `Msaa::Off`).

mod asset;
mod render;

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use bevy::app::{App, Plugin, PostUpdate, Update};
use bevy::asset::{AssetApp, Handle};
use bevy::camera::Camera3d;
use bevy::ecs::prelude::*;
use bevy::render::render_resource::TextureUsages;
use bevy::transform::components::Transform;

pub use asset::{EffectAsset, EffectLoadError, EffectLoader};

/// Plays an effect on this entity, placed by its `GlobalTransform`.
#[derive(Component, Clone, Debug)]
#[require(Transform)]
pub struct ParticleEffect {
    /// The effect file.
    pub effect: Handle<EffectAsset>,
    /// Also draw the effect's collider meshes (as `snowdrift run` draws
    /// them), placed with the entity. Off by default: an app usually
    /// draws its own meshes where the colliders are.
    pub draw_colliders: bool,
    /// Bumped by [`Self::restart`]: the effect starts over (no particles).
    restarts: u32,
}

impl ParticleEffect {
    /// Plays `effect`.
    pub fn new(effect: Handle<EffectAsset>) -> ParticleEffect {
        ParticleEffect {
            effect,
            draw_colliders: false,
            restarts: 0,
        }
    }

    /// Plays `effect` and draws its collider meshes too.
    pub fn with_colliders(mut self) -> ParticleEffect {
        self.draw_colliders = true;
        self
    }

    /// Starts the effect over at the next frame: its particles cleared,
    /// its clock at zero, its parameters kept.
    pub fn restart(&mut self) {
        self.restarts = self.restarts.wrapping_add(1);
    }

    pub(crate) fn restarts(&self) -> u32 {
        self.restarts
    }
}

/// Parameter values of the entity's effect, by the names in its
/// `params:`. Applied from the next step, checked as
/// `Simulation::set_param` checks them (a value the effect refuses is
/// logged, and the effect keeps its last good one).
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct EffectParams(pub BTreeMap<String, Vec<f32>>);

impl EffectParams {
    /// Sets parameter `name` (1 to 4 numbers, as its type has).
    pub fn set(&mut self, name: &str, value: &[f32]) -> &mut Self {
        self.0.insert(name.to_string(), value.to_vec());
        self
    }
}

/// What the entity's effect did, as of the newest step whose counts have
/// come back from the GPU (added to every [`ParticleEffect`] entity).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EffectStats {
    /// Live particles of every system together.
    pub live: u64,
    /// Steps run since the effect (re)started.
    pub steps: u32,
    /// Times the effect was (re)started: a new asset, a reload, a restart.
    pub starts: u32,
}

/// The stats the render world writes and the main world reads, by the
/// main world's entity.
#[derive(Resource, Clone, Default)]
pub(crate) struct SharedStats(pub Arc<Mutex<BTreeMap<Entity, EffectStats>>>);

/// snowdrift in Bevy: the effect asset and its loader, and the render
/// world's simulation and drawing (see the crate's docs).
pub struct SnowdriftPlugin;

impl Plugin for SnowdriftPlugin {
    fn build(&self, app: &mut App) {
        let stats = SharedStats::default();
        app.init_asset::<EffectAsset>()
            .init_asset_loader::<EffectLoader>()
            .insert_resource(stats.clone())
            .add_systems(Update, publish_stats)
            .add_systems(PostUpdate, depth_for_effects);
        render::build(app, stats);
    }
}

/// The render world's counts onto each effect entity's [`EffectStats`].
fn publish_stats(
    mut commands: Commands,
    shared: Res<SharedStats>,
    mut effects: Query<(Entity, Option<&mut EffectStats>), With<ParticleEffect>>,
) {
    let Ok(stats) = shared.0.lock() else {
        return;
    };
    for (entity, current) in &mut effects {
        let Some(s) = stats.get(&entity) else {
            continue;
        };
        match current {
            Some(mut c) if *c != *s => *c = *s,
            Some(_) => {}
            None => {
                commands.entity(entity).insert(*s);
            }
        }
    }
}

/// 3D cameras copy their depth for the splat and the tiles: `COPY_SRC`.
fn depth_for_effects(mut cameras: Query<&mut Camera3d>) {
    for mut camera in &mut cameras {
        let usage = TextureUsages::from_bits_truncate(camera.depth_texture_usages.0);
        if !usage.contains(TextureUsages::COPY_SRC) {
            camera.depth_texture_usages = (usage | TextureUsages::COPY_SRC).into();
        }
    }
}
