//! The perspective camera (wgpu's clip space), the view that frames a
//! box, and an orbit camera for the window (pure math).

use glam::{Mat4, Vec3};

use super::Aabb;
use crate::structs::CameraUniform;

/// A perspective camera looking from `eye` at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Where the camera is.
    pub eye: Vec3,
    /// The point it looks at.
    pub target: Vec3,
    /// World up (+Y unless set); another perpendicular is used when the
    /// camera looks along it.
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Width over height.
    pub aspect: f32,
    /// Distance to the near clip plane.
    pub near: f32,
    /// Distance to the far clip plane.
    pub far: f32,
}

/// The default vertical field of view: 45 degrees.
pub const DEFAULT_FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

impl Camera {
    /// A camera at `eye` looking at `target` with +Y up, clip planes sized
    /// to the distance between them.
    pub fn look_at(eye: Vec3, target: Vec3, aspect: f32) -> Camera {
        let dist = (target - eye).length().max(1e-3);
        Camera {
            eye,
            target,
            up: Vec3::Y,
            fov_y: DEFAULT_FOV_Y,
            aspect,
            near: (dist * 0.01).max(1e-3),
            far: dist * 100.0 + 100.0,
        }
    }

    /// A view that shows all of `bounds` from the front, a little above.
    pub fn framing(bounds: &Aabb, aspect: f32) -> Camera {
        let center = bounds.center();
        let radius = (bounds.size().length() * 0.5).max(0.25);
        // The narrower of the two fields of view decides the distance.
        let half_v = DEFAULT_FOV_Y * 0.5;
        let half_h = (half_v.tan() * aspect).atan();
        let half = half_v.min(half_h);
        let dist = radius / half.sin() * 1.05;
        let dir = Vec3::new(0.0, 0.3, 1.0).normalize();
        Camera::look_at(center + dir * dist, center, aspect)
    }

    /// The camera's view up (not parallel to the view direction).
    fn view_up(&self) -> Vec3 {
        let fwd = (self.target - self.eye).normalize_or(Vec3::NEG_Z);
        if fwd.cross(self.up).length_squared() < 1e-8 {
            // Looking straight up or down: any perpendicular will do.
            if fwd.cross(Vec3::Z).length_squared() > 1e-8 {
                Vec3::Z
            } else {
                Vec3::X
            }
        } else {
            self.up
        }
    }

    /// View from world (right-handed, looking down -Z).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.view_up())
    }

    /// Projection to wgpu's clip space (depth 0..1).
    pub fn proj(&self) -> Mat4 {
        // wgpu: NDC y up, depth 0..1 (the Direct3D convention).
        glam::camera::rh::proj::directx::perspective(self.fov_y, self.aspect, self.near, self.far)
    }

    /// Clip from world: [`Self::proj`] times [`Self::view`].
    pub fn view_proj(&self) -> Mat4 {
        self.proj() * self.view()
    }

    /// The sprite plane: camera right and up in world space (unit length).
    pub fn right_up(&self) -> (Vec3, Vec3) {
        let fwd = (self.target - self.eye).normalize_or(Vec3::NEG_Z);
        let right = fwd.cross(self.view_up()).normalize();
        let up = right.cross(fwd).normalize();
        (right, up)
    }

    /// The uniform the sprite, splat and solid shaders read.
    pub fn uniform(&self) -> CameraUniform {
        let (r, u) = self.right_up();
        CameraUniform {
            view_proj: self.view_proj().to_cols_array_2d(),
            right: [r.x, r.y, r.z, 0.0],
            up: [u.x, u.y, u.z, 0.0],
            depth: depth_row(self.view_proj()),
        }
    }
}

/// [`CameraUniform::depth`] of `view_proj`: its inverse's last row (pure).
pub fn depth_row(view_proj: Mat4) -> [f32; 4] {
    view_proj.inverse().row(3).to_array()
}

/// An orbit camera: yaw and pitch around a target at a distance. Dragging
/// orbits, scrolling zooms, reset goes back to where it started.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// The point orbited and looked at.
    pub target: Vec3,
    /// Radians around +Y; 0 looks from +Z.
    pub yaw: f32,
    /// Radians above the horizon.
    pub pitch: f32,
    /// Distance from the target to the eye.
    pub distance: f32,
    /// The vertical field of view, radians: the camera's it started from
    /// (an effect's `view: View(fov: ..)`), kept as it orbits.
    pub fov_y: f32,
    home: (Vec3, f32, f32, f32),
}

/// Pitch stays short of straight up or down.
const MAX_PITCH: f32 = 1.55;

impl Orbit {
    /// The orbit that sees what `camera` sees from where it stands.
    pub fn from_camera(camera: &Camera) -> Orbit {
        let offset = camera.eye - camera.target;
        let distance = offset.length().max(1e-3);
        let pitch = (offset.y / distance).clamp(-1.0, 1.0).asin();
        let yaw = offset.x.atan2(offset.z);
        Orbit {
            target: camera.target,
            yaw,
            pitch: pitch.clamp(-MAX_PITCH, MAX_PITCH),
            distance,
            fov_y: camera.fov_y,
            home: (
                camera.target,
                yaw,
                pitch.clamp(-MAX_PITCH, MAX_PITCH),
                distance,
            ),
        }
    }

