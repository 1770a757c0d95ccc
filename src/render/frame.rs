//! How every system of an effect is drawn into one colour and depth
//! target, whoever owns it: the offscreen [`super::Renderer`] (its own
//! HDR target) and [`super::EffectRenderer`] (an app's). A frame has two
//! parts, in this order:
//!
//! 1. [`SystemDraws::draw_quads`], inside the render pass that draws what
//!    is in front of and behind the sprites (the colliders, or the app's
//!    meshes): the systems drawn by [`DrawPath::Quads`];
//! 2. [`SystemDraws::composite`], after that pass, in the same encoder:
//!    the soft quads (`soft:`), in a pass of their own over a copy of the
//!    depth ([`super::draw_path::SoftDepth`]), then the compute paths
//!    ([`DrawPath::Splat`], [`DrawPath::Tiles`]), which read the pass's
//!    depth and composite onto its colour.
//!
//! Both read the group 0 each system's quads bind over the buffer its last
//! step wrote ([`SystemDraws::groups`], made once per frame).

use super::RenderError;
use super::draw_path::{Cuts, DrawPath, SoftDepth};
use super::gpu::DrawPaths;
use super::splat::SplatPath;
use super::tiles::TilesPath;
use crate::codegen::Compiled;
use crate::runtime::pipelines::{DepthTarget, RenderPipeline};
use crate::runtime::{Gpu, RunningSystem};

/// The target the systems are drawn into: its size, colour format and
/// depth. The compute paths depth-test against `depth`'s texture (copied
/// each frame, so it needs `COPY_SRC` and a copyable format such as
/// `Depth32Float`) when `drawn_first` says something is drawn into it
/// before the sprites.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DrawTarget<'a> {
    pub(crate) size: (u32, u32),
    pub(crate) color: wgpu::TextureFormat,
    pub(crate) depth: Option<DepthTarget>,
    pub(crate) drawn_first: Option<&'a wgpu::Texture>,
}

/// One system's sprite pipeline and its group 1 (the camera, the texture).
struct Sprites {
    pipeline: RenderPipeline,
    camera_group: wgpu::BindGroup,
}

/// How one system of the effect is drawn.
struct SystemDraw {
    /// Its index among the simulation's systems.
    system: usize,
    /// Its name.
    name: String,
    /// The path it is drawn by (resolved).
    path: DrawPath,
    /// Soft quads: drawn after the scene's pass, over its depth's copy.
    soft: bool,
    sprites: Sprites,
    /// The compute splat, when drawn by [`DrawPath::Splat`].
    splat: Option<SplatPath>,
    /// The tile compositor, when drawn by [`DrawPath::Tiles`].
    tiles: Option<TilesPath>,
}

/// Every system that renders, in file order, ready for one target.
pub(crate) struct SystemDraws {
    draws: Vec<SystemDraw>,
    /// The middle of the effect's scene, what an `order: Weighted`
    /// sample's weight is measured from.
    centre: glam::Vec3,
    /// The scene's depth that soft sprites read, when any system has them.
    soft_depth: Option<SoftDepth>,
}

/// A frame's group 0 of each system's quads, and how many it draws.
pub(crate) struct FrameGroups(Vec<(wgpu::BindGroup, u32)>);

