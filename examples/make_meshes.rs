//! Writes the meshes shipped under `meshes/` (see `meshes/README.md`):
//! `cargo run --example make_meshes [DIR]`, DIR defaulting to `meshes`.

use std::path::PathBuf;

use glam::Vec3;
use snowdrift::mesh::{Mesh, generate};

fn main() -> std::io::Result<()> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "meshes".into()));
    std::fs::create_dir_all(&dir)?;
    let meshes: [(&str, Mesh, &str); 6] = [
        (
            "sphere",
            generate::sphere(1.0, 48, 24),
            "generate::sphere(1.0, 48, 24)",
        ),
        (
            "box",
            generate::cuboid(Vec3::splat(0.5)),
            "generate::cuboid(Vec3::splat(0.5))",
        ),
        (
            "torus",
            generate::torus(0.7, 0.3, 48, 24),
            "generate::torus(0.7, 0.3, 48, 24)",
        ),
        (
            "statue",
            generate::statue(40, 10),
            "generate::statue(40, 10)",
        ),
        ("leaf", generate::leaf(8), "generate::leaf(8)"),
        (
            "pebble",
            generate::sphere(1.0, 10, 11),
            "generate::sphere(1.0, 10, 11)",
        ),
    ];
    for (name, mesh, call) in meshes {
        let path = dir.join(format!("{name}.obj"));
        let mut out = std::io::BufWriter::new(std::fs::File::create(&path)?);
        let shape = match mesh.boundary_edges() {
            0 => "closed, counter-clockwise seen from outside",
            _ => "an open sheet, counter-clockwise seen from above",
        };
        let comment = format!(
            "snowdrift: {call} (src/mesh/generate.rs), written by `cargo run --example make_meshes`.\n\
             {} vertices, {} triangles, {shape}.",
            mesh.positions.len(),
            mesh.triangles.len()
        );
        mesh.write_obj(&mut out, &comment)?;
        println!("{}: {} triangles", path.display(), mesh.triangles.len());
    }
    Ok(())
}
