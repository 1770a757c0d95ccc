//! The picture's post-processing shader (`shaders/post.wgsl`, after the
//! shared `Post` struct of [`crate::structs`] and its bindings from the
//! registry): the bloom's passes and the tone map from the HDR target to
//! the 8-bit picture. Validated by naga through [`super::hand`], like
//! every shader handed to wgpu.

use super::desc::Stage;
use super::hand::{self, HandModule};
use super::registry::Resource;
use crate::structs::{GpuStruct, Post};

/// The hand-written part of the source, compiled into the binary.
pub const SOURCE: &str = include_str!("../../shaders/post.wgsl");

/// The vertex entry point (a full-screen triangle), shared by every pass.
pub const VERTEX: &str = "post_vs";
/// The bright pass (the light above the threshold, at half size).
pub const BRIGHT: &str = "bright_fs";
/// A 2x downsample.
pub const DOWN: &str = "down_fs";
/// One direction of the Gaussian blur.
pub const BLUR: &str = "blur_fs";
/// The tone map of an effect without bloom.
pub const TONE_MAP: &str = "tone_map_fs";
/// The tone map with the blurred light added.
pub const BLOOM_TONE_MAP: &str = "bloom_tone_map_fs";

/// Where the tone curve leaves the identity: channels up to it are
/// written as drawn.
pub const KNEE: f32 = 0.8;

/// The tone curve on the CPU, per channel, as `shaders/post.wgsl` applies
/// it (the tests' reference): the identity up to [`KNEE`], then
/// `k + (1 - k)(1 - exp(-(x - k) / (1 - k)))`, which meets it with slope 1
/// and tends to 1; negative values are 0.
pub fn tone(x: f32) -> f32 {
    if x > KNEE {
        KNEE + (1.0 - KNEE) * (1.0 - (-(x - KNEE) / (1.0 - KNEE)).exp())
    } else {
        x.max(0.0)
    }
}

/// What the passes bind, in the registry's terms.
pub const BINDINGS: [Resource; 4] = [
    Resource::PostSource,
    Resource::PostSampler,
    Resource::PostUniform,
    Resource::PostGlow,
];

/// The whole source: the shared struct, the bindings, then
/// `shaders/post.wgsl`.
pub fn source() -> String {
    format!(
        "{}\n{}\n{SOURCE}",
        Post::wgsl(),
        hand::declarations(&BINDINGS)
    )
}

/// The validated module and the bindings of every pass (one layout serves
/// them all), or naga's message.
pub fn module() -> Result<HandModule, String> {
    let mut entries = vec![(VERTEX, Stage::Vertex)];
    for fs in [BRIGHT, DOWN, BLUR, TONE_MAP, BLOOM_TONE_MAP] {
        entries.push((fs, Stage::Fragment));
    }
    hand::compile("post", source(), &entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_post_shader_validates_with_its_entry_points() {
        let m = module().expect("post.wgsl validates");
        for ep in [VERTEX, BRIGHT, DOWN, BLUR, TONE_MAP, BLOOM_TONE_MAP] {
            let eps = &m.validated.module.entry_points;
            assert!(eps.iter().any(|e| e.name == ep), "{ep}");
        }
        let bound: Vec<Resource> = m.bindings.iter().map(|b| b.resource).collect();
        assert_eq!(bound, BINDINGS);
    }

    #[test]
    fn the_tone_curve_keeps_the_low_range_and_never_reaches_one() {
        for x in [0.0, 0.1, 0.5, KNEE] {
            assert_eq!(tone(x), x);
        }
        assert_eq!(tone(-1.0), 0.0);
        let mut last = tone(KNEE);
        for i in 1..40 {
            let y = tone(KNEE + i as f32 * 0.05);
            assert!(y > last && y < 1.0, "monotone and below 1 at step {i}: {y}");
            last = y;
        }
        // Slope 1 at the knee: a small step above it moves by about as much.
        let d = tone(KNEE + 1e-3) - KNEE;
        assert!((d - 1e-3).abs() < 1e-5, "{d}");
    }
}
