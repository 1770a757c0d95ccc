//! The scene as geometry, pure Rust with no GPU: the box around an effect
//! (its emitters and closed colliders, pulled down onto a ground plane)
//! and the perspective camera that frames it.
//!
//! It sits below both the runtime and the renderer: the runtime's sort
//! measures distances from [`default_eye`] until the app sets a camera,
//! and the renderer frames the same box (grown by a probe run) for its
//! default view. Neither layer reaches into the other for it.

mod bounds;
mod camera;

pub use bounds::colliders;
pub use bounds::{Aabb, drop_onto_planes, scene_bounds};
pub use camera::{Camera, DEFAULT_FOV_Y, Orbit, depth_row};

/// The box a default view frames before any particle has moved: the
/// scene of every system ([`scene_bounds`]) dropped onto its ground
/// planes, or the unit box around the origin when the effect has nothing
/// to frame.
pub fn framed_bounds<'a>(systems: impl IntoIterator<Item = &'a crate::ir::System> + Clone) -> Aabb {
    let mut bounds = scene_bounds(systems.clone());
    drop_onto_planes(systems, &mut bounds);
    if bounds.is_empty() {
        bounds.add_box(glam::Vec3::ZERO, glam::Vec3::ONE);
    }
    bounds
}

/// The eye a sorted effect measures distances from until the app sets a
/// camera: the effect's `view` eye, else the eye of [`Camera::framing`]
/// of [`framed_bounds`] (square aspect; no probe run, so no GPU needed).
pub fn default_eye<'a>(
    view: Option<&crate::ir::View>,
    systems: impl IntoIterator<Item = &'a crate::ir::System> + Clone,
) -> glam::Vec3 {
    match view {
        Some(v) => glam::Vec3::from_array(v.eye),
        None => Camera::framing(&framed_bounds(systems), 1.0).eye,
    }
}
