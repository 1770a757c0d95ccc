//! The render world's side: each frame the effect entities are extracted
//! (their compiled effect, transform, parameters), each is stepped on
//! Bevy's own device without waiting for the GPU, and every 3D camera
//! draws them into its view after the main pass.
//!
//! Order in a frame: `extract_effects` (ExtractSchedule), `step_effects`
//! (`RenderSystems::Prepare`: the steps' own submissions go to the queue
//! before the frame's), then per camera `draw_effects` in the `Core3d`
//! schedule right after `main_transparent_pass_3d`, into the view's main
//! texture and depth, recorded in the view's encoder.

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use bevy::app::App;
use bevy::asset::Assets;
use bevy::core_pipeline::core_3d::main_transparent_pass_3d;
use bevy::core_pipeline::schedule::{Core3d, Core3dSystems};
use bevy::ecs::prelude::*;
use bevy::log::{error, warn};
use bevy::render::renderer::{RenderContext, RenderDevice, RenderQueue, ViewQuery};
use bevy::render::view::{ExtractedView, Msaa, ViewDepthStencilTexture, ViewTarget};
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderSystems};
use bevy::time::Time;
use bevy::transform::components::GlobalTransform;
use snowdrift::Compiled;
use snowdrift::render::{AppTarget, CameraMatrices, EffectRenderer, EmbedOptions};
use snowdrift::runtime::{Gpu, Simulation};

use crate::{EffectAsset, EffectParams, EffectStats, ParticleEffect, SharedStats};

/// Steps one frame may run to catch up (a slow frame drops the rest of
/// its time rather than stall every later one).
const MAX_STEPS_PER_FRAME: u32 = 4;

pub(crate) fn build(app: &mut App, stats: SharedStats) {
    let Some(render_app) = app.get_sub_app_mut(RenderApp) else {
        return;
    };
    render_app
        .insert_resource(stats)
        .init_resource::<Extracted>()
        .init_resource::<Running>()
        .add_systems(ExtractSchedule, extract_effects)
        .add_systems(Render, step_effects.in_set(RenderSystems::Prepare))
        .add_systems(
            Core3d,
            draw_effects
                .after(main_transparent_pass_3d)
                .in_set(Core3dSystems::MainPass),
        );
}

/// One effect entity as the main world had it this frame.
struct ExtractedEffect {
    entity: Entity,
    /// `None` while the asset is loading (or failed to load the first time).
    compiled: Option<Arc<Compiled>>,
    transform: glam::Mat4,
    params: BTreeMap<String, Vec<f32>>,
    restarts: u32,
    draw_colliders: bool,
}

#[derive(Resource, Default)]
struct Extracted {
    effects: Vec<ExtractedEffect>,
    /// Seconds since the last frame.
    dt: f64,
}

/// What the render world reads of an entity that plays an effect.
type EffectQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static ParticleEffect,
        &'static GlobalTransform,
        Option<&'static EffectParams>,
    ),
>;

fn extract_effects(
    mut out: ResMut<Extracted>,
    effects: Extract<EffectQuery>,
    assets: Extract<Res<Assets<EffectAsset>>>,
    time: Extract<Res<Time>>,
) {
    out.dt = time.delta_secs_f64();
    out.effects.clear();
    for (entity, effect, transform, params) in &effects {
        out.effects.push(ExtractedEffect {
            entity,
            compiled: assets.get(&effect.effect).map(|a| a.compiled.clone()),
            transform: glam::Mat4::from_cols_array(&transform.to_matrix().to_cols_array()),
            params: params.map(|p| p.0.clone()).unwrap_or_default(),
            restarts: effect.restarts(),
            draw_colliders: effect.draw_colliders,
        });
    }
}

