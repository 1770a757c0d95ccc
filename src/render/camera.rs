//! The command line's camera, size and background arguments. The camera
//! itself is pure geometry in [`crate::scene`] (re-exported here).

use glam::Vec3;

pub use crate::scene::{Aabb, Camera, DEFAULT_FOV_Y, Orbit};
pub use crate::structs::CameraUniform;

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
