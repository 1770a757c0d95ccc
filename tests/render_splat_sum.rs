//! The splat's fixed-point sums cannot wrap: the renderer scales them so
//! that `capacity` samples of the largest value one sample adds still fit
//! in a `u32` (`codegen::wgsl::splat_scale_for`). A pixel under every
//! sprite of a full effect must come out white, not wrapped back to dark.

mod common;

use common::gpu;
use glam::Vec3;
use snowdrift::codegen::wgsl::{SPLAT_SCALE, splat_sample_bound, splat_scale_for};
use snowdrift::render::{Camera, DrawPath, RenderOptions, Renderer};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, Overrides, SourceFile};

const CAPACITY: u32 = 65536;

/// Every particle born at one point in the first step, standing still, in
/// white at full alpha.
fn pile() -> Compiled {
    let text = format!(
        r#"Effect(
    name: "pile",
    capacity: {CAPACITY},
    seed: 1,
    nodes: {{
        "here": Spawn(
            rate: 10000000.0,
            shape: Point((0.0, 0.0, 0.0)),
            init: {{ "lifetime": 100.0 }},
        ),
        "expire": Kill(Age),
    }},
    update: ["expire"],
    render: Sprites(size: 0.04, color: (1.0, 1.0, 1.0, 1.0), blend: Additive),
)"#
    );
    let file = SourceFile::new("pile.ron", text);
    match snowdrift::compile_with(&file, &Overrides::default()) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

#[test]
fn the_scale_leaves_room_for_every_sample() {
    for capacity in [1u32, 1000, 65536, 1 << 20, 1 << 22, 1 << 26] {
        for bound in [0.01f32, 0.9, 1.0, 16.0] {
            let s = splat_scale_for(capacity, bound) as f64;
            let sum = |s: f64| capacity as f64 * (bound as f64 * s + 0.5);
            assert!(sum(s) <= u32::MAX as f64, "{capacity} x {bound} at {s}");
            // The largest such power of two: twice it would not fit.
            assert!(
                s == SPLAT_SCALE as f64 || sum(2.0 * s) > u32::MAX as f64,
                "{capacity} x {bound}: {s} is not the largest scale"
            );
            assert_eq!(s.log2().fract(), 0.0, "{s} is not a power of two");
        }
    }
    // The fountain at 2^20 (alpha at most 0.9) keeps 4096 units per 1.0.
    assert_eq!(splat_scale_for(1 << 20, 0.9), 4096.0);
}

#[test]
fn a_pixel_under_every_sprite_is_white() {
    let c = pile();
    assert_eq!(
        splat_sample_bound(&common::one(&c).ir),
        1.0,
        "a white tint adds at most 1.0"
    );
    // The point projects to the centre of the middle pixel of an odd-sized
    // picture, where the kernel weighs exactly 1: each sprite adds 1.0 per
    // channel there. At the largest scale the sum would be 2^16 x 65536 =
    // 2^32, which wraps to exactly 0 (a black pixel).
    assert_eq!(CAPACITY as f64 * SPLAT_SCALE as f64, u32::MAX as f64 + 1.0);

    let gpu = gpu();
    let mut sim = Simulation::new(gpu, &c).expect("simulation");
    for _ in 0..3 {
        sim.step(c.time_step).expect("step");
    }
    sim.finish().expect("finish");
    let live = common::one_running(&sim).live();
    assert_eq!(live, CAPACITY, "every slot is born in the first step");

    let (width, height) = (65, 65);
    let options = RenderOptions {
        width,
        height,
        ..Default::default()
    };
    let mut r = Renderer::with_path(gpu, &c, options, DrawPath::Splat).expect("renderer");
    // 1 m away, 45 degrees across 65 px: the sprite is about 3 px in radius,
    // so splatted.
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO, 1.0);
    let img = r.render(&mut sim, &camera).expect("render");
    let centre = img.pixel(width / 2, height / 2);
    assert!(
        centre[..3].iter().all(|&v| v >= 250),
        "the centre pixel wrapped: {centre:?}"
    );
    // And the pile is a small disc, not the whole picture.
    let corner = img.pixel(0, 0);
    assert!(corner[..3].iter().all(|&v| v < 50), "corner {corner:?}");
}
