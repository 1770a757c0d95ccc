//! Depth maps on the adapter the runtime picks (lavapipe without a GPU):
//! the time to bake one map of the statue (`bake/...`: shader module,
//! pipelines, render passes, until the GPU is done; no readback), the
//! three `Auto` maps baked and rebaked (`bake/auto_3_maps_rebake`: the
//! same textures, the pipelines kept, as a deforming mesh's rebake), and the
//! WGSL lookup over 2^18 points (`lookup/...`, ten dispatches per
//! iteration) with no maps (the baseline: read a point, write a sample),
//! one cube, and the three `Auto` maps. The lookup's cost per particle per
//! map is (lookup - baseline) / (10 * 2^18 * maps). `lookup/auto_3_maps`
//! measures the tangent-plane distance the update pass uses,
//! `lookup/auto_3_maps_along_ray` the paper's. The `..._table` cases read
//! the 8+8-bit normals from the paper's 256^2 normal-index texture
//! (`normals: Table`) instead of decoding them with ALU (`normals: Alu`,
//! the others): same maps, same points.
//!
//! `step/...`: whole simulation steps (births done, update pass, readback
//! ring; until the GPU is done) of 2^18 particles drifting inside the
//! statue's bounds, without a collider and with the statue as a mesh
//! collider (`Auto`, and the four maps of `pipelines/statue_fountain.ron`),
//! same run: the collider's cost per particle per map is (step - no
//! collider) / (2^18 * maps). `slow` particles move less than a texel per
//! step (one sample: the plain lookup); `fast` ones about 3 m/s, a few
//! sub-steps of the tunnelling guard. `slow_auto_3_maps_table`: the same
//! with `normals: Table`.
//!
//! ```text
//! cargo bench --bench depthmap -- --warm-up-time 1 --measurement-time 3
//! ```

#[path = "../tests/common/rng.rs"]
mod rng;

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use rng::Rng;
use snowdrift::depthmap::{Distance, Format, Layers, MapSpec, Normals, spec};
use snowdrift::mesh::{self, Mesh};
use snowdrift::runtime::{Backend, Gpu, bake};

fn statue() -> Mesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    match mesh::load(&path, &Default::default()) {
        Ok(l) => l.mesh,
        Err(e) => panic!("{e}"),
    }
}

fn gpu() -> Gpu {
    match Gpu::headless(Backend::Vulkan) {
        Ok(g) => g,
        Err(e) => panic!("the depth-map benchmark needs a Vulkan adapter: {e}"),
    }
}

fn ortho(resolution: u32, layers: Layers, format: Format) -> MapSpec {
    MapSpec::Ortho {
        direction: -Vec3::Y,
        resolution,
        layers,
        format,
    }
}

fn baking(c: &mut Criterion) {
    let gpu = gpu();
    eprintln!("adapter: {}", gpu.adapter_name());
    let mesh = statue();
    let mut group = c.benchmark_group("bake");
    let cases = [
        (
            "ortho_frontback_fixed16_128",
            ortho(128, Layers::FrontBack, Format::Fixed16),
        ),
        (
            "ortho_frontback_fixed16_256",
            ortho(256, Layers::FrontBack, Format::Fixed16),
        ),
        (
            "ortho_frontback_fixed16_512",
            ortho(512, Layers::FrontBack, Format::Fixed16),
        ),
        (
            "ortho_front_float_256",
            ortho(256, Layers::Front, Format::Float),
        ),
        (
            "ortho_frontback_fixed8_256",
            ortho(256, Layers::FrontBack, Format::Fixed8),
        ),
        (
            "cube_fixed8_128",
            MapSpec::Cube {
                resolution: 128,
                format: Format::Fixed8,
            },
        ),
        (
            "cube_fixed8_256",
            MapSpec::Cube {
                resolution: 256,
                format: Format::Fixed8,
            },
        ),
    ];
    for (name, s) in cases {
        group.bench_function(name, |b| {
            b.iter(|| {
                let maps = bake::bake_textures(&gpu, &mesh, &[s]).unwrap_or_else(|e| panic!("{e}"));
                gpu.wait().unwrap_or_else(|e| panic!("{e}"));
                maps
            })
        });
    }
    // The three `Auto` maps baked from nothing (module, pipelines,
    // textures, passes), and rebaked into the same textures with the
    // pipelines kept, as `Simulation::rebake` does for a deforming mesh.
    let auto = spec::auto();
    group.bench_function("auto_3_maps", |b| {
        b.iter(|| {
            let maps = bake::bake_textures(&gpu, &mesh, &auto).unwrap_or_else(|e| panic!("{e}"));
            gpu.wait().unwrap_or_else(|e| panic!("{e}"));
            maps
        })
    });
    let mut baker = bake::Baker::new(&gpu).unwrap_or_else(|e| panic!("{e}"));
    let mut maps =
        bake::bake_textures_with(&gpu, &mut baker, &mesh, &auto).unwrap_or_else(|e| panic!("{e}"));
    group.bench_function("auto_3_maps_rebake", |b| {
        b.iter(|| {
            bake::render_maps(&gpu, &mut baker, &mesh, &mut maps).unwrap_or_else(|e| panic!("{e}"));
            gpu.wait().unwrap_or_else(|e| panic!("{e}"));
        })
    });
    group.finish();
}

