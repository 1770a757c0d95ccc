//! The camera: a perspective view, the sprite plane's right/up vectors, a
//! default view that frames a scene's bounds, the command line's camera,
//! size and background arguments, and an orbit camera (pure math, for the
//! window that comes later).

use glam::{Mat4, Vec3};

/// The uniform the sprite shader reads at group 1 binding 0
/// (`struct Camera { view_proj, right, up }`), 96 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CameraUniform {
    pub view_proj: [[f32; 4]; 4],
    pub right: [f32; 4],
    pub up: [f32; 4],
}

/// A perspective camera looking from `eye` at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Width over height.
    pub aspect: f32,
    pub near: f32,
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

    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.view_up())
    }

    /// Projection to wgpu's clip space (depth 0..1).
    pub fn proj(&self) -> Mat4 {
        // wgpu: NDC y up, depth 0..1 (the Direct3D convention).
        glam::camera::rh::proj::directx::perspective(self.fov_y, self.aspect, self.near, self.far)
    }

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

    pub fn uniform(&self) -> CameraUniform {
        let (r, u) = self.right_up();
        CameraUniform {
            view_proj: self.view_proj().to_cols_array_2d(),
            right: [r.x, r.y, r.z, 0.0],
            up: [u.x, u.y, u.z, 0.0],
        }
    }
}

/// An axis-aligned box; `empty()` until a point is added.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn empty() -> Aabb {
        Aabb {
            min: Vec3::splat(f32::INFINITY),
            max: Vec3::splat(f32::NEG_INFINITY),
        }
    }

    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Adds a point; non-finite points are ignored.
    pub fn add(&mut self, p: Vec3) {
        if p.is_finite() {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }

    pub fn add_box(&mut self, center: Vec3, half: Vec3) {
        self.add(center - half.abs());
        self.add(center + half.abs());
    }

    pub fn union(&mut self, other: &Aabb) {
        if !other.is_empty() {
            self.add(other.min);
            self.add(other.max);
        }
    }

    pub fn center(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            (self.min + self.max) * 0.5
        }
    }

    pub fn size(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// The box holding all but the outermost `1 - keep` of `points` on each
    /// axis (a few strays do not shrink the picture to a dot).
    pub fn robust(points: &[Vec3], keep: f32) -> Aabb {
        let mut out = Aabb::empty();
        let finite: Vec<Vec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
        if finite.is_empty() {
            return out;
        }
        let cut = ((1.0 - keep.clamp(0.0, 1.0)) * 0.5 * finite.len() as f32) as usize;
        let axis = |f: fn(&Vec3) -> f32| {
            let mut v: Vec<f32> = finite.iter().map(f).collect();
            v.sort_by(f32::total_cmp);
            (
                v[cut.min(v.len() - 1)],
                v[v.len() - 1 - cut.min(v.len() - 1)],
            )
        };
        let (x0, x1) = axis(|p| p.x);
        let (y0, y1) = axis(|p| p.y);
        let (z0, z1) = axis(|p| p.z);
        out.add(Vec3::new(x0, y0, z0));
        out.add(Vec3::new(x1, y1, z1));
        out
    }
}

