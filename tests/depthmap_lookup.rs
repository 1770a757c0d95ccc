//! The WGSL lookup (`shaders/depthmap_lookup.wgsl`) run on the GPU over
//! baked maps of every format and kind, against the CPU lookup.

mod common;

use glam::Vec3;
use snowdrift::depthmap::{Collider, Distance, Format, Layers, MapSpec};
use snowdrift::runtime::bake;

fn specs() -> Vec<MapSpec> {
    vec![
        MapSpec::Ortho {
            direction: Vec3::X,
            resolution: 64,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        },
        MapSpec::Ortho {
            direction: -Vec3::Y,
            resolution: 64,
            layers: Layers::FrontBack,
            format: Format::Float,
        },
        MapSpec::Ortho {
            direction: Vec3::new(1.0, 0.0, 1.0),
            resolution: 48,
            layers: Layers::FrontBack,
            format: Format::Fixed8,
        },
        MapSpec::Cube {
            resolution: 32,
            format: Format::Fixed8,
        },
        MapSpec::Cube {
            resolution: 32,
            format: Format::Float,
        },
    ]
}

/// Every format and kind at once on the statue: Fixed16, Float and Fixed8
/// front+back orthographic maps (one oblique), Fixed8 and Float cubes.
#[test]
fn wgsl_lookup_matches_cpu() {
    let gpu = common::gpu();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    let statue = snowdrift::mesh::load(&path, &Default::default())
        .unwrap()
        .mesh;
    let specs = specs();
    let textures = bake::bake_textures(gpu, &statue, &specs).unwrap_or_else(|e| panic!("{e}"));
    let maps: Vec<_> = textures
        .iter()
        .map(|t| bake::read_back(gpu, t).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let (lo, hi) = statue.bounds();
    let (c, e) = ((lo + hi) * 0.5, (hi - lo) * 0.65);
    let mut rng = common::rng::Rng::new(99);
    let n = 20_000usize;
    let points: Vec<Vec3> = (0..n)
        .map(|_| {
            let mut u = || 2.0 * rng.f64() as f32 - 1.0;
            c + e * Vec3::new(u(), u(), u())
        })
        .collect();
    for distance in [Distance::AlongRay, Distance::TangentPlane] {
        let collider = Collider {
            maps: maps.clone(),
            distance,
        };
        let lookup = bake::GpuLookup::with_distance(gpu, &textures, &points, distance)
            .unwrap_or_else(|e| panic!("{e}"));
        let got = lookup.samples(gpu).unwrap_or_else(|e| panic!("{e}"));
        let (mut mismatches, mut inside, mut max_err) = (0, 0, 0.0f32);
        for (p, g) in points.iter().zip(&got) {
            let cpu = collider.sample(*p);
            inside += usize::from(cpu.inside());
            let same = if cpu.f.is_finite() {
                let err = (g.f - cpu.f).abs();
                max_err = max_err.max(err);
                err <= 1e-4 * cpu.f.abs().max(1.0) && g.normal.dot(cpu.normal) > 0.999
            } else {
                g.f == f32::INFINITY && g.normal == Vec3::ZERO
            };
            if !same {
                mismatches += 1;
                if mismatches <= 5 {
                    println!("{distance:?}: differs at {p}: cpu {cpu:?}, gpu {g:?}");
                }
            }
        }
        println!(
            "WGSL vs CPU lookup ({distance:?}), 5 maps (Fixed16/Float/Fixed8 ortho, Fixed8/Float \
             cubes) on {}: {mismatches} of {n} points differ (max |df| {max_err:e}); {inside} inside",
            gpu.adapter_name()
        );
        // Both halves of the test must be exercised: points inside and outside.
        assert!(inside > n / 20 && inside < n / 2, "{inside} of {n} inside");
        // Float rounding may flip a silhouette threshold at a handful of points.
        assert!(
            mismatches <= n / 1000,
            "{distance:?}: {mismatches} of {n} points differ"
        );
    }
}

/// The kernel `bake::lookup_kernel_wgsl` generates (as the update pass
/// will), over single-layer maps too, on the torus and the sphere.
#[test]
fn generated_lookup_matches_cpu() {
    let gpu = common::gpu();
    let single = vec![
        MapSpec::Ortho {
            direction: Vec3::Z,
            resolution: 64,
            layers: Layers::Front,
            format: Format::Float,
        },
        MapSpec::Ortho {
            direction: Vec3::new(0.0, 1.0, 1.0),
            resolution: 64,
            layers: Layers::Back,
            format: Format::Fixed8,
        },
        MapSpec::Ortho {
            direction: Vec3::X,
            resolution: 32,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        },
        // No cube: from the torus's centre (in its hole) a cube sees only
        // the inner wall, and its "outside beyond the wall" would win.
    ];
    for (name, specs) in [
        ("torus", single),
        ("sphere", snowdrift::depthmap::spec::auto()),
    ] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("meshes/{name}.obj"));
        let mesh = snowdrift::mesh::load(&path, &Default::default())
            .unwrap()
            .mesh;
        let textures = bake::bake_textures(gpu, &mesh, &specs).unwrap_or_else(|e| panic!("{e}"));
        let maps: Vec<_> = textures
            .iter()
            .map(|t| bake::read_back(gpu, t).unwrap())
            .collect();
        let mut rng = common::rng::Rng::new(7);
        let points: Vec<Vec3> = (0..10_000)
            .map(|_| {
                let mut u = || 2.6 * rng.f64() as f32 - 1.3;
                Vec3::new(u(), u(), u())
            })
            .collect();
        // Both distances the generator writes (the update pass uses
        // `lookup::DEFAULT_DISTANCE`).
        for distance in [Distance::AlongRay, Distance::TangentPlane] {
            let collider = Collider {
                maps: maps.clone(),
                distance,
            };
            let lookup = bake::GpuLookup::with_distance(gpu, &textures, &points, distance)
                .unwrap_or_else(|e| panic!("{e}"));
            let got = lookup.samples(gpu).unwrap_or_else(|e| panic!("{e}"));
            let mut mismatches = 0;
            let mut inside = 0;
            for (p, g) in points.iter().zip(&got) {
                let cpu = collider.sample(*p);
                inside += usize::from(cpu.inside());
                let same = if cpu.f.is_finite() {
                    (g.f - cpu.f).abs() <= 1e-4 * cpu.f.abs().max(1.0)
                } else {
                    g.f == f32::INFINITY
                };
                if !same {
                    mismatches += 1;
                    if mismatches <= 5 {
                        println!("{name} {distance:?}: differs at {p}: cpu {cpu:?}, gpu {g:?}");
                    }
                }
            }
            println!(
                "{name} {distance:?}: generated lookup vs CPU: {mismatches} of {} differ, {inside} inside",
                points.len()
            );
            assert!(inside > 100, "{name}: {inside} inside");
            assert!(
                mismatches <= points.len() / 1000,
                "{name} {distance:?}: {mismatches} differ"
            );
        }
    }
}
