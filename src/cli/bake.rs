//! `snowdrift bake FILE --out DIR`: every depth map of every mesh collider,
//! baked on the GPU as the simulation bakes them, written as PNG pictures so
//! an author can see what the particles see.
//!
//! Per layer of each map two files, `COLLIDER-mapK-KIND-LAYER-depth.png`
//! (depth as grey: near white, far black, no surface transparent) and
//! `...-normal.png` (the decoded normal as colour, (n + 1) / 2), each r x r.
//! K counts the collider's maps from 0 in the order written; KIND is
//! `ortho` or `cube`; LAYER is `front`, `back` or a cube face (`px`, `nx`,
//! `py`, `ny`, `pz`, `nz`). Every file is written atomically.

use std::path::Path;

use snowdrift::depthmap::image::{Rgba8, depth_image, normal_image};
use snowdrift::depthmap::lookup::Side;
use snowdrift::depthmap::{BakedMap, MapSpec};
use snowdrift::io::write_atomic;
use snowdrift::ir::{OpKind, Shape};
use snowdrift::render::image::Image;
use snowdrift::runtime::{Backend, Gpu};

pub fn run(file: &Path, out: &Path, backend: Backend) -> bool {
    match bake(file, out, backend) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("{}: error: {e}", file.display());
            false
        }
    }
}

/// A name safe in a file name: letters, digits, `-` and `_` kept, the rest `_`.
fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn layer_name(side: Side) -> &'static str {
    match side {
        Side::Front => "front",
        Side::Back => "back",
        Side::CubeFace(k) => ["px", "nx", "py", "ny", "pz", "nz"]
            .get(k as usize)
            .copied()
            .unwrap_or("face"),
    }
}

/// The file names and pictures of one baked map (`k`: its place in the
/// collider's list).
fn pictures(collider: &str, k: usize, map: &BakedMap) -> Vec<(String, Rgba8)> {
    let kind = match map.spec {
        MapSpec::Ortho { .. } => "ortho",
        MapSpec::Cube { .. } => "cube",
    };
    let stem = format!("{}-map{k}-{kind}", file_safe(collider));
    map.layers
        .iter()
        .flat_map(|layer| {
            let l = layer_name(layer.side);
            [
                (format!("{stem}-{l}-depth.png"), depth_image(map, layer)),
                (format!("{stem}-{l}-normal.png"), normal_image(map, layer)),
            ]
        })
        .collect()
}

fn bake(file: &Path, out: &Path, backend: Backend) -> Result<(), String> {
    let Some((_, compilation)) = super::compile_file(file) else {
        return Err("the effect has errors (see above)".into());
    };
    // Every system's mesh colliders (node names are unique in the effect).
    let colliders: Vec<_> = compilation
        .compiled
        .irs()
        .flat_map(|ir| &ir.ops)
        .filter_map(|o| match &o.kind {
            OpKind::Collide(c) => match &c.shape {
                Shape::Mesh(m) => Some((o.name.as_str(), &**m)),
                _ => None,
            },
            _ => None,
        })
        .collect();
    if colliders.is_empty() {
        return Err(
            "the effect has no mesh collider (`Collide(shape: Mesh(..))`): nothing to bake".into(),
        );
    }
    let gpu = Gpu::headless(backend).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut written = 0;
    for (name, mesh) in colliders {
        let start = std::time::Instant::now();
        let maps = snowdrift::runtime::bake::bake(&gpu, &mesh.mesh, &mesh.maps)
            .map_err(|e| format!("collider `{name}`: {e}"))?;
        let seconds = start.elapsed().as_secs_f64();
        for (k, map) in maps.iter().enumerate() {
            for (file_name, img) in pictures(name, k, map) {
                let path = out.join(&file_name);
                let png = Image::new(img.width, img.height, img.pixels)
                    .ok_or("internal error: a baked picture has the wrong size")?
                    .to_png()?;
                write_atomic(&path, &png)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
                written += 1;
            }
        }
        eprintln!(
            "`{name}` ({}): {} maps baked in {:.3} s",
            mesh.file,
            maps.len(),
            seconds
        );
    }
    eprintln!(
        "wrote {written} pictures to {} on {}",
        out.display(),
        gpu.adapter_name()
    );
    Ok(())
}
