//! RGBA8 images: what the renderer reads back, compared with a tolerance
//! (golden images), and written as PNG frames or an animated GIF.

/// An RGBA8 picture, rows top to bottom, no padding.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8 pixels, row by row from the top, `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

/// How two images differ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Difference {
    /// The largest difference of any channel of any pixel (0..255).
    pub max: u8,
    /// Pixels whose largest channel difference exceeds the tolerance.
    pub pixels: usize,
    /// `pixels` over the pixels lit in either image or differing (see
    /// [`Image::compare`]), not over the whole frame.
    pub fraction: f64,
}

impl Image {
    /// An image of `width` x `height` RGBA8 pixels; `None` when `rgba` is
    /// not `width * height * 4` bytes.
    pub fn new(width: u32, height: u32, rgba: Vec<u8>) -> Option<Image> {
        (rgba.len() == width as usize * height as usize * 4).then_some(Image {
            width,
            height,
            rgba,
        })
    }

    /// The RGBA of pixel (`x`, `y`), (0, 0) the top left; panics outside.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = (y as usize * self.width as usize + x as usize) * 4;
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// Pixels that differ from the colour of the top-left corner (the
    /// background, in a rendered frame) by more than `tolerance`.
    pub fn lit_pixels(&self, tolerance: u8) -> usize {
        let bg = self.pixel(0, 0);
        self.rgba
            .chunks_exact(4)
            .filter(|p| (0..3).any(|c| p[c].abs_diff(bg[c]) > tolerance))
            .count()
    }

    /// Per-pixel comparison: a pixel differs when any channel differs by
    /// more than `tolerance`. The fraction is over the pixels that show
    /// something: lit in either image (a colour channel more than
    /// `tolerance` from that image's top-left corner, its background, as
    /// [`Self::lit_pixels`] counts) or differing. So a sparse picture that
    /// lost half its sprites differs by about a half, not by the sprites'
    /// share of the whole frame. `None` when the sizes differ.
    pub fn compare(&self, other: &Image, tolerance: u8) -> Option<Difference> {
        if (self.width, self.height) != (other.width, other.height) {
            return None;
        }
        if self.rgba.is_empty() {
            return Some(Difference {
                max: 0,
                pixels: 0,
                fraction: 0.0,
            });
        }
        let (bg_a, bg_b) = (self.pixel(0, 0), other.pixel(0, 0));
        let lit = |p: &[u8], bg: [u8; 4]| (0..3).any(|c| p[c].abs_diff(bg[c]) > tolerance);
        let mut max = 0u8;
        let mut pixels = 0usize;
        let mut shown = 0usize;
        for (a, b) in self.rgba.chunks_exact(4).zip(other.rgba.chunks_exact(4)) {
            let d = (0..4).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
            max = max.max(d);
            if d > tolerance {
                pixels += 1;
                shown += 1;
            } else if lit(a, bg_a) || lit(b, bg_b) {
                shown += 1;
            }
        }
        Some(Difference {
            max,
            pixels,
            fraction: pixels as f64 / shown.max(1) as f64,
        })
    }

    /// A picture of where two images differ: the first image dimmed, the
    /// pixels off by more than `tolerance` in red, scaled by how much.
    pub fn diff_image(&self, other: &Image, tolerance: u8) -> Option<Image> {
        if (self.width, self.height) != (other.width, other.height) {
            return None;
        }
        let rgba = self
            .rgba
            .chunks_exact(4)
            .zip(other.rgba.chunks_exact(4))
            .flat_map(|(a, b)| {
                let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0);
                if d > tolerance {
                    [255, 255 - d, 255 - d, 255]
                } else {
                    let g = ((a[0] as u16 + a[1] as u16 + a[2] as u16) / 12) as u8;
                    [g, g, g, 255]
                }
            })
            .collect();
        Some(Image {
            width: self.width,
            height: self.height,
            rgba,
        })
    }

    /// The image as PNG bytes.
    #[cfg(feature = "images")]
    pub fn to_png(&self) -> Result<Vec<u8>, String> {
        let mut out = std::io::Cursor::new(Vec::new());
        image::write_buffer_with_format(
            &mut out,
            &self.rgba,
            self.width,
            self.height,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )
        .map_err(|e| e.to_string())?;
        Ok(out.into_inner())
    }

    /// Reads a PNG (any colour type) as RGBA8.
    #[cfg(feature = "images")]
    pub fn from_png(bytes: &[u8]) -> Result<Image, String> {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .map_err(|e| e.to_string())?
            .to_rgba8();
        let (width, height) = img.dimensions();
        Ok(Image {
            width,
            height,
            rgba: img.into_raw(),
        })
    }
}

