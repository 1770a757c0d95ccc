//! The shipped flipbook: `pipelines/textures/smoke.png`, a 4 x 4 atlas of
//! a smoke puff billowing out and thinning (drawn by [`smoke_atlas`] from
//! value noise, so the file is the output of code in the repository), and
//! `pipelines/smoke.ron`, which plays it over each puff's life.
//!
//! After an intended change to the drawing, rewrite the shipped atlas (and
//! look at it): `SNOWDRIFT_BLESS=1 cargo test --test sprites flipbook`.

use std::path::PathBuf;

use snowdrift::render::Image;

const CELL: u32 = 64;
const SIDE: u32 = 4;

fn bless() -> bool {
    std::env::var_os("SNOWDRIFT_BLESS").is_some_and(|v| v != "0" && !v.is_empty())
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A hash of a lattice point to [0, 1) (integer mixing: the same on every
/// machine).
fn lattice(x: i32, y: i32, seed: u32) -> f32 {
    let mut h = (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ seed;
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Smooth value noise in [0, 1).
fn noise(x: f32, y: f32, seed: u32) -> f32 {
    let (ix, iy) = (x.floor() as i32, y.floor() as i32);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let s = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (s(fx), s(fy));
    let a = lattice(ix, iy, seed) + (lattice(ix + 1, iy, seed) - lattice(ix, iy, seed)) * sx;
    let b = lattice(ix, iy + 1, seed)
        + (lattice(ix + 1, iy + 1, seed) - lattice(ix, iy + 1, seed)) * sx;
    a + (b - a) * sy
}

/// Four octaves of [`noise`], in [0, 1).
fn fbm(x: f32, y: f32, seed: u32) -> f32 {
    let (mut sum, mut amp, mut freq, mut norm) = (0.0, 0.5, 1.0, 0.0);
    for octave in 0..4 {
        sum += amp * noise(x * freq, y * freq, seed.wrapping_add(octave * 977));
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

/// `pipelines/textures/smoke.png`: 16 cells of 64 px, cell k at column
/// k % 4, row k / 4. A puff billows from a small dense core (cell 0) to a
/// wide thin cloud (cell 15); the noise drifts from cell to cell, so the
/// cross-faded frames churn. Grey-white, straight alpha. Deterministic.
fn smoke_atlas() -> Image {
    let side = CELL * SIDE;
    let mut rgba = vec![0u8; (side * side * 4) as usize];
    for k in 0..SIDE * SIDE {
        let t = k as f32 / (SIDE * SIDE - 1) as f32;
        let radius = 0.45 + 0.5 * t;
        let density = 1.0 - 0.55 * t;
        let (ox, oy) = (0.37 * k as f32, -0.61 * k as f32);
        for y in 0..CELL {
            for x in 0..CELL {
                // Pixel centre in -1..1.
                let px = (x as f32 + 0.5) / CELL as f32 * 2.0 - 1.0;
                let py = (y as f32 + 0.5) / CELL as f32 * 2.0 - 1.0;
                // The edge wobbles with the noise, so the puff is not a disc.
                let wobble = 0.25 * (fbm(px * 1.5 + ox, py * 1.5 + oy, 7) - 0.5);
                let r = (px * px + py * py).sqrt() / (radius + wobble);
                let falloff = (1.0 - r * r).clamp(0.0, 1.0);
                let billow = fbm(px * 3.0 + ox, py * 3.0 + oy, 11);
                // Dense billows and thin gaps between them.
                let lumps = ((billow - 0.3) / 0.45).clamp(0.0, 1.0);
                let a = (falloff * (0.15 + 0.95 * lumps * lumps) * density).clamp(0.0, 1.0);
                // Lighter on top, as if lit from above.
                let shade = (0.8 + 0.2 * (billow - py * 0.3)).clamp(0.0, 1.0);
                let i = (((k / SIDE * CELL + y) * side + k % SIDE * CELL + x) * 4) as usize;
                let grey = (shade * 255.0).round() as u8;
                rgba[i..i + 4].copy_from_slice(&[grey, grey, grey, (a * 255.0).round() as u8]);
            }
        }
    }
    Image::new(side, side, rgba).expect("the atlas")
}

#[test]
fn the_shipped_smoke_atlas_is_the_drawing() {
    let path = root().join("pipelines/textures/smoke.png");
    let drawn = smoke_atlas();
    if bless() {
        snowdrift::io::write_atomic(&path, &drawn.to_png().expect("png")).expect("write");
        return;
    }
    let shipped = Image::from_png(&std::fs::read(&path).expect("the shipped atlas"))
        .expect("the shipped atlas decodes");
    assert_eq!((shipped.width, shipped.height), (CELL * SIDE, CELL * SIDE));
    assert!(
        shipped.rgba == drawn.rgba,
        "{} is not what `smoke_atlas()` draws; bless it after an intended change",
        path.display()
    );
}

#[test]
fn the_puff_thins_and_spreads_from_cell_to_cell() {
    let atlas = smoke_atlas();
    // Per cell: total alpha (how much smoke) and the alpha-weighted mean
    // distance from the cell's centre (how far it has spread).
    let cell = |k: u32| {
        let (mut total, mut spread) = (0.0f64, 0.0f64);
        for y in 0..CELL {
            for x in 0..CELL {
                let a = atlas.pixel(k % SIDE * CELL + x, k / SIDE * CELL + y)[3] as f64;
                let (dx, dy) = (x as f64 - 31.5, y as f64 - 31.5);
                total += a;
                spread += a * (dx * dx + dy * dy).sqrt();
            }
        }
        (total, spread / total)
    };
    let (first, last) = (cell(0), cell(SIDE * SIDE - 1));
    assert!(
        last.1 > first.1 * 1.4,
        "the last puff spreads: {first:?} then {last:?}"
    );
    // Each cell's edge is clear (no cell bleeds into its neighbour).
    for k in 0..SIDE * SIDE {
        for i in 0..CELL {
            for (x, y) in [(i, 0), (i, CELL - 1), (0, i), (CELL - 1, i)] {
                let a = atlas.pixel(k % SIDE * CELL + x, k / SIDE * CELL + y)[3];
                assert!(a < 8, "cell {k} reaches its edge at ({x}, {y}): alpha {a}");
            }
        }
    }
}
