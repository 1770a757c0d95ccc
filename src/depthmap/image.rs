//! Pictures of baked maps for `snowdrift bake`: one RGBA8 image per layer,
//! depth as grey (near white, far black, no surface transparent black) and
//! the normal as colour (x, y, z from [-1, 1] to 0..255).

use super::lookup::{BakedMap, Layer};

/// An RGBA8 image, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgba8 {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

/// Depth as grey: 255 at depth 0 (nearest), 0 at depth 1.
pub fn depth_image(map: &BakedMap, layer: &Layer) -> Rgba8 {
    let pixels = layer
        .texels
        .iter()
        .flat_map(|t| match t.depth {
            Some(d) => {
                let g = ((1.0 - d.clamp(0.0, 1.0)) * 255.0).round() as u8;
                [g, g, g, 255]
            }
            None => [0, 0, 0, 0],
        })
        .collect();
    Rgba8 {
        width: map.resolution,
        height: map.resolution,
        pixels,
    }
}

/// The normal as colour, (n + 1) / 2.
pub fn normal_image(map: &BakedMap, layer: &Layer) -> Rgba8 {
    let c = |v: f32| ((v.clamp(-1.0, 1.0) * 0.5 + 0.5) * 255.0).round() as u8;
    let pixels = layer
        .texels
        .iter()
        .flat_map(|t| match t.depth {
            Some(_) => [c(t.normal.x), c(t.normal.y), c(t.normal.z), 255],
            None => [0, 0, 0, 0],
        })
        .collect();
    Rgba8 {
        width: map.resolution,
        height: map.resolution,
        pixels,
    }
}

/// Depth (left) and normal (right) of every layer side by side, one layer
/// per row: the picture `snowdrift bake` writes for a map.
pub fn contact_sheet(map: &BakedMap) -> Rgba8 {
    let r = map.resolution as usize;
    let rows = map.layers.len();
    let (w, h) = (2 * r, rows * r);
    let mut pixels = vec![0u8; w * h * 4];
    for (k, layer) in map.layers.iter().enumerate() {
        for (col, img) in [depth_image(map, layer), normal_image(map, layer)]
            .iter()
            .enumerate()
        {
            for y in 0..r {
                let src = &img.pixels[y * r * 4..(y + 1) * r * 4];
                let at = ((k * r + y) * w + col * r) * 4;
                pixels[at..at + r * 4].copy_from_slice(src);
            }
        }
    }
    Rgba8 {
        width: w as u32,
        height: h as u32,
        pixels,
    }
}
