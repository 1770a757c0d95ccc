//! The HDR target, the tone map and the bloom, through the offscreen
//! renderer: the tone map follows its curve (checked on the cleared
//! target, whose value is known exactly), a bloom of strength 0 draws the
//! same picture as no bloom at all although its passes run, and a bloom
//! spreads a bright sprite's light around it, fading with distance, where
//! the picture without bloom has only the background.

mod common;

use common::{compile, gpu};
use glam::Vec3;
use snowdrift::codegen::post::tone;
use snowdrift::render::{Camera, Image, RenderOptions, Renderer};

const SIZE: u32 = 128;

/// One bright additive sprite at the origin, still, for the whole test.
fn dot(bloom: &str) -> String {
    format!(
        r#"Effect(
    name: "dot",
    capacity: 16,
    nodes: {{
        "one": Spawn(
            bursts: [Burst(at: 0.0, count: 1)],
            shape: Point((0.0, 0.0, 0.0)),
            init: {{ "lifetime": 100.0 }},
        ),
    }},
    render: Sprites(size: 0.1, color: (4.0, 3.0, 2.0, 1.0), blend: Additive),
    {bloom}
)"#
    )
}

fn draw(text: &str, background: [f32; 3]) -> Image {
    let c = compile(text);
    let mut sim = common::sim(&c);
    common::steps(&mut sim, 2, 1.0 / 60.0);
    let options = RenderOptions {
        width: SIZE,
        height: SIZE,
        background,
        colliders: false,
    };
    let mut r = Renderer::new(gpu(), &c, options).expect("renderer");
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 1.0);
    r.render(&mut sim, &cam).expect("render")
}

const DARK: [f32; 3] = [0.02, 0.02, 0.04];

fn brightest(img: &Image) -> (u32, u32) {
    let mut best = (0, 0, 0u32);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = img.pixel(x, y);
            let sum = p[0] as u32 + p[1] as u32 + p[2] as u32;
            if sum > best.2 {
                best = (x, y, sum);
            }
        }
    }
    (best.0, best.1)
}

#[test]
fn the_tone_map_keeps_the_low_range_and_rolls_off_what_passes_one() {
    // The corner is far from the sprite: there the picture is the cleared
    // HDR target, tone-mapped.
    let img = draw(&dot(""), [1.2, 0.5, 0.1]);
    let got = img.pixel(2, 2);
    for (c, x) in [1.2f32, 0.5, 0.1].into_iter().enumerate() {
        let want = (tone(x) * 255.0).round() as i32;
        assert!(
            (got[c] as i32 - want).abs() <= 1,
            "channel {c}: drew {} for {x}, the curve gives {want}",
            got[c]
        );
    }
    // 1.2 is not clipped to 255, and 0.5 is unchanged.
    assert!(got[0] < 255 && got[0] > 240, "{got:?}");
    assert!((got[1] as i32 - 128).abs() <= 1, "{got:?}");
}

#[test]
fn a_bloom_of_strength_zero_is_no_bloom() {
    let plain = draw(&dot(""), DARK);
    let zero = draw(
        &dot("bloom: Bloom(threshold: 0.0, strength: 0.0, radius: 0.05),"),
        DARK,
    );
    assert!(plain.lit_pixels(8) > 0, "the sprite is drawn");
    let same = plain.compare(&zero, 0).expect("same size");
    assert_eq!(same.max, 0, "strength 0 changes nothing: {same:?}");
    // The bloom's passes do run: the same file at strength 1 differs.
    let one = draw(
        &dot("bloom: Bloom(threshold: 0.0, strength: 1.0, radius: 0.05),"),
        DARK,
    );
    let more = plain.compare(&one, 0).expect("same size");
    assert!(
        more.max > 0 && more.pixels > 50,
        "strength 1 adds light: {more:?}"
    );
}

#[test]
fn a_bloom_spreads_a_bright_sprites_light_and_fades_with_distance() {
    let plain = draw(&dot(""), DARK);
    let glow = draw(
        &dot("bloom: Bloom(threshold: 0.8, strength: 1.0, radius: 0.05),"),
        DARK,
    );
    let (cx, cy) = brightest(&plain);
    assert!(
        (cx as i32 - 64).abs() <= 2 && (cy as i32 - 64).abs() <= 2,
        "the dot is at the centre: {cx},{cy}"
    );
    let background = plain.pixel(2, 2);
    // sigma = 0.05 * 128 = 6.4 px; the sprite itself is about 2 px across.
    let red = |img: &Image, dx: u32| img.pixel(cx + dx, cy)[0];
    let offsets = [6u32, 9, 13, 19];
    for &dx in &offsets {
        assert_eq!(
            red(&plain, dx),
            background[0],
            "without bloom, {dx} px out is background"
        );
    }
    let mut last = u8::MAX;
    for &dx in &offsets {
        let v = red(&glow, dx);
        assert!(v > background[0], "with bloom, {dx} px out is lit: {v}");
        assert!(
            v < last,
            "the glow fades with distance: {v} at {dx} px, {last} nearer"
        );
        last = v;
    }
    // Six sigma out, and in the corner, the glow is gone.
    assert!(red(&glow, 40).abs_diff(background[0]) <= 1);
    assert_eq!(glow.pixel(2, 2), background);
    // Red glows more than blue (the sprite's hue is kept).
    let p = glow.pixel(cx + 9, cy);
    assert!(p[0] > p[2], "{p:?}");
}