impl SystemDraws {
    /// The pipelines of every system of `compiled` that renders, each by
    /// the path `paths` asks for it (resolved: [`DrawPath::resolve`]), for
    /// `target`, drawing with `camera`. A system whose path needs a depth
    /// the target does not have is an error naming it. Fails with
    /// [`RenderError::NoSprites`] when no system renders. Allocates each
    /// system's sprite pipeline and group, and its compute path's
    /// pipelines and buffers; submits nothing.
    pub(crate) fn new(
        gpu: &Gpu,
        compiled: &Compiled,
        paths: &DrawPaths,
        target: DrawTarget<'_>,
        camera: &wgpu::Buffer,
    ) -> Result<SystemDraws, RenderError> {
        if let Some((name, _)) = paths
            .systems
            .iter()
            .find(|(n, _)| compiled.system(n).is_none())
        {
            let known: Vec<&str> = compiled.systems.iter().map(|s| s.name()).collect();
            return Err(RenderError::Path(format!(
                "no system `{name}` to draw; this effect has: {}",
                known.join(", ")
            )));
        }
        let any_soft = compiled.systems.iter().any(|c| c.ir.soft().is_some());
        let soft_depth = match (any_soft, target.depth) {
            (false, _) => None,
            (true, Some(depth)) => {
                Some(SoftDepth::new(gpu, target.size, depth, target.drawn_first))
            }
            (true, None) => {
                return Err(RenderError::Path(
                    "soft sprites fade against the target's depth: give the target a depth \
                     texture, or remove `soft`"
                        .into(),
                ));
            }
        };
        let mut draws = Vec::new();
        for (i, c) in compiled.systems.iter().enumerate() {
            let soft_view = soft_depth.as_ref().map(|s| &s.view);
            let Some((pipeline, camera_group)) = super::texture::sprite_pipeline(
                gpu,
                c,
                target.color,
                target.depth,
                camera,
                soft_view,
            )?
            else {
                continue;
            };
            let soft = c.ir.soft().is_some();
            let asked = paths.of(c.name());
            let path = match (asked, target.depth) {
                // Without a depth target the compute paths have nothing to
                // composite in: `Auto` draws quads there.
                (DrawPath::Auto, None) => DrawPath::Quads,
                (p, _) => p.resolve(c)?,
            };
            let compute = |what: &str| match target.depth {
                Some(depth) => Ok((depth, target.drawn_first)),
                None => Err(RenderError::Path(format!(
                    "system `{}` is drawn by the {what}, which composites with a depth \
                     attachment: give the target a depth texture, or draw it by quads",
                    c.name()
                ))),
            };
            let (size, color) = (target.size, target.color);
            let splat = match path {
                DrawPath::Splat => Some(SplatPath::new(
                    gpu,
                    c,
                    size,
                    color,
                    compute("splat")?,
                    camera,
                    soft_view,
                )?),
                _ => None,
            };
            let tiles = match path {
                DrawPath::Tiles => Some(TilesPath::new(
                    gpu,
                    c,
                    size,
                    color,
                    compute("tiles")?,
                    camera,
                    paths.tile_form,
                )?),
                _ => None,
            };
            draws.push(SystemDraw {
                system: i,
                name: c.name().to_string(),
                path,
                soft: soft && path == DrawPath::Quads,
                sprites: Sprites {
                    pipeline,
                    camera_group,
                },
                splat,
                tiles,
            });
        }
        if draws.is_empty() {
            return Err(RenderError::NoSprites);
        }
        let centre = crate::scene::scene_bounds(compiled.irs()).center();
        Ok(SystemDraws {
            draws,
            centre,
            soft_depth,
        })
    }

    /// How each system that renders is drawn, by name, in file order.
    pub(crate) fn paths(&self) -> Vec<(&str, DrawPath)> {
        self.draws
            .iter()
            .map(|d| (d.name.as_str(), d.path))
            .collect()
    }

    /// How system `name` is drawn; `None` when it does not render.
    pub(crate) fn path(&self, name: &str) -> Option<DrawPath> {
        self.draws.iter().find(|d| d.name == name).map(|d| d.path)
    }

    /// The tile compositor of system `name`, when it is drawn by one.
    pub(crate) fn tiles_of(&self, name: &str) -> Option<&TilesPath> {
        self.draws
            .iter()
            .find(|d| d.name == name)
            .and_then(|d| d.tiles.as_ref())
    }

    /// Whether any system's sprites write depth (only opaque ones do).
    pub(crate) fn writes_depth(&self) -> bool {
        self.draws
            .iter()
            .any(|d| d.sprites.pipeline.state.depth_write)
    }

    /// This frame's group 0 of each system's quads, over the buffer its
    /// last step wrote (the registry's roles). Creates a bind group per
    /// system; fails when `systems` is not the effect these draws were made
    /// for.
    pub(crate) fn groups(&self, systems: &[RunningSystem]) -> Result<FrameGroups, RenderError> {
        let mut groups = Vec::with_capacity(self.draws.len());
        for d in &self.draws {
            let sys = self.system(systems, d)?;
            let group = sys
                .render_bind_group(&d.sprites.pipeline)
                .map_err(RenderError::runtime)?
                .ok_or(RenderError::NoSprites)?;
            groups.push((group, sys.draw_instances()));
        }
        Ok(FrameGroups(groups))
    }