    /// Where the eye is now.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + Vec3::new(sy * cp, sp, cy * cp) * self.distance
    }

    /// A drag of `dx`, `dy` pixels in a window `height` pixels tall: half a
    /// turn per window height.
    pub fn drag(&mut self, dx: f32, dy: f32, height: f32) {
        let per_pixel = std::f32::consts::PI / height.max(1.0);
        self.yaw -= dx * per_pixel;
        self.pitch = (self.pitch + dy * per_pixel).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Scrolling `lines` (positive: toward the target) zooms by 10% a line.
    pub fn scroll(&mut self, lines: f32) {
        self.distance = (self.distance * 0.9f32.powf(lines)).clamp(1e-2, 1e5);
    }

    /// Back to the target, angles and distance it started with.
    pub fn reset(&mut self) {
        (self.target, self.yaw, self.pitch, self.distance) = self.home;
    }

    /// The camera at [`Self::eye`] looking at the target ([`Camera::look_at`])
    /// with the field of view it started with.
    pub fn camera(&self, aspect: f32) -> Camera {
        let mut c = Camera::look_at(self.eye(), self.target, aspect);
        c.fov_y = self.fov_y;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(c: &Camera, p: Vec3) -> Vec3 {
        let v = c.view_proj() * p.extend(1.0);
        v.truncate() / v.w
    }

    #[test]
    fn the_target_is_in_the_middle_of_the_picture() {
        let c = Camera::look_at(
            Vec3::new(3.0, 2.0, 5.0),
            Vec3::new(0.0, 1.0, 0.0),
            16.0 / 9.0,
        );
        let p = clip(&c, c.target);
        assert!(p.x.abs() < 1e-5 && p.y.abs() < 1e-5, "{p}");
        assert!(p.z > 0.0 && p.z < 1.0, "depth {}", p.z);
        let (r, u) = c.right_up();
        assert!((r.length() - 1.0).abs() < 1e-5 && (u.length() - 1.0).abs() < 1e-5);
        assert!(r.dot(u).abs() < 1e-5);
        // Right is to the right on screen, up is up.
        assert!(clip(&c, c.target + r * 0.1).x > 0.0);
        assert!(clip(&c, c.target + u * 0.1).y > 0.0);
    }

    #[test]
    fn an_orbit_keeps_the_field_of_view_it_started_with() {
        let mut c = Camera::look_at(Vec3::new(0.0, 5.0, 36.0), Vec3::new(0.0, 12.0, 0.0), 1.5);
        c.fov_y = 50f32.to_radians();
        let mut o = Orbit::from_camera(&c);
        let same = o.camera(1.5);
        assert!(
            (same.eye - c.eye).length() < 1e-3,
            "{} vs {}",
            same.eye,
            c.eye
        );
        assert_eq!(same.fov_y, c.fov_y);
        o.drag(40.0, -10.0, 300.0);
        assert_eq!(o.camera(1.5).fov_y, c.fov_y);
    }

    #[test]
    fn looking_straight_down_still_has_a_right_vector() {
        let c = Camera::look_at(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, 1.0);
        let (r, u) = c.right_up();
        assert!(r.is_finite() && u.is_finite());
        assert!(clip(&c, Vec3::ZERO).is_finite());
    }

    #[test]
    fn framing_shows_every_corner_of_the_bounds() {
        let mut b = Aabb::empty();
        b.add_box(Vec3::new(0.0, 2.0, 0.0), Vec3::new(3.0, 2.0, 1.0));
        for aspect in [16.0 / 9.0, 1.0, 0.5] {
            let c = Camera::framing(&b, aspect);
            for i in 0..8 {
                let corner = Vec3::new(
                    if i & 1 == 0 { b.min.x } else { b.max.x },
                    if i & 2 == 0 { b.min.y } else { b.max.y },
                    if i & 4 == 0 { b.min.z } else { b.max.z },
                );
                let p = clip(&c, corner);
                assert!(
                    p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && p.z > 0.0 && p.z < 1.0,
                    "aspect {aspect}: corner {corner} at {p}"
                );
            }
        }
    }

    #[test]
    fn orbit_round_trips_drags_zooms_and_resets() {
        let c = Camera::look_at(Vec3::new(2.0, 3.0, 6.0), Vec3::new(0.0, 1.0, 0.0), 1.5);
        let mut o = Orbit::from_camera(&c);
        assert!(
            (o.eye() - c.eye).length() < 1e-4,
            "{} vs {}",
            o.eye(),
            c.eye
        );
        let d = o.distance;
        // A full window-height drag sideways is half a turn: the eye goes
        // to the other side of the target, at the same distance.
        o.drag(600.0, 0.0, 600.0);
        let e = o.eye();
        assert!(((e - o.target).length() - d).abs() < 1e-3);
        assert!(
            (e.x + c.eye.x).abs() < 1e-3 && (e.z + c.eye.z).abs() < 1e-3,
            "{e}"
        );
        // Pitch never flips over the pole.
        o.drag(0.0, 1e6, 600.0);
        assert!(o.pitch <= MAX_PITCH);
        assert!(o.camera(1.0).right_up().0.is_finite());
        o.scroll(1.0);
        assert!((o.distance - d * 0.9).abs() < 1e-4);
        o.scroll(-1e9);
        assert!(o.distance <= 1e5);
        o.reset();
        assert!((o.eye() - c.eye).length() < 1e-4);
    }
}
