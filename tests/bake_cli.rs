//! `snowdrift bake FILE --out DIR`: every layer of every map of every mesh
//! collider as a depth and a normal picture, the sizes the maps have, and
//! pictures that show the mesh (a sphere's depth is nearest at its centre,
//! its normal there faces the viewer).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use common::cli::snowdrift;
use snowdrift::render::Image;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("snowdrift-bake-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn names_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

fn picture(dir: &Path, name: &str) -> Image {
    let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    Image::from_png(&bytes).unwrap_or_else(|e| panic!("{name} is not a PNG: {e}"))
}

#[test]
fn every_layer_of_every_map_is_written_as_pictures() {
    let dir = temp_dir("two");
    let out = dir.to_str().expect("utf-8 path");
    let run = snowdrift(["bake", "tests/bake/two_colliders.ron", "--out", out]);
    let err = &run.stderr;
    assert!(run.ok(), "{err}");

    // The names follow from the effect: `statue` has Auto (three two-sided
    // orthographic maps), `ball` a cube (six faces) and a front map.
    let mut want = BTreeSet::new();
    let mut add = |stem: String, res: u32, sizes: &mut Vec<(String, u32)>| {
        for kind in ["depth", "normal"] {
            let n = format!("{stem}-{kind}.png");
            want.insert(n.clone());
            sizes.push((n, res));
        }
    };
    let mut sizes = Vec::new();
    for k in 0..3 {
        for layer in ["front", "back"] {
            add(format!("statue-map{k}-ortho-{layer}"), 128, &mut sizes);
        }
    }
    for face in ["px", "nx", "py", "ny", "pz", "nz"] {
        add(format!("ball-map0-cube-{face}"), 32, &mut sizes);
    }
    add("ball-map1-ortho-front".into(), 48, &mut sizes);
    let got = names_in(&dir);
    assert_eq!(got, want, "exactly these files, no temporary ones\n{err}");
    assert_eq!(got.len(), 26);
    for (name, res) in &sizes {
        let img = picture(&dir, name);
        assert_eq!((img.width, img.height), (*res, *res), "{name}");
    }

    // The sphere seen along +x: a disc of surface in a square footprint.
    let depth = picture(&dir, "ball-map1-ortho-front-depth.png");
    let normal = picture(&dir, "ball-map1-ortho-front-normal.png");
    let covered: Vec<(u32, u32, u8)> = (0..48)
        .flat_map(|y| (0..48).map(move |x| (x, y)))
        .filter_map(|(x, y)| {
            let p = depth.pixel(x, y);
            (p[3] == 255).then_some((x, y, p[0]))
        })
        .collect();
    let greys: BTreeSet<u8> = covered.iter().map(|c| c.2).collect();
    assert!(greys.len() > 10, "depth is not uniform: {greys:?}");
    // The footprint's corners lie outside the disc: no surface there.
    for (x, y) in [(0, 0), (47, 0), (0, 47), (47, 47)] {
        assert_eq!(depth.pixel(x, y)[3], 0, "corner ({x}, {y}) saw nothing");
    }
    // A disc covers pi/4 of its bounding square, and the footprint is the
    // square with a texel of margin each side (h = e r / (r - 2)).
    let fraction = covered.len() as f64 / (48.0 * 48.0);
    let disc = std::f64::consts::FRAC_PI_4 * (46.0f64 / 48.0).powi(2);
    assert!(
        (fraction - disc).abs() < 0.02,
        "covered {fraction}, disc {disc}"
    );
    // Nearest (brightest) at the centre, falling off toward the rim.
    let at = |x: u32, y: u32| depth.pixel(x, y)[0] as u16;
    let centre = at(24, 24).max(at(23, 23)).max(at(23, 24)).max(at(24, 23));
    let brightest = greys.iter().copied().max().unwrap_or(0) as u16;
    assert!(
        centre + 2 >= brightest,
        "centre {centre}, brightest {brightest}"
    );
    let rim = covered
        .iter()
        .filter(|&&(x, y, _)| {
            let (dx, dy) = (x as f64 - 23.5, y as f64 - 23.5);
            (dx * dx + dy * dy).sqrt() > 21.0
        })
        .map(|c| c.2 as u16)
        .max()
        .expect("texels near the rim");
    assert!(rim + 60 < centre, "rim {rim}, centre {centre}");
    // Looking along +x, the surface seen at the centre faces -x: colour
    // ((-1 + 1) / 2, (0 + 1) / 2, (0 + 1) / 2) = (0, 128, 128).
    let n = normal.pixel(24, 24);
    assert!(
        n[0] < 30 && (n[1] as i32 - 128).abs() < 30 && (n[2] as i32 - 128).abs() < 30,
        "{n:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bake_without_a_mesh_collider_or_with_errors_writes_nothing() {
    let dir = temp_dir("none");
    let out = dir.to_str().expect("utf-8 path");
    let run = snowdrift(["bake", "pipelines/fountain.ron", "--out", out]);
    let err = &run.stderr;
    assert!(!run.ok());
    assert!(err.contains("no mesh collider"), "{err}");
    assert!(err.contains("pipelines/fountain.ron: error:"), "{err}");
    let run = snowdrift(["bake", "tests/wrong/mesh_file_missing.ron", "--out", out]);
    let err = &run.stderr;
    assert!(!run.ok());
    assert!(
        err.starts_with("tests/wrong/mesh_file_missing.ron:10:23: error: cannot read mesh"),
        "{err}"
    );
    assert!(names_in(&dir).is_empty(), "{:?}", names_in(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}