fn lookup(c: &mut Criterion) {
    let gpu = gpu();
    let mesh = statue();
    let (lo, hi) = mesh.bounds();
    let mut rng = Rng::new(12345);
    let mut next = move || rng.f32();
    let points: Vec<Vec3> = (0..1 << 18)
        .map(|_| lo + (hi - lo) * Vec3::new(next(), next(), next()))
        .collect();
    let mut group = c.benchmark_group("lookup");
    let cube = vec![MapSpec::Cube {
        resolution: 128,
        format: Format::Fixed8,
    }];
    let (plane, alu, table) = (Distance::TangentPlane, Normals::Alu, Normals::Table);
    let sets: [(&str, Vec<MapSpec>, Distance, Normals); 6] = [
        ("baseline_no_maps", vec![], plane, alu),
        ("cube_fixed8_128", cube.clone(), plane, alu),
        ("cube_fixed8_128_table", cube, plane, table),
        ("auto_3_maps", spec::auto(), plane, alu),
        ("auto_3_maps_table", spec::auto(), plane, table),
        (
            "auto_3_maps_along_ray",
            spec::auto(),
            Distance::AlongRay,
            alu,
        ),
    ];
    for (name, specs, distance, normals) in sets {
        let maps = bake::bake_textures(&gpu, &mesh, &specs).unwrap_or_else(|e| panic!("{e}"));
        let l = bake::GpuLookup::with_options(&gpu, &maps, &points, distance, normals)
            .unwrap_or_else(|e| panic!("{e}"));
        group.bench_function(name, |b| {
            b.iter(|| l.run(&gpu, 10).unwrap_or_else(|e| panic!("{e}")))
        });
    }
    group.finish();
}

/// 2^18 particles kept inside the statue's bounds (an analytic container
/// box in every case) with random velocities of
/// `speed` (m/s), colliding with the statue through `maps` (RON), or not.
fn drift_effect(maps: Option<&str>, speed: f32) -> String {
    let statue = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    let (collider, update) = match maps {
        Some(m) => (
            format!(
                "\"statue\": Collide(shape: Mesh(file: \"{}\", maps: {m}), restitution: 0.5),",
                statue.display()
            ),
            "\"statue\", \"room\", \"never\"",
        ),
        None => (String::new(), "\"room\", \"never\""),
    };
    format!(
        r#"Effect(
    name: "drift",
    capacity: 262144,
    seed: 1,
    nodes: {{
        "fill": Spawn(
            bursts: [Burst(at: 0.0, count: 262144)],
            shape: Box(center: (0.0, 1.0, 0.0), half: (0.6, 1.0, 0.6)),
            init: {{
                "velocity": "normalize(vec3(uniform(-1.0, 1.0), uniform(-1.0, 1.0), uniform(-1.0, 1.0)) + vec3(1e-4)) * {speed:?}",
                "lifetime": 1000.0,
            }},
        ),
        {collider}
        // Keeps every particle inside the statue's bounds for the whole run.
        "room": Collide(shape: Box(center: (0.0, 1.0, 0.0), half: (0.6, 1.0, 0.6), inside: true), restitution: 1.0),
        "never": Kill(When("age > 900.0")),
    }},
    update: [{update}],
)"#
    )
}

fn stepping(c: &mut Criterion) {
    let gpu = gpu();
    let fountain_maps = "[Ortho(direction: (1.0, 0.0, 0.0), resolution: 256, layers: FrontBack, format: Fixed16), \
         Ortho(direction: (0.0, -1.0, 0.0), resolution: 256, layers: FrontBack, format: Fixed16), \
         Ortho(direction: (0.0, 0.0, 1.0), resolution: 256, layers: FrontBack, format: Fixed16), \
         Ortho(direction: (0.0, -1.0, 0.0), resolution: 512, layers: Front, format: Fixed8)]";
    let mut group = c.benchmark_group("step");
    let cases: [(&str, Option<&str>, f32); 6] = [
        ("slow_no_collider", None, 0.2),
        ("slow_auto_3_maps", Some("Auto"), 0.2),
        // The rest of the `Mesh` after `maps:`.
        ("slow_auto_3_maps_table", Some("Auto, normals: Table"), 0.2),
        ("slow_fountain_4_maps", Some(fountain_maps), 0.2),
        ("fast_no_collider", None, 3.0),
        ("fast_auto_3_maps", Some("Auto"), 3.0),
    ];
    for (name, maps, speed) in cases {
        let text = drift_effect(maps, speed);
        let file = snowdrift::SourceFile::new("drift.ron", text);
        let compiled = match snowdrift::compile(&file) {
            Ok(c) => c.compiled,
            Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
        };
        let mut sim =
            snowdrift::runtime::Simulation::new(&gpu, &compiled).unwrap_or_else(|e| panic!("{e}"));
        // The burst, then every particle alive.
        for _ in 0..3 {
            sim.step(1.0 / 60.0).unwrap_or_else(|e| panic!("{e}"));
        }
        group.bench_function(name, |b| {
            b.iter(|| {
                sim.step(1.0 / 60.0).unwrap_or_else(|e| panic!("{e}"));
                gpu.wait().unwrap_or_else(|e| panic!("{e}"));
            })
        });
    }
    group.finish();
}

criterion_group!(benches, baking, lookup, stepping);
criterion_main!(benches);
