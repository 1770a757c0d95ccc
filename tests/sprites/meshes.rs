//! Mesh particles (`render: Meshes(..)`), measured in the picture: the
//! shade of a face is the effect's light as the formula says (through the
//! tone curve's CPU twin), the mesh covers its projected size and grows
//! with `scale`, it writes depth (a far mesh drawn later stays behind a
//! near one), and `orient` turns it (its long axis on screen).

use std::path::{Path, PathBuf};

use crate::common::gpu;
use crate::measure::{angle_between, principal_axis, quads_picture};
use glam::Vec3;
use snowdrift::codegen::post::tone;
use snowdrift::render::{Image, RenderOptions};
use snowdrift::runtime::Simulation;
use snowdrift::{Compiled, SourceFile};

const W: u32 = 160;
const H: u32 = 120;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowdrift-meshes-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// A box of half extents `h`, centred at the origin, as OBJ text.
fn box_obj(h: [f32; 3]) -> String {
    let mut s = String::new();
    for i in 0..8 {
        let c = |bit: u32, v: f32| if i & bit != 0 { v } else { -v };
        s += &format!("v {} {} {}\n", c(1, h[0]), c(2, h[1]), c(4, h[2]));
    }
    // Counter-clockwise seen from outside (1-based corners).
    for f in [
        [1, 3, 4, 2],
        [5, 6, 8, 7],
        [1, 2, 6, 5],
        [3, 7, 8, 4],
        [1, 5, 7, 3],
        [2, 4, 8, 6],
    ] {
        s += &format!(
            "f {} {} {}\nf {} {} {}\n",
            f[0], f[1], f[2], f[0], f[2], f[3]
        );
    }
    s
}

/// Particles born at `points` (in that order, so in slot order), never
/// dying, with `velocity`; `render` and `extra` (shared fields) as given.
fn effect(points: &[[f32; 3]], velocity: &str, render: &str, extra: &str) -> String {
    let mut nodes = String::new();
    let mut spawns = Vec::new();
    for (i, p) in points.iter().enumerate() {
        spawns.push(format!("\"e{i}\""));
        nodes += &format!(
            "\"e{i}\": Spawn(bursts: [Burst(at: {}, count: 1)], shape: Point(({:?}, {:?}, {:?})), \
             init: {{ \"velocity\": {velocity}, \"lifetime\": 100.0 }}),\n",
            i as f32 * 0.001,
            p[0],
            p[1],
            p[2]
        );
    }
    format!(
        r#"Effect(
    name: "meshes",
    capacity: 64,
    seed: 3,
    {extra}
    nodes: {{
        {nodes}
        "expire": Kill(Age),
    }},
    update: ["expire"],
    render: {render},
)"#
    )
}

