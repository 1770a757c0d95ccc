//! Parameters read by `render` (an app's or the playground's sliders):
//! the compute splat draws such an effect (it reads the parameters as
//! read-only storage; as a uniform buffer, lavapipe crashed running it),
//! as the quads do, and `set_param` changes the picture in the direction
//! the expression says, without a recompile.

mod common;

use common::{compile, gpu};
use glam::Vec3;
use snowdrift::Compiled;
use snowdrift::render::{Camera, DrawPath, Image, RenderOptions, Renderer};

/// Additive sprites on a wall whose size and alpha read parameters.
fn wall() -> Compiled {
    compile(
        r#"Effect(
    name: "dimmer",
    capacity: 4096,
    seed: 4,
    params: { "glow": F32(1.0), "grow": F32(1.0) },
    nodes: {
        "emit": Spawn(
            bursts: [Burst(at: 0.0, count: 400)],
            shape: Box(center: (0.0, 0.0, 0.0), half: (1.0, 0.6, 0.0)),
            init: { "lifetime": 100.0 },
        ),
    },
    render: Sprites(size: "0.03 * params.grow", color: "vec4(1.0, 0.6, 0.2, 0.5 * params.glow)", blend: Additive),
)"#,
    )
}

fn draw(c: &Compiled, path: DrawPath, params: &[(&str, f32)]) -> Image {
    let mut sim = common::sim(c);
    for (name, v) in params {
        sim.set_param(name, &[*v])
            .expect("a parameter of the effect");
    }
    common::steps(&mut sim, 2, c.time_step);
    let options = RenderOptions {
        width: 160,
        height: 90,
        colliders: false,
        ..Default::default()
    };
    let mut r = Renderer::with_path(gpu(), c, options, path).expect("renderer");
    assert_eq!(
        r.path(common::one(c).name()),
        Some(path),
        "drawn by the path asked for"
    );
    let eye = Vec3::new(0.0, 0.0, 3.0);
    let cam = Camera::look_at(eye, Vec3::ZERO, 160.0 / 90.0);
    r.render(&mut sim, &cam).expect("render")
}

/// The sum of the red channel over the picture.
fn light(img: &Image) -> u64 {
    img.rgba.chunks_exact(4).map(|p| p[0] as u64).sum()
}

#[test]
fn the_splat_draws_sprites_whose_look_reads_parameters() {
    let c = wall();
    let splat = draw(&c, DrawPath::Splat, &[]);
    let quads = draw(&c, DrawPath::Quads, &[]);
    let d = splat.compare(&quads, 8).expect("same size");
    assert!(d.fraction < 0.01, "splat and quads agree: {d:?}");
    assert!(light(&splat) > light(&draw(&c, DrawPath::Splat, &[("glow", 0.0)])));
}

#[test]
fn moving_a_parameter_changes_the_picture_its_way() {
    let c = wall();
    let base = light(&draw(&c, DrawPath::Splat, &[]));
    let dim = light(&draw(&c, DrawPath::Splat, &[("glow", 0.3)]));
    let big = light(&draw(&c, DrawPath::Splat, &[("grow", 2.0)]));
    assert!(dim < base, "less glow, less light: {dim} against {base}");
    assert!(
        big > base,
        "larger sprites, more light: {big} against {base}"
    );
}