/// An effect playing for one entity.
struct RunningEffect {
    compiled: Arc<Compiled>,
    restarts: u32,
    sim: Simulation,
    /// Seconds of the frames' time not yet stepped.
    owed: f64,
    /// The entity's transform when the last frame's steps ended: a
    /// frame's steps move the effect from there to the new one in equal
    /// parts.
    moved_from: Option<glam::Mat4>,
    /// The parameters as last applied.
    params: BTreeMap<String, Vec<f32>>,
    starts: u32,
    /// Whether its colliders are drawn (its renderers are made so).
    draw_colliders: bool,
    /// Its renderer for each camera, made for that view's target.
    views: HashMap<Entity, ViewDraw>,
}

/// An effect's renderer for one view, and the target it was made for.
struct ViewDraw {
    renderer: EffectRenderer,
    target: TargetKey,
}

#[derive(Clone, PartialEq)]
struct TargetKey {
    size: (u32, u32),
    color: wgpu::TextureFormat,
    depth: wgpu::Texture,
}

#[derive(Resource, Default)]
struct Running {
    gpu: Option<Gpu>,
    effects: HashMap<Entity, RunningEffect>,
    /// Views already warned about (MSAA on).
    warned: Vec<Entity>,
}

fn step_effects(
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    extracted: Res<Extracted>,
    mut running: ResMut<Running>,
    views: Query<&ExtractedView>,
    shared: Res<SharedStats>,
) {
    let running = &mut *running;
    let gpu = running
        .gpu
        .get_or_insert_with(|| {
            let q: &wgpu::Queue = &queue;
            Gpu::shared(device.wgpu_device().clone(), q.clone())
        })
        .clone();
    // Despawned entities: their simulations (and GPU buffers) dropped.
    running
        .effects
        .retain(|e, _| extracted.effects.iter().any(|x| x.entity == *e));
    // A sorted effect sorts for the first camera's eye.
    let eye = views
        .iter()
        .next()
        .map(|v| glam::Vec3::from_array(v.world_from_view.translation().to_array()));
    let mut stats = BTreeMap::new();
    for x in &extracted.effects {
        let Some(compiled) = &x.compiled else {
            continue;
        };
        let stale = running
            .effects
            .get(&x.entity)
            .is_none_or(|r| !Arc::ptr_eq(&r.compiled, compiled) || r.restarts != x.restarts);
        if stale {
            let starts = running.effects.get(&x.entity).map_or(0, |r| r.starts) + 1;
            match Simulation::new(&gpu, compiled) {
                Ok(sim) => {
                    running.effects.insert(
                        x.entity,
                        RunningEffect {
                            compiled: compiled.clone(),
                            restarts: x.restarts,
                            sim,
                            owed: 0.0,
                            moved_from: None,
                            params: BTreeMap::new(),
                            starts,
                            draw_colliders: x.draw_colliders,
                            views: HashMap::new(),
                        },
                    );
                }
                Err(e) => {
                    error!("snowdrift: effect `{}` cannot start: {e}", compiled.name);
                    running.effects.remove(&x.entity);
                    continue;
                }
            }
        }
        let Some(r) = running.effects.get_mut(&x.entity) else {
            continue;
        };
        if r.params != x.params {
            for (name, value) in &x.params {
                if r.params.get(name) != Some(value)
                    && let Err(e) = r.sim.set_param(name, value)
                {
                    error!("snowdrift: effect `{}`: {e}", r.compiled.name);
                }
            }
            r.params = x.params.clone();
        }
        if r.draw_colliders != x.draw_colliders {
            r.draw_colliders = x.draw_colliders;
            r.views.clear();
        }
        if let Some(eye) = eye {
            r.sim.set_camera(eye);
        }
        let dt = r.compiled.time_step as f64;
        r.owed = (r.owed + extracted.dt).min(dt * MAX_STEPS_PER_FRAME as f64);
        // The frame's motion in equal parts, one a step (births spread
        // along it, `per_meter` and `emitter.velocity` see it step by step).
        let from = r.moved_from.unwrap_or(x.transform);
        let due = (r.owed / dt).floor().max(1.0);
        let mut k = 0.0;
        if r.owed < dt {
            r.sim.set_transform(x.transform);
        }
        while r.owed >= dt {
            k += 1.0;
            let at = snowdrift::runtime::births::transform_between(
                from,
                x.transform,
                ((k / due) as f32).min(1.0),
            );
            r.sim.set_transform(at);
            match r.sim.try_step(dt as f32) {
                Ok(true) => {
                    r.owed -= dt;
                    r.moved_from = Some(at);
                }
                // The readback it decides with has not arrived: next frame.
                Ok(false) => break,
                Err(e) => {
                    error!("snowdrift: effect `{}`: {e}", r.compiled.name);
                    break;
                }
            }
        }
        stats.insert(
            x.entity,
            EffectStats {
                live: r.sim.live(),
                steps: r.sim.steps(),
                starts: r.starts,
            },
        );
    }
    if let Ok(mut shared) = shared.0.lock() {
        *shared = stats;
    }
}