/// `--camera EYE_X,EYE_Y,EYE_Z[:TARGET_X,TARGET_Y,TARGET_Z]`: the eye, and
/// the target when given.
pub fn parse_camera(s: &str) -> Result<(Vec3, Option<Vec3>), String> {
    let (eye, target) = match s.split_once(':') {
        Some((e, t)) => (e, Some(t)),
        None => (s, None),
    };
    let eye = parse_vec3(eye).map_err(|e| {
        format!("--camera `{s}`: the eye {e}; write EYE_X,EYE_Y,EYE_Z[:TARGET_X,TARGET_Y,TARGET_Z]")
    })?;
    let target = target
        .map(|t| {
            parse_vec3(t).map_err(|e| {
                format!(
                    "--camera `{s}`: the target {e}; write EYE_X,EYE_Y,EYE_Z[:TARGET_X,TARGET_Y,TARGET_Z]"
                )
            })
        })
        .transpose()?;
    if let Some(t) = target
        && (t - eye).length() < 1e-6
    {
        return Err(format!(
            "--camera `{s}`: the eye and the target are the same point"
        ));
    }
    Ok((eye, target))
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("`{s}` needs three numbers, got {}", parts.len()));
    }
    let mut v = [0.0f32; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{p}` is not a number"))?;
    }
    Ok(Vec3::from_array(v))
}

/// The largest side `--size` accepts before the device is asked (the
/// device's `max_texture_dimension_2d` is checked at run time as well).
pub const MAX_SIDE: u32 = 16384;

/// The most pixels `--size` accepts: 2^26 (8192x8192, 256 MiB of RGBA8,
/// which the renderer holds in a target, a depth buffer and a readback).
pub const MAX_PIXELS: u64 = 1 << 26;

/// `--size WxH`, e.g. `640x360`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--size `{s}`: write WIDTHxHEIGHT in pixels, e.g. 640x360");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w == 0 || h == 0 {
        return Err(format!(
            "--size `{s}`: width and height must be at least 1 pixel"
        ));
    }
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(format!("--size `{s}`: at most {MAX_SIDE} pixels a side"));
    }
    if w as u64 * h as u64 > MAX_PIXELS {
        return Err(format!(
            "--size `{s}`: at most {MAX_PIXELS} pixels in all (8192x8192); a picture is read \
             back whole, 4 bytes a pixel"
        ));
    }
    Ok((w, h))
}

/// Checks a size against the device's largest 2D texture.
pub fn check_size_for_device(size: (u32, u32), max_side: u32) -> Result<(), String> {
    if size.0 > max_side || size.1 > max_side {
        return Err(format!(
            "--size {}x{}: this device draws at most {max_side} pixels a side",
            size.0, size.1
        ));
    }
    Ok(())
}

/// `--background R,G,B` with each channel in 0..1.
pub fn parse_background(s: &str) -> Result<[f32; 3], String> {
    let v = parse_vec3(s).map_err(|e| format!("--background `{s}`: {e}; write R,G,B in 0..1"))?;
    if v.min_element() < 0.0 || v.max_element() > 1.0 {
        return Err(format!(
            "--background `{s}`: each channel must be between 0 and 1"
        ));
    }
    Ok(v.to_array())
}

/// An orbit camera: yaw and pitch around a target at a distance. Dragging
/// orbits, scrolling zooms, reset goes back to where it started.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    /// Radians around +Y; 0 looks from +Z.
    pub yaw: f32,
    /// Radians above the horizon.
    pub pitch: f32,
    pub distance: f32,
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
            home: (
                camera.target,
                yaw,
                pitch.clamp(-MAX_PITCH, MAX_PITCH),
                distance,
            ),
        }
    }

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

    pub fn reset(&mut self) {
        (self.target, self.yaw, self.pitch, self.distance) = self.home;
    }

    pub fn camera(&self, aspect: f32) -> Camera {
        Camera::look_at(self.eye(), self.target, aspect)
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
    fn robust_bounds_drop_strays() {
        let mut pts: Vec<Vec3> = (0..1000).map(|i| Vec3::splat(i as f32 / 1000.0)).collect();
        pts.push(Vec3::splat(1e6));
        pts.push(Vec3::splat(f32::NAN));
        let b = Aabb::robust(&pts, 0.99);
        assert!(b.max.x < 1.0 && b.min.x >= 0.0, "{b:?}");
        assert!(Aabb::robust(&[], 0.99).is_empty());
    }

    #[test]
    fn camera_arguments() {
        assert_eq!(parse_camera("1,2,3"), Ok((Vec3::new(1.0, 2.0, 3.0), None)));
        assert_eq!(
            parse_camera("1, 2, 3:0,1.5,0"),
            Ok((Vec3::new(1.0, 2.0, 3.0), Some(Vec3::new(0.0, 1.5, 0.0))))
        );
        for bad in [
            "",
            "1,2",
            "1,2,3,4",
            "1,2,x",
            "1,2,3:",
            "1,2,3:4,5",
            "inf,0,0",
            "1,1,1:1,1,1",
        ] {
            let e = parse_camera(bad).unwrap_err();
            assert!(e.starts_with("--camera"), "{bad}: {e}");
        }
    }

    #[test]
    fn size_arguments() {
        assert_eq!(parse_size("640x360"), Ok((640, 360)));
        assert_eq!(parse_size("1X1"), Ok((1, 1)));
        for bad in [
            "", "640", "640x", "x360", "0x360", "640x0", "-1x5", "1.5x2", "99999x10",
        ] {
            let e = parse_size(bad).unwrap_err();
            assert!(e.starts_with("--size"), "{bad}: {e}");
        }
        assert!(parse_size("0x1").unwrap_err().contains("at least 1"));
        assert!(parse_size("100000x1").unwrap_err().contains("at most"));
        assert!(check_size_for_device((8192, 100), 8192).is_ok());
        assert!(
            check_size_for_device((8193, 100), 8192)
                .unwrap_err()
                .contains("8192")
        );
    }

    #[test]
    fn background_arguments() {
        assert_eq!(parse_background("0,0.5,1"), Ok([0.0, 0.5, 1.0]));
        for bad in ["", "0,0", "1,1,2", "-0.1,0,0", "a,b,c"] {
            let e = parse_background(bad).unwrap_err();
            assert!(e.starts_with("--background"), "{bad}: {e}");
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