/// An animated GIF built in memory, frame by frame (written once, whole,
/// so the file on disk is never half a GIF).
#[cfg(feature = "images")]
pub struct Gif {
    encoder: gif::Encoder<Vec<u8>>,
    size: (u32, u32),
    /// Hundredths of a second per frame.
    delay: u16,
}

#[cfg(feature = "images")]
impl Gif {
    /// `seconds` per frame (GIF rounds to hundredths; at least 0.02 s).
    pub fn new(width: u32, height: u32, seconds: f32) -> Result<Gif, String> {
        let (w, h) = (
            u16::try_from(width).map_err(|_| "a GIF is at most 65535 pixels wide")?,
            u16::try_from(height).map_err(|_| "a GIF is at most 65535 pixels tall")?,
        );
        let mut encoder = gif::Encoder::new(Vec::new(), w, h, &[]).map_err(|e| e.to_string())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        Ok(Gif {
            encoder,
            size: (width, height),
            delay: ((seconds * 100.0).round() as u16).max(2),
        })
    }

    /// Appends a frame (quantised to a palette); every frame must be the
    /// size of the first.
    pub fn push(&mut self, img: &Image) -> Result<(), String> {
        if (img.width, img.height) != self.size {
            return Err("every GIF frame must have the same size".into());
        }
        let mut rgba = img.rgba.clone();
        // Speed 10: a good palette at a fraction of the best one's cost.
        let mut frame =
            gif::Frame::from_rgba_speed(self.size.0 as u16, self.size.1 as u16, &mut rgba, 10);
        frame.delay = self.delay;
        self.encoder.write_frame(&frame).map_err(|e| e.to_string())
    }

    /// The GIF's bytes, for the caller to write (atomically).
    pub fn finish(self) -> Result<Vec<u8>, String> {
        self.encoder.into_inner().map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn solid(w: u32, h: u32, c: [u8; 4]) -> Image {
        Image::new(w, h, c.repeat((w * h) as usize)).expect("sized")
    }

    #[test]
    fn comparison_counts_pixels_beyond_the_tolerance() {
        let a = solid(4, 4, [10, 10, 10, 255]);
        let mut b = a.clone();
        b.rgba[0] = 13; // within a tolerance of 3
        b.rgba[4 * 5 + 1] = 200;
        let d = a.compare(&b, 3).expect("same size");
        assert_eq!((d.max, d.pixels), (190, 1));
        // The one pixel that shows anything is the one that differs.
        assert_eq!(d.fraction, 1.0);
        assert!(a.compare(&solid(2, 2, [0; 4]), 3).is_none());
        // Four sprites of one pixel on a 16x16 background, two of them
        // lost: half of what shows differs (not 2 of 256 pixels).
        let dark = solid(16, 16, [5, 5, 10, 255]);
        let mut four = dark.clone();
        for i in [17, 40, 100, 200] {
            four.rgba[4 * i..4 * i + 3].copy_from_slice(&[200, 220, 250]);
        }
        let mut two = four.clone();
        two.rgba[4 * 100..4 * 100 + 3].copy_from_slice(&[5, 5, 10]);
        two.rgba[4 * 200..4 * 200 + 3].copy_from_slice(&[5, 5, 10]);
        let d = four.compare(&two, 3).expect("same size");
        assert_eq!(d.pixels, 2);
        assert_eq!(d.fraction, 0.5);
        assert_eq!(four.compare(&four, 3).map(|d| d.fraction), Some(0.0));
        assert_eq!(dark.compare(&dark, 3).map(|d| d.fraction), Some(0.0));
        let diff = a.diff_image(&b, 3).expect("same size");
        assert_eq!(diff.pixel(1, 1)[0], 255);
        assert_eq!(diff.pixel(0, 0), [2, 2, 2, 255]);
        assert_eq!(b.lit_pixels(3), 1);
    }

    #[cfg(feature = "images")]
    #[test]
    fn png_round_trips_and_gif_frames_must_match() {
        let mut a = solid(3, 2, [1, 2, 3, 255]);
        a.rgba[5] = 250;
        let back = Image::from_png(&a.to_png().expect("png")).expect("decodes");
        assert_eq!(back, a);
        let mut g = Gif::new(3, 2, 1.0 / 30.0).expect("gif");
        g.push(&a).expect("frame");
        assert!(g.push(&solid(2, 2, [0; 4])).is_err());
        let bytes = g.finish().expect("gif bytes");
        assert!(bytes.starts_with(b"GIF89a"));
    }
}