fn draw_effects(
    view: ViewQuery<(
        Entity,
        &ExtractedView,
        &ViewTarget,
        &ViewDepthStencilTexture,
        Option<&Msaa>,
    )>,
    mut running: ResMut<Running>,
    mut ctx: RenderContext,
) {
    let (view_entity, extracted, target, depth, msaa) = view.into_inner();
    let running = &mut *running;
    if running.effects.is_empty() {
        return;
    }
    if msaa.is_some_and(|m| m.samples() > 1) {
        if !running.warned.contains(&view_entity) {
            running.warned.push(view_entity);
            warn!(
                "snowdrift: a camera with MSAA on draws no effects: give it `Msaa::Off` (the \
                 splat and the tiles read its depth, which a multisampled texture cannot give)"
            );
        }
        return;
    }
    let Some(gpu) = running.gpu.clone() else {
        return;
    };
    let depth_texture: &wgpu::Texture = depth.texture();
    let main: &wgpu::Texture = target.main_texture();
    let key = TargetKey {
        size: (main.width(), main.height()),
        color: target.main_texture_format(),
        depth: depth_texture.clone(),
    };
    let camera = camera_of(extracted);
    let color_view: &wgpu::TextureView = target.main_texture_view();
    let depth_view = depth_texture.create_view(&Default::default());
    let encoder = ctx.command_encoder();
    for r in running.effects.values_mut() {
        let app_target = AppTarget {
            size: key.size,
            color: key.color,
            depth: Some(&key.depth),
            reversed_depth: true,
        };
        let stale = r.views.get(&view_entity).is_none_or(|v| v.target != key);
        if stale {
            let options = EmbedOptions {
                colliders: r.draw_colliders,
                ..EmbedOptions::default()
            };
            match EffectRenderer::new(&gpu, &r.compiled, app_target, &options) {
                Ok(renderer) => {
                    r.views.insert(
                        view_entity,
                        ViewDraw {
                            renderer,
                            target: key.clone(),
                        },
                    );
                }
                Err(e) => {
                    error!("snowdrift: effect `{}` cannot draw: {e}", r.compiled.name);
                    continue;
                }
            }
        }
        let Some(v) = r.views.get_mut(&view_entity) else {
            continue;
        };
        // Over what Bevy drew: its colour and depth loaded and kept.
        if let Err(e) =
            v.renderer
                .draw_over(encoder, &r.sim, &camera, color_view, Some(&depth_view))
        {
            error!("snowdrift: effect `{}`: {e}", r.compiled.name);
        }
    }
}

/// The view's camera as snowdrift's matrices (Bevy's own projection:
/// infinite reverse-Z).
fn camera_of(view: &ExtractedView) -> CameraMatrices {
    let world_from_view =
        glam::Mat4::from_cols_array(&view.world_from_view.to_matrix().to_cols_array());
    CameraMatrices {
        view: world_from_view.inverse(),
        proj: glam::Mat4::from_cols_array(&view.clip_from_view.to_cols_array()),
        eye: world_from_view.w_axis.truncate(),
    }
}
