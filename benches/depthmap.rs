//! Depth maps on the adapter the runtime picks (lavapipe without a GPU):
//! the time to bake one map of the statue (`bake/...`: shader module,
//! pipelines, render passes, until the GPU is done; no readback), and the
//! WGSL lookup over 2^18 points (`lookup/...`, ten dispatches per
//! iteration) with no maps (the baseline: read a point, write a sample),
//! one cube, and the three `Auto` maps. The lookup's cost per particle per
//! map is (lookup - baseline) / (10 * 2^18 * maps).
//!
//! ```text
//! cargo bench --bench depthmap -- --warm-up-time 1 --measurement-time 3
//! ```

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use snowdrift::depthmap::{Format, Layers, MapSpec, spec};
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
    group.finish();
}

fn lookup(c: &mut Criterion) {
    let gpu = gpu();
    let mesh = statue();
    let (lo, hi) = mesh.bounds();
    let mut x = 12345u32;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        (x >> 8) as f32 / 16777216.0
    };
    let points: Vec<Vec3> = (0..1 << 18)
        .map(|_| lo + (hi - lo) * Vec3::new(next(), next(), next()))
        .collect();
    let mut group = c.benchmark_group("lookup");
    let sets: [(&str, Vec<MapSpec>); 3] = [
        ("baseline_no_maps", vec![]),
        (
            "cube_fixed8_128",
            vec![MapSpec::Cube {
                resolution: 128,
                format: Format::Fixed8,
            }],
        ),
        ("auto_3_maps", spec::auto()),
    ];
    for (name, specs) in sets {
        let maps = bake::bake_textures(&gpu, &mesh, &specs).unwrap_or_else(|e| panic!("{e}"));
        let l = bake::GpuLookup::new(&gpu, &maps, &points).unwrap_or_else(|e| panic!("{e}"));
        group.bench_function(name, |b| {
            b.iter(|| l.run(&gpu, 10).unwrap_or_else(|e| panic!("{e}")))
        });
    }
    group.finish();
}

criterion_group!(benches, baking, lookup);
criterion_main!(benches);
