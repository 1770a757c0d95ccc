//! Draws `docs/sort_sortedness.png`, the plot in `docs/sorting.md`: the
//! sortedness of snow's draw order (the fraction of adjacent pairs in
//! order) over 300 frames at 2^18 flakes with the camera orbiting, for the
//! odd-even merge network at 1 and 4 passes a frame and the full sort.
//!
//! ```text
//! cargo run --release --example plot_sortedness [OUT.png]
//! ```
//!
//! A measurement, drawn on whatever adapter it finds: it prints each
//! series' minimum and the adapter's name.

use std::path::PathBuf;

use glam::Vec3;
use snowdrift::render::Image;
use snowdrift::runtime::{Backend, Gpu, Simulation};
use snowdrift::{Overrides, SourceFile};

const SNOW: &str = include_str!("../pipelines/snow.ron");
const SHIPPED_SORT: &str = "OddEvenMerge(passes_per_frame: 4)";
const FRAMES: u32 = 300;
const CAPACITY: u32 = 1 << 18;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/sort_sortedness.png".into()),
    );
    let gpu = Gpu::headless(Backend::Vulkan)?;
    println!("adapter: {}", gpu.adapter_name());
    let mut series = Vec::new();
    for (name, colour, sort) in [
        ("P = 1", [220, 60, 60], "OddEvenMerge(passes_per_frame: 1)"),
        ("P = 4", [60, 120, 220], SHIPPED_SORT),
        ("Full", [40, 160, 60], "Full"),
    ] {
        let v = orbiting(&gpu, sort)?;
        let min = v[1..].iter().copied().fold(1.0, f64::min);
        println!("{name}: min sortedness {min:.4} over frames 1..{FRAMES}");
        series.push((colour, v));
    }
    let png = plot(&series).to_png()?;
    snowdrift::io::write_atomic(&out, &png)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Sortedness after each frame of snow sorted by `sort`, the camera
/// orbiting at 0.01 rad a frame.
fn orbiting(gpu: &Gpu, sort: &str) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    if !SNOW.contains(SHIPPED_SORT) {
        return Err(format!("pipelines/snow.ron no longer sorts with {SHIPPED_SORT}").into());
    }
    let file = SourceFile::new("snow.ron", SNOW.replacen(SHIPPED_SORT, sort, 1));
    let overrides = Overrides {
        capacity: Some(CAPACITY),
        ..Default::default()
    };
    let compiled = snowdrift::compile_with(&file, &overrides)
        .map_err(|d| snowdrift::diag::render_all(&d, &file))?
        .compiled;
    let mut sim = Simulation::new(gpu, &compiled)?;
    let mut v = Vec::new();
    for k in 0..FRAMES {
        let angle = k as f32 * 0.01;
        sim.set_camera(Vec3::new(9.0 * angle.sin(), 4.0, 9.0 * angle.cos()));
        sim.step(1.0 / 60.0)?;
        for s in sim.systems_mut() {
            v.push(s.sortedness()?.ok_or("snow is sorted")?);
        }
    }
    Ok(v)
}

/// The series as lines on a white 900x420 plot: a grid at sortedness 0,
/// 0.25, .. 1 and every 50 frames, a swatch per series top left.
fn plot(series: &[([u8; 3], Vec<f64>)]) -> Image {
    let (w, h, m) = (900u32, 420u32, 40u32);
    let mut rgba = vec![255u8; (w * h * 4) as usize];
    let mut put = |x: u32, y: u32, c: [u8; 3]| {
        if x < w && y < h {
            let i = ((y * w + x) * 4) as usize;
            rgba[i..i + 3].copy_from_slice(&c);
        }
    };
    let x_of = |f: usize| m + (f as u32 * (w - 2 * m)) / FRAMES;
    let y_of = |v: f64| m + ((1.0 - v.clamp(0.0, 1.0)) * (h - 2 * m) as f64) as u32;
    let grid = [210, 210, 210];
    for g in 0..=4 {
        (m..w - m).for_each(|x| put(x, y_of(g as f64 / 4.0), grid));
    }
    for f in (0..=FRAMES as usize).step_by(50) {
        (m..h - m).for_each(|y| put(x_of(f), y, grid));
    }
    for (colour, v) in series {
        for f in 1..v.len() {
            let (x0, y0, x1, y1) = (x_of(f - 1), y_of(v[f - 1]), x_of(f), y_of(v[f]));
            let steps = x1.abs_diff(x0).max(y1.abs_diff(y0)).max(1);
            for t in 0..=steps {
                let s = t as f64 / steps as f64;
                let x = (x0 as f64 + (x1 as f64 - x0 as f64) * s) as u32;
                let y = (y0 as f64 + (y1 as f64 - y0 as f64) * s) as u32;
                for (dx, dy) in [(0, 0), (1, 0), (0, 1)] {
                    put(x + dx, y + dy, *colour);
                }
            }
        }
    }
    for (i, (colour, _)) in series.iter().enumerate() {
        for x in 0..24 {
            for y in 0..6 {
                put(m + 8 + x, m + 8 + i as u32 * 12 + y, *colour);
            }
        }
    }
    Image::new(w, h, rgba).expect("the plot's size matches its pixels")
}
