//! Writes `pipelines/textures/flake.png`: a 32x32 soft six-armed snowflake
//! (white, straight alpha), the sprite texture a shipped effect uses.
//!
//! `cargo run --example make_flake` (feature `images`). Deterministic: the
//! same bytes every run.

use std::f32::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    const N: u32 = 32;
    let img = image::RgbaImage::from_fn(N, N, |x, y| {
        // Pixel centre in -1..1.
        let px = (x as f32 + 0.5) / N as f32 * 2.0 - 1.0;
        let py = (y as f32 + 0.5) / N as f32 * 2.0 - 1.0;
        let r = (px * px + py * py).sqrt();
        let theta = py.atan2(px);
        // Distance to the nearest of six arms (angular, scaled by radius).
        let sector = PI / 3.0;
        let off = (theta.rem_euclid(sector) - sector / 2.0).abs();
        let arm_dist = (sector / 2.0 - off) * r;
        let arm = (1.0 - arm_dist / 0.09).clamp(0.0, 1.0) * (1.0 - r).clamp(0.0, 1.0);
        // A soft core so the flake reads at a few pixels too.
        let core = (1.0 - r / 0.45).clamp(0.0, 1.0);
        let a = (arm.max(core * core) * 1.2).min(1.0);
        image::Rgba([255, 255, 255, (a * 255.0).round() as u8])
    });
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("pipelines/textures/flake.png");
    img.save(&path)?;
    println!("wrote {}", path.display());
    Ok(())
}