fn compile_in(dir: &Path, text: &str) -> Compiled {
    std::fs::write(dir.join("long.obj"), box_obj([0.04, 0.04, 0.4])).expect("write a mesh");
    std::fs::write(dir.join("cube.obj"), box_obj([0.5, 0.5, 0.5])).expect("write a mesh");
    let path = dir.join("effect.ron");
    std::fs::write(&path, text).expect("write the effect");
    let file = SourceFile::read(&path).expect("the effect file");
    match snowdrift::compile(&file) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

/// The picture after `steps` steps of 1 ms, seen from (0, 1, 4) looking
/// at (0, 1, 0), on black.
fn draw(compiled: &Compiled, steps: u32) -> Image {
    let gpu = gpu();
    let mut sim = Simulation::new(gpu, compiled).expect("simulation");
    let (eye, target) = (Vec3::new(0.0, 1.0, 4.0), Vec3::new(0.0, 1.0, 0.0));
    sim.set_camera(eye);
    for _ in 0..steps {
        sim.step(1e-3).expect("step");
    }
    let options = RenderOptions {
        width: W,
        height: H,
        background: [0.0; 3],
        colliders: false,
    };
    let what = "mesh particles are drawn by the rasteriser";
    quads_picture(compiled, &mut sim, options, (eye, target), what)
}

fn centre(img: &Image) -> [u8; 4] {
    img.pixel(W / 2, H / 2)
}

#[test]
fn a_face_is_shaded_by_the_effects_light() {
    let dir = temp_dir("light");
    // The cube's front face looks at the camera (+z). Shade = ambient +
    // (1 - ambient) * max(n . l, 0), times the colour, then the tone map.
    for (light, diffuse) in [
        ("(0.0, 0.0, 1.0)", 1.0f32),
        ("(0.0, 0.6, 0.8)", 0.8),
        ("(0.0, 1.0, 0.0)", 0.0),
        ("(0.0, 0.0, -1.0)", 0.0),
    ] {
        let ambient = 0.2f32;
        let text = effect(
            &[[0.0, 1.0, 0.0]],
            "(0.0, 0.0, 0.0)",
            r#"Meshes(file: "cube.obj", scale: 0.5, color: "vec4(0.8, 0.6, 0.4, 1.0)")"#,
            &format!("light: Light(direction: {light}, ambient: {ambient}),"),
        );
        let px = centre(&draw(&compile_in(&dir, &text), 1));
        let shade = ambient + (1.0 - ambient) * diffuse;
        for (c, base) in [0.8f32, 0.6, 0.4].iter().enumerate() {
            let want = (tone(base * shade) * 255.0).round() as i32;
            assert!(
                (px[c] as i32 - want).abs() <= 2,
                "light {light}: channel {c} is {}, the formula gives {want}",
                px[c]
            );
        }
    }
}

#[test]
fn a_mesh_covers_its_projected_size_and_scales() {
    let dir = temp_dir("size");
    // A cube of side s: its front face at distance 4 - s/2, at
    // (H/2) / tan(22.5 deg) pixels per unit at distance 1.
    let focal = (H as f64 / 2.0) / (22.5f64.to_radians()).tan();
    for s in [0.5f64, 1.0] {
        let text = effect(
            &[[0.0, 1.0, 0.0]],
            "(0.0, 0.0, 0.0)",
            &format!(r#"Meshes(file: "cube.obj", scale: "{s:?}")"#),
            "",
        );
        let lit = draw(&compile_in(&dir, &text), 1).lit_pixels(8) as f64;
        let side = s * focal / (4.0 - s / 2.0);
        let want = side * side;
        assert!(
            (lit - want).abs() < 0.08 * want,
            "scale {s}: {lit} pixels lit, a {side:.1} px square is {want:.0}"
        );
    }
}

#[test]
fn meshes_write_depth() {
    let dir = temp_dir("depth");
    // The near (red) cube is born first, so the far (green) one is drawn
    // after it: only the depth test keeps the near one in front.
    let text = effect(
        &[[0.0, 1.0, 0.5], [0.0, 1.0, -0.5]],
        "(0.0, 0.0, 0.0)",
        r#"Meshes(file: "cube.obj", scale: 0.4, color: "vec4(step(0.0, position.z), 1.0 - step(0.0, position.z), 0.0, 1.0)")"#,
        "light: Light(direction: (0.0, 0.0, 1.0), ambient: 0.5),",
    );
    let px = centre(&draw(&compile_in(&dir, &text), 1));
    assert!(
        px[0] > 200 && px[1] < 10,
        "the near red cube is hidden: {px:?}"
    );
}

#[test]
fn orient_turns_the_mesh() {
    let dir = temp_dir("orient");
    let axis = |velocity: &str, orient: &str| {
        let render = format!(r#"Meshes(file: "long.obj", orient: {orient})"#);
        let text = effect(&[[0.0, 1.0, 0.0]], velocity, &render, "");
        principal_axis(&draw(&compile_in(&dir, &text), 1), 8)
    };
    use std::f64::consts::FRAC_PI_2;
    // (velocity, orient, the screen axis expected, why)
    let cases = [
        // Its +z along the velocity: on screen, along the velocity's part
        // in the camera's plane.
        (
            "(1.0, 0.5, 0.0)",
            "AlongVelocity",
            0.5f64.atan(),
            "along (1, 0.5, 0)",
        ),
        // A quarter turn about y takes +z to +x; about x, to -y.
        (
            "(0.0, 0.0, 0.0)",
            r#"Rotation("vec3(0.0, 1.5707963, 0.0)")"#,
            0.0,
            "about y",
        ),
        (
            "(0.0, 0.0, 0.0)",
            r#"Rotation("vec3(1.5707963, 0.0, 0.0)")"#,
            FRAC_PI_2,
            "about x",
        ),
        // x before y: about x leaves +z at -y, about y leaves -y alone.
        (
            "(0.0, 0.0, 0.0)",
            r#"Rotation("vec3(1.5707963, 1.5707963, 0.0)")"#,
            FRAC_PI_2,
            "x then y",
        ),
    ];
    for (velocity, orient, want, why) in cases {
        let (a, e) = axis(velocity, orient);
        assert!(
            angle_between(a, want) < 3f64.to_radians() && e > 4.0,
            "{why}: axis at {:.1} degrees (want {:.1}), {e:.1} times longer than wide",
            a.to_degrees(),
            want.to_degrees()
        );
    }
    // As modelled, the long axis points at the camera: seen end on.
    let (_, e) = axis("(0.0, 0.0, 0.0)", r#"Rotation("vec3(0.0)")"#);
    assert!(e < 1.5, "end on: {e:.2} times longer than wide");
}

#[test]
fn a_random_orientation_is_its_own_and_kept() {
    let dir = temp_dir("random");
    let points: Vec<[f32; 3]> = (0..6).map(|i| [-1.25 + 0.5 * i as f32, 1.0, 0.0]).collect();
    let text = effect(
        &points,
        "(0.0, 0.0, 0.0)",
        r#"Meshes(file: "long.obj", orient: Random)"#,
        "",
    );
    let compiled = compile_in(&dir, &text);
    // Every particle is born by the 6th step.
    let early = draw(&compiled, 7);
    let late = draw(&compiled, 40);
    let changed = early.compare(&late, 0).expect("same size");
    assert!(
        changed.pixels == 0,
        "a particle's random orientation changed with its age: {changed:?}"
    );
    // Six particles, six orientations: the column each covers differs.
    let columns: Vec<usize> = (0..6)
        .map(|i| {
            let x0 = (W as f32 * (0.5 + (-1.25 + 0.5 * i as f32) * 0.15)) as u32;
            (x0.saturating_sub(10)..(x0 + 10).min(W))
                .flat_map(|x| (0..H).map(move |y| (x, y)))
                .filter(|&(x, y)| early.pixel(x, y)[..3].iter().any(|&c| c > 8))
                .count()
        })
        .collect();
    let mut distinct = columns.clone();
    distinct.sort();
    distinct.dedup();
    assert!(
        distinct.len() >= 4,
        "six random orientations look alike: lit pixels {columns:?}"
    );
}