    /// Records the systems drawn by quads into `pass` (the compute paths
    /// draw in [`Self::composite`]). Sets the pass's pipeline and groups 0
    /// and 1.
    pub(crate) fn draw_quads(&self, pass: &mut wgpu::RenderPass<'_>, groups: &FrameGroups) {
        self.record_quads(pass, groups, |d| {
            d.splat.is_none() && d.tiles.is_none() && !d.soft
        });
    }

    /// Records the quads of the systems `which` picks into `pass`.
    fn record_quads(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        groups: &FrameGroups,
        which: impl Fn(&SystemDraw) -> bool,
    ) {
        for (d, (group, instances)) in self.draws.iter().zip(&groups.0) {
            if which(d) && *instances > 0 {
                pass.set_pipeline(&d.sprites.pipeline.pipeline);
                pass.set_bind_group(0, group, &[]);
                pass.set_bind_group(1, &d.sprites.camera_group, &[]);
                let per_instance = d.sprites.pipeline.state.vertices_per_instance;
                pass.draw(0..per_instance, 0..*instances);
            }
        }
    }

    /// Records the compute paths after the pass that drew the scene into
    /// `targets` (colour, depth): each splats or bins its sprites, testing
    /// the scene's depth, and composites onto the colour in a render pass
    /// of its own. An `order: Weighted` sample's weight reaches its least
    /// at twice the distance from `eye` to the middle of the effect's
    /// scene (so the scene spans the weights, whatever the camera looks
    /// at). Writes the paths' uniforms and draw arguments through the
    /// queue.
    // The frame's parts, as `draw` has them, plus where to cut them.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn composite(
        &self,
        gpu: &Gpu,
        systems: &[RunningSystem],
        enc: &mut wgpu::CommandEncoder,
        groups: &FrameGroups,
        targets: (&wgpu::TextureView, &wgpu::TextureView),
        eye: glam::Vec3,
        cuts: &mut Cuts<'_>,
    ) -> Result<(), RenderError> {
        if let Some(soft) = &self.soft_depth {
            // Soft quads (and the quads a compute path falls back to): over
            // a copy of the scene's depth, in a pass of their own that
            // still tests the attachment.
            soft.copy(enc);
        }
        if self.draws.iter().any(|d| d.soft) {
            let mut pass =
                super::draw_path::overlay_pass(enc, "soft sprites", targets.0, Some(targets.1));
            self.record_quads(&mut pass, groups, |d| d.soft);
        }
        let weight_depth = 2.0 * eye.distance(self.centre);
        for (d, (group, _)) in self.draws.iter().zip(&groups.0) {
            let sys = self.system(systems, d)?;
            if let Some(s) = &d.splat {
                s.set_weight_depth(gpu, weight_depth);
                s.encode(gpu, sys, enc, targets)?;
                cuts.cut("splat", enc);
            }
            if let Some(t) = &d.tiles {
                let quads = (&d.sprites.pipeline, group, &d.sprites.camera_group);
                t.encode(gpu, sys, enc, targets, quads, cuts)?;
            }
        }
        Ok(())
    }

    /// Whether a frame needs [`Self::composite`] (some system is drawn by a
    /// compute path).
    pub(crate) fn composites(&self) -> bool {
        self.draws
            .iter()
            .any(|d| d.splat.is_some() || d.tiles.is_some() || d.soft)
    }

    fn system<'s>(
        &self,
        systems: &'s [RunningSystem],
        d: &SystemDraw,
    ) -> Result<&'s RunningSystem, RenderError> {
        systems.get(d.system).ok_or_else(|| {
            RenderError::Gpu(format!(
                "the simulation has {} systems; these draws are for system {} (`{}`): \
                 draw the simulation of the effect they were made for",
                systems.len(),
                d.system + 1,
                d.name
            ))
        })
    }
}
