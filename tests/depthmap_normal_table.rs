//! `normals: Table` (the paper's 256^2 normal-index texture) against
//! `normals: Alu` (`oct_decode` in the shader), on the GPU (lavapipe without
//! one):
//!
//! - every one of the 65536 16-bit codes: the table's texel, loaded on the
//!   GPU, is the CPU decoder's normal bit for bit (it is uploaded from it),
//!   and within 4 ulps per component of the GPU's ALU decode (the bound
//!   `tests/depthmap_octahedral.rs` holds the ALU decode to against the CPU;
//!   measured on lavapipe: 1 ulp, in 36382 codes, at most 3.3e-6 degrees);
//! - the generated lookup over Fixed8 and Fixed16 maps of the sphere and the
//!   box: the same f (relative 1e-5; measured 2.2e-7) and normals (dot >
//!   0.99999; measured 0.9999998) at every grid point;
//! - rain on the sphere through the update pass: the same positions at
//!   every check, within 1e-5 with `on_contact: Stick` (measured 6e-8) and
//!   1e-3 with `Bounce` (measured 4.2e-4: a normal one ulp off changes a
//!   bounce by about that much, and later bounces carry it on).

mod common;

use common::*;
use glam::Vec3;
use snowdrift::depthmap::normals::{self, TABLE_SIZE};
use snowdrift::depthmap::octahedral::{self, OctBits};
use snowdrift::depthmap::{Distance, Format, Layers, MapSpec, Normals};
use snowdrift::runtime::bake;

const KERNEL: &str = r#"
@group(0) @binding(0) var dm_normal_table: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(256)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let code = id.x;
    if code >= 65536u { return; }
    out[2u * code] = vec4<f32>(dm_table_normal(dm_normal_table, code), 0.0);
    out[2u * code + 1u] = vec4<f32>(oct_decode(code, 8u), 0.0);
}
"#;

fn ulps(a: f32, b: f32) -> u32 {
    if a == b {
        return 0; // also +0 and -0
    }
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
}

/// Every code, decoded on the GPU from the table and with ALU.
#[test]
fn every_code_decodes_the_same_from_the_table_as_with_alu() {
    let gpu = gpu();
    let src = format!(
        "{}\n{}\n{}\n{KERNEL}",
        octahedral::WGSL,
        snowdrift::depthmap::lookup::LOOKUP_WGSL,
        normals::TABLE_WGSL
    );
    let module = common::kernel::module(gpu, "normal table test", &src);
    let table = bake::NormalTable::new(gpu);
    let n = (TABLE_SIZE * TABLE_SIZE) as usize;
    let bytes = (n * 2 * 16) as u64;
    let out = common::kernel::output(gpu, bytes);
    common::kernel::dispatch(
        gpu,
        &module,
        vec![
            wgpu::BindingResource::TextureView(&table.view),
            out.as_entire_binding(),
        ],
        (n as u32).div_ceil(256),
    );
    let got: Vec<[f32; 4]> = common::kernel::read(gpu, &out, bytes);

    let (mut table_vs_cpu, mut table_vs_alu, mut differ) = (0u32, 0u32, 0usize);
    let mut max_angle = 0.0f64;
    for code in 0..n as u32 {
        let cpu = octahedral::decode(code, OctBits::B16).to_array();
        let t = got[2 * code as usize];
        let a = got[2 * code as usize + 1];
        let mut d = 0;
        for c in 0..3 {
            table_vs_cpu = table_vs_cpu.max(ulps(t[c], cpu[c]));
            d = d.max(ulps(t[c], a[c]));
        }
        table_vs_alu = table_vs_alu.max(d);
        differ += usize::from(d > 0);
        max_angle = max_angle.max(octahedral::angle_deg(
            Vec3::new(t[0], t[1], t[2]),
            Vec3::new(a[0], a[1], a[2]),
        ));
    }
    println!(
        "{n} codes on {}: table vs CPU decoder max {table_vs_cpu} ulps; table vs GPU ALU decode \
         max {table_vs_alu} ulps per component ({differ} codes differ at all, max angle \
         {max_angle:.2e} degrees)",
        gpu.adapter_name()
    );
    assert_eq!(
        table_vs_cpu, 0,
        "the table must hold the CPU decoder's normals"
    );
    assert!(
        table_vs_alu <= 4,
        "table and ALU decodes differ by {table_vs_alu} ulps"
    );
    assert!(
        max_angle < 1e-4,
        "table and ALU normals {max_angle} degrees apart"
    );
}

