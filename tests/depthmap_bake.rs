//! Baking on the GPU (lavapipe without one): f(P) from the baked maps
//! against the exact signed distance of a sphere and a box, per format and
//! resolution; the pictures `snowdrift bake` writes.

mod common;

use glam::Vec3;
use snowdrift::depthmap::image::{contact_sheet, encode_png};
use snowdrift::depthmap::{BakedMap, Collider, Distance, Format, Frame, Layers, MapSpec};
use snowdrift::mesh::{Mesh, generate};
use snowdrift::runtime::bake;

#[derive(Clone, Copy, Debug)]
enum Shape {
    /// Radius 1 at the origin.
    Sphere,
    /// Half extents (0.8, 0.5, 0.6) at the origin.
    Box,
}

const BOX: Vec3 = Vec3::new(0.8, 0.5, 0.6);

impl Shape {
    fn mesh(self) -> Mesh {
        match self {
            Shape::Sphere => generate::sphere(1.0, 128, 64),
            Shape::Box => generate::cuboid(BOX),
        }
    }

    fn sd(self, p: Vec3) -> f32 {
        match self {
            Shape::Sphere => p.length() - 1.0,
            Shape::Box => {
                let q = p.abs() - BOX;
                q.max(Vec3::ZERO).length() + q.x.max(q.y.max(q.z)).min(0.0)
            }
        }
    }
}

fn axis_maps(resolution: u32, format: Format) -> Vec<MapSpec> {
    [Vec3::X, Vec3::Y, Vec3::Z]
        .into_iter()
        .map(|direction| MapSpec::Ortho {
            direction,
            resolution,
            layers: Layers::FrontBack,
            format,
        })
        .collect()
}

/// The side of a texel in object units (the largest over the maps).
fn texel(maps: &[BakedMap]) -> f32 {
    maps.iter()
        .map(|m| match m.frame {
            Frame::Ortho {
                map_from_object, ..
            } => 2.0 / (m.resolution as f32 * map_from_object.row(0).truncate().length()),
            Frame::Cube { half, .. } => 2.0 * half.max_element() / m.resolution as f32,
        })
        .fold(0.0, f32::max)
}

struct Errors {
    texel: f32,
    /// max |f - sd| over points within one texel of the surface, in texels.
    near_max: f32,
    near_mean: f32,
    /// Points within one texel of the surface that read +inf (outside, no
    /// distance), and how many of them are inside.
    near_inf: usize,
    near_inf_inside: usize,
    /// Points farther than 1.5 texels from the surface on the wrong side.
    wrong_side: usize,
}

fn measure(shape: Shape, maps: Vec<BakedMap>, distance: Distance) -> Errors {
    let h = texel(&maps);
    let c = Collider { maps, distance };
    let (mut near_inf, mut near_inf_inside) = (0, 0);
    let n = 40;
    let (mut near_max, mut near_sum, mut near_n, mut wrong_side) = (0.0f32, 0.0f32, 0, 0);
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                // A grid over [-1.3, 1.3]^3, offset so no point sits on a texel centre plane.
                let t = |a: u32| -1.3 + 2.6 * (a as f32 + 0.37) / n as f32;
                let p = Vec3::new(t(i), t(j), t(k));
                let sd = shape.sd(p);
                let f = c.sample(p).f;
                if sd.abs() <= h && !f.is_finite() {
                    near_inf += 1;
                    near_inf_inside += usize::from(sd < 0.0);
                } else if sd.abs() <= h {
                    let e = (f - sd).abs() / h;
                    near_max = near_max.max(e);
                    near_sum += e;
                    near_n += 1;
                }
                if sd.abs() > 1.5 * h && (f < 0.0) != (sd < 0.0) {
                    wrong_side += 1;
                }
            }
        }
    }
    Errors {
        texel: h,
        near_max,
        near_mean: near_sum / near_n.max(1) as f32,
        near_inf,
        near_inf_inside,
        wrong_side,
    }
}

