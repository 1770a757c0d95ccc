//! Pictures of baked maps for `snowdrift bake`: one RGBA8 image per layer,
//! depth as grey (near white, far black, no surface transparent black) and
//! the normal as colour (x, y, z from [-1, 1] to 0..255).

use super::lookup::{BakedMap, Layer};

/// An RGBA8 image, rows from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Rgba8 {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes: R, G, B, A per pixel, rows from the top.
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

/// The image as a PNG file (8-bit RGBA, stored deflate blocks: no
/// compression, no dependency).
pub fn encode_png(img: &Rgba8) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        let crc = crc32(&out[start..]);
        out.extend_from_slice(&crc.to_be_bytes());
    }
    let row = img.width as usize * 4;
    let mut raw = Vec::with_capacity((row + 1) * img.height as usize);
    for line in img.pixels.chunks_exact(row.max(1)) {
        raw.push(0); // filter: none
        raw.extend_from_slice(line);
    }
    // zlib: header, stored blocks of at most 65535 bytes, Adler-32.
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65535).collect();
    for (i, b) in blocks.iter().enumerate() {
        z.push(u8::from(i + 1 == blocks.len()));
        let n = b.len() as u16;
        z.extend_from_slice(&n.to_le_bytes());
        z.extend_from_slice(&(!n).to_le_bytes());
        z.extend_from_slice(b);
    }
    if blocks.is_empty() {
        z.extend_from_slice(&[1, 0, 0, 0xff, 0xff]);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&img.width.to_be_bytes());
    ihdr.extend_from_slice(&img.height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]); // 8 bits, RGBA, deflate, no filter, no interlace
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_has_the_standard_crc_and_layout() {
        let img = Rgba8 {
            width: 2,
            height: 1,
            pixels: vec![255, 0, 0, 255, 0, 255, 0, 255],
        };
        let png = encode_png(&img);
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IEND's CRC is the well-known ae 42 60 82.
        assert_eq!(&png[png.len() - 4..], &[0xae, 0x42, 0x60, 0x82]);
        assert_eq!(&png[12..16], b"IHDR");
    }
}