fn mesh(rel: &str) -> snowdrift::mesh::Mesh {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    snowdrift::mesh::load(&path, &Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .mesh
}

/// The generated lookup with the table against the one with ALU, over
/// every fixed-point map kind, on a grid through and around the mesh.
#[test]
fn lookup_with_the_table_matches_alu() {
    let gpu = gpu();
    let specs = vec![
        MapSpec::Ortho {
            direction: Vec3::new(1.0, 0.2, 0.1),
            resolution: 64,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        },
        MapSpec::Ortho {
            direction: -Vec3::Y,
            resolution: 48,
            layers: Layers::Front,
            format: Format::Fixed8,
        },
        MapSpec::Cube {
            resolution: 32,
            format: Format::Fixed8,
        },
    ];
    for file in ["meshes/sphere.obj", "meshes/box.obj"] {
        let m = mesh(file);
        let textures = bake::bake_textures(gpu, &m, &specs).unwrap_or_else(|e| panic!("{e}"));
        let (lo, hi) = m.bounds();
        let (c, e) = ((lo + hi) * 0.5, (hi - lo) * 1.0);
        let k = 40;
        let mut points = Vec::new();
        for i in 0..k {
            for j in 0..k {
                for l in 0..k {
                    let u = |a: usize| 2.0 * (a as f32 + 0.5) / k as f32 - 1.0;
                    points.push(c + e * Vec3::new(u(i), u(j), u(l)));
                }
            }
        }
        let run = |normals| {
            bake::GpuLookup::with_options(gpu, &textures, &points, Distance::TangentPlane, normals)
                .and_then(|l| l.samples(gpu))
                .unwrap_or_else(|err| panic!("{file} {normals:?}: {err}"))
        };
        let (alu, table) = (run(Normals::Alu), run(Normals::Table));
        let (mut inside, mut far, mut max_df, mut min_dot) = (0, 0, 0.0f32, 1.0f32);
        for (p, (a, t)) in points.iter().zip(alu.iter().zip(&table)) {
            if a.f.is_infinite() {
                far += 1;
                assert_eq!(a, t, "{file} at {p}: outside for ALU only");
                continue;
            }
            inside += usize::from(a.inside());
            let df = (a.f - t.f).abs() / a.f.abs().max(1.0);
            max_df = max_df.max(df);
            min_dot = min_dot.min(a.normal.dot(t.normal));
            assert!(
                df <= 1e-5 && a.normal.dot(t.normal) > 0.99999,
                "{file} at {p}: ALU {a:?}, table {t:?}"
            );
        }
        println!(
            "{file}, {} points (Fixed16, Fixed8 ortho, Fixed8 cube) on {}: table vs ALU max \
             relative |df| {max_df:e}, min normal dot {min_dot}; {inside} inside, {far} outside \
             every map",
            points.len(),
            gpu.adapter_name()
        );
        assert!(
            inside > points.len() / 50 && inside < points.len() / 2,
            "{inside} inside"
        );
    }
}

fn rain(normals: &str, contact: &str) -> String {
    let sphere = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/sphere.obj");
    format!(
        r#"Effect(
    name: "rain",
    capacity: 2000,
    seed: 3,
    nodes: {{
        "rain": Spawn(
            bursts: [Burst(at: 0.0, count: 2000)],
            shape: Box(center: (0.0, 2.0, 0.0), half: (1.0, 0.4, 1.0)),
            init: {{ "lifetime": 1000.0 }},
        ),
        "gravity": Gravity((0.0, -9.81, 0.0)),
        "ball": Collide(
            shape: Mesh(
                file: "{}",
                maps: [
                    Ortho(direction: (0.0, -1.0, 0.0), resolution: 128, layers: FrontBack, format: Fixed16),
                    Cube(resolution: 64, format: Fixed8),
                ],
                normals: {normals},
            ),
            restitution: 0.2,
            friction: 0.8,
            on_contact: {contact},
            radius: 0.01,
        ),
        "floor": Collide(shape: Plane(normal: (0.0, 1.0, 0.0), offset: -1.5), restitution: 0.0, friction: 1.0),
        "never": Kill(When("age > 900.0")),
    }},
    update: ["gravity", "ball", "floor", "never"],
)"#,
        sphere.display()
    )
}

/// Rain on the sphere through the update pass, once per decoding, same
/// seed: the same particles in the same places.
#[test]
fn rain_with_the_table_settles_where_alu_does() {
    let bounds = [("Stick", 1e-5), ("Bounce", 1e-3)];
    for (contact, bound) in bounds {
        let compiled = |n| compile(&rain(n, contact));
        let table = compiled("Table");
        let update = common::one(&table)
            .passes
            .iter()
            .find(|p| p.wgsl.contains("dm_normal_table"))
            .map(|p| p.wgsl.clone());
        let update = update.unwrap_or_else(|| panic!("no pass binds the table"));
        assert!(
            update.contains("dm_normal_fixed16_table(")
                && update.contains("dm_normal_fixed8_table(")
        );
        let alu = compiled("Alu");
        assert!(
            common::one(&alu)
                .passes
                .iter()
                .all(|p| !p.wgsl.contains("dm_normal_table"))
        );
        let (mut a, mut t) = (sim(&alu), sim(&table));
        let (mut max_d, mut on_it) = (0.0f64, 0usize);
        for _ in 0..6 {
            steps(&mut a, 15, 1.0 / 60.0);
            steps(&mut t, 15, 1.0 / 60.0);
            let (pa, pt) = (particles(&mut a), particles(&mut t));
            assert_eq!(pa.len(), pt.len(), "{contact}: particle counts differ");
            on_it = 0;
            for i in 0..pa.len() {
                let (x, y) = (pa.position(i), pt.position(i));
                let d = dist(x, y.map(f64::from));
                max_d = max_d.max(d);
                let r = length(y);
                on_it += usize::from(r < 1.05);
            }
        }
        println!(
            "rain of 2000 on the sphere, on_contact: {contact}, 90 steps on {}: table vs ALU \
             positions at most {max_d:e} apart at every check (bound {bound:e}); {on_it} on the \
             sphere at the end",
            gpu().adapter_name()
        );
        assert!(max_d <= bound, "{contact}: positions {max_d} apart");
        assert!(on_it > 100, "{contact}: only {on_it} reached the sphere");
    }
}