#[test]
fn baked_maps_approximate_the_signed_distance() {
    let gpu = common::gpu();
    println!(
        "f(P) from baked maps vs exact signed distance on {}",
        gpu.adapter_name()
    );
    println!(
        "{} grid points in [-1.3, 1.3]^3; near: |sd| <= one texel; errors |f - sd| in texels",
        40 * 40 * 40
    );
    println!(
        "shape  | maps                | f            | format  |   r | texel   | near max | near mean | wrong side | near inf"
    );
    let mut failures = Vec::new();
    for shape in [Shape::Sphere, Shape::Box] {
        let mesh = shape.mesh();
        let mut cases: Vec<(&str, Vec<MapSpec>)> = Vec::new();
        for r in [64, 128, 256] {
            for format in [Format::Float, Format::Fixed8, Format::Fixed16] {
                cases.push(("3 x FrontBack ortho", axis_maps(r, format)));
            }
            for format in [Format::Float, Format::Fixed8] {
                cases.push((
                    "Cube",
                    vec![MapSpec::Cube {
                        resolution: r,
                        format,
                    }],
                ));
            }
        }
        for (name, specs) in cases {
            let maps = bake::bake(gpu, &mesh, &specs).unwrap_or_else(|e| panic!("bake: {e}"));
            for distance in [Distance::AlongRay, Distance::TangentPlane] {
                let e = measure(shape, maps.clone(), distance);
                println!(
                    "{:<6} | {name:<19} | {:<12} | {:<7} | {:>3} | {:.5} | {:>8.3} | {:>9.3} | {:>10} | {:>3} ({} inside)",
                    format!("{shape:?}"),
                    format!("{distance:?}"),
                    format!("{:?}", specs[0].format()),
                    specs[0].resolution(),
                    e.texel,
                    e.near_max,
                    e.near_mean,
                    e.wrong_side,
                    e.near_inf,
                    e.near_inf_inside,
                );
                // The bounds measured (lavapipe, 2026-12-14), with some margin:
                // the paper's along-the-ray f within 3 texels of the exact
                // distance near the surface (it overestimates by 1/|n.d| where
                // the surface is oblique to every map: 2.62 texels measured),
                // the tangent-plane f within one texel (0.86 measured); no point
                // farther than 1.5 texels on the wrong side, and no point inside
                // within a texel of the surface reading "outside, far".
                let bound = match distance {
                    Distance::AlongRay => 3.0,
                    Distance::TangentPlane => 1.0,
                };
                if e.wrong_side > 0 || e.near_max > bound || e.near_inf_inside > 0 {
                    failures.push(format!("{shape:?} {name} {distance:?} {:?}: near max {} texels, wrong side {}, inside reading inf {}", specs[0], e.near_max, e.wrong_side, e.near_inf_inside));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Writes the contact sheets of the statue's maps (Auto plus a cube) where
/// an author would look, and checks what they show.
#[test]
fn statue_pictures() {
    let gpu = common::gpu();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    let statue = snowdrift::mesh::load(&path, &Default::default())
        .unwrap()
        .mesh;
    let mut specs = snowdrift::depthmap::spec::auto();
    specs.push(MapSpec::Cube {
        resolution: 128,
        format: Format::Fixed8,
    });
    let maps = bake::bake(gpu, &statue, &specs).unwrap_or_else(|e| panic!("bake: {e}"));
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("depthmaps");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, m) in maps.iter().enumerate() {
        let sheet = contact_sheet(m);
        assert_eq!(sheet.width, 2 * m.resolution);
        assert_eq!(sheet.height, m.layers.len() as u32 * m.resolution);
        let file = dir.join(format!("statue_map{i}.png"));
        std::fs::write(&file, encode_png(&sheet)).unwrap();
        println!("{}", file.display());
        // Every layer saw the statue; an orthographic footprint leaves a
        // border, while the cube, from inside the body, sees it everywhere.
        for layer in &m.layers {
            let seen = layer.texels.iter().filter(|t| t.depth.is_some()).count();
            let r = m.resolution as usize;
            if matches!(m.spec, MapSpec::Cube { .. }) {
                assert_eq!(seen, r * r, "map {i}: the cube saw gaps");
            } else {
                assert!(seen > 100, "map {i}: {seen} texels saw the statue");
                assert!(
                    layer.texels[..r].iter().all(|t| t.depth.is_none()),
                    "map {i}: top row"
                );
            }
        }
    }
    // Looking down -y (map 1 is along +y: front = the pedestal's underside
    // seen from below): the front layer's centre texel is the flat bottom,
    // its normal -y; the back layer's centre texel is the top of the head, +y.
    let m = &maps[1];
    let r = m.resolution as usize;
    let centre = r / 2 * r + r / 2;
    let (front, back) = (m.layers[0].texels[centre], m.layers[1].texels[centre]);
    assert!(front.normal.dot(-Vec3::Y) > 0.99, "{front:?}");
    assert!(back.normal.dot(Vec3::Y) > 0.95, "{back:?}");
    assert!(
        front.depth.unwrap() < 0.02 && back.depth.unwrap() > 0.98,
        "{front:?} {back:?}"
    );
}

/// A rebake reuses the baker's pipelines (it builds none) and rasterises
/// the same maps a fresh bake does; a rebake with other vertices changes
/// them.
#[test]
fn a_rebake_reuses_the_pipelines_and_bakes_the_same_maps() {
    let gpu = common::gpu();
    let mesh = Shape::Sphere.mesh();
    let mut specs = axis_maps(64, Format::Fixed16);
    specs.push(MapSpec::Cube {
        resolution: 32,
        format: Format::Fixed8,
    });
    specs.push(MapSpec::Ortho {
        direction: -Vec3::Y,
        resolution: 64,
        layers: Layers::Front,
        format: Format::Float,
    });
    let read = |maps: &[bake::MapTexture]| -> Vec<BakedMap> {
        maps.iter()
            .map(|m| bake::read_back(gpu, m).expect("read back"))
            .collect()
    };
    let mut baker = bake::Baker::new(gpu).expect("the bake's shader");
    let mut maps =
        bake::bake_textures_with(gpu, &mut baker, &mesh, &specs).expect("the first bake");
    let made = baker.pipelines_made();
    // Fixed16 front and back, the cube's faces, Float front: at least 3.
    assert!(made >= 3, "{made} pipelines");
    let first = read(&maps);

    // The same mesh again into the same textures: nothing new built, the
    // same texels.
    bake::render_maps(gpu, &mut baker, &mesh, &mut maps).expect("a rebake");
    assert_eq!(baker.pipelines_made(), made);
    assert!(
        read(&maps) == first,
        "a rebake of the same mesh changed the maps"
    );

    // A sphere of half the size: the maps change, no pipeline is built.
    let small = Mesh {
        positions: mesh.positions.iter().map(|p| *p * 0.5).collect(),
        triangles: mesh.triangles.clone(),
    };
    bake::render_maps(gpu, &mut baker, &small, &mut maps).expect("a rebake");
    assert_eq!(baker.pipelines_made(), made);
    assert!(
        read(&maps) != first,
        "the smaller sphere baked the same maps"
    );
    // And they are what a fresh bake of the small sphere gives.
    let fresh = bake::bake(gpu, &small, &specs).expect("a fresh bake");
    assert!(read(&maps) == fresh, "a rebake differs from a fresh bake");
}
