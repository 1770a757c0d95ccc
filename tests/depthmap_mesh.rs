//! Mesh loading: the shipped meshes, every error case, open meshes.

use std::path::Path;

use glam::Vec3;
use snowdrift::mesh::{self, MeshError, MeshWarning, Placement, generate};

fn parse(text: &str) -> Result<mesh::Loaded, MeshError> {
    mesh::parse_obj(
        Path::new("test.obj"),
        text.as_bytes(),
        &Placement::default(),
    )
}

#[test]
fn shipped_meshes_load_closed() {
    for (name, tris, lo, hi) in [
        ("sphere", 2208, Vec3::splat(-1.0), Vec3::splat(1.0)),
        ("box", 12, Vec3::splat(-0.5), Vec3::splat(0.5)),
        (
            "torus",
            2304,
            Vec3::new(-1.0, -0.3, -1.0),
            Vec3::new(1.0, 0.3, 1.0),
        ),
        (
            "statue",
            1600,
            Vec3::new(-0.6, 0.0, -0.6),
            Vec3::new(0.6, 2.0, 0.6),
        ),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("meshes/{name}.obj"));
        let m = mesh::load(&path, &Placement::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.mesh.triangles.len(), tris, "{name}");
        assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
        let (a, b) = m.mesh.bounds();
        assert!(
            a.abs_diff_eq(lo, 2e-3) && b.abs_diff_eq(hi, 2e-3),
            "{name}: bounds {a} {b}"
        );
        assert!(
            generate::signed_volume(&m.mesh) > 0.0,
            "{name} faces inward"
        );
    }
}

#[test]
fn shipped_meshes_are_what_the_generators_make() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    let m = mesh::load(&path, &Placement::default()).unwrap();
    let g = generate::statue(40, 10);
    // tobj renumbers vertices in the order faces use them: compare geometry.
    assert_eq!(m.mesh.triangles.len(), g.triangles.len());
    assert_eq!(m.mesh.positions.len(), g.positions.len());
    let sorted = |v: &[Vec3]| {
        let mut v: Vec<[f32; 3]> = v.iter().map(|p| p.to_array()).collect();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v
    };
    for (a, b) in sorted(&m.mesh.positions).iter().zip(sorted(&g.positions)) {
        assert!(Vec3::from(*a).abs_diff_eq(b.into(), 1e-5), "{a:?} {b:?}");
    }
    let (va, vb) = (
        generate::signed_volume(&m.mesh),
        generate::signed_volume(&g),
    );
    assert!((va - vb).abs() < 1e-4 * vb, "volume {va} vs {vb}");
}

#[test]
fn placement_scales_rotates_then_translates() {
    let text = "v 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n";
    let p = Placement {
        scale: 2.0,
        rotate_deg: Vec3::new(0.0, 90.0, 0.0),
        translate: Vec3::new(10.0, 0.0, 0.0),
    };
    let m = mesh::parse_obj(Path::new("t.obj"), text.as_bytes(), &p).unwrap();
    // (1,0,0) scaled to (2,0,0), turned 90 degrees about y to (0,0,-2), moved by +10 x.
    assert!(
        m.mesh.positions[0].abs_diff_eq(Vec3::new(10.0, 0.0, -2.0), 1e-5),
        "{}",
        m.mesh.positions[0]
    );
    assert!(
        m.mesh.positions[2].abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5),
        "{}",
        m.mesh.positions[2]
    );
}

#[test]
fn missing_file_says_where_paths_are_relative_to() {
    let e = mesh::load(Path::new("meshes/no_such.obj"), &Placement::default()).unwrap_err();
    assert!(matches!(e, MeshError::Unreadable { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("meshes/no_such.obj") && msg.contains("relative to the effect file"),
        "{msg}"
    );
}

#[test]
fn unreadable_file_is_an_error() {
    // A directory exists but cannot be read as a file.
    let e = mesh::load(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("meshes")
            .as_path(),
        &Placement::default(),
    )
    .unwrap_err();
    assert!(matches!(e, MeshError::Unreadable { .. }), "{e:?}");
}

#[test]
fn no_faces_is_an_error() {
    let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap_err();
    assert_eq!(
        e,
        MeshError::NoFaces {
            path: "test.obj".into(),
            vertices: 3
        }
    );
    assert!(e.to_string().contains("`f` lines"), "{e}");
    assert!(matches!(
        parse("").unwrap_err(),
        MeshError::NoFaces { vertices: 0, .. }
    ));
}

#[test]
fn a_built_mesh_naming_a_missing_vertex_is_an_error() {
    // An app's mesh built in memory, not read from OBJ: an index past the
    // vertices is an error naming the triangle, never a panic later.
    let m = mesh::Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        triangles: vec![[0, 1, 2], [0, 2, 7]],
    };
    let e = mesh::from_mesh(Path::new("built"), m, &Placement::default()).unwrap_err();
    assert_eq!(
        e,
        MeshError::BadIndex {
            path: "built".into(),
            triangle: 1,
            index: 7,
            vertices: 3
        }
    );
    assert!(e.to_string().contains("triangle 1 names vertex 7"), "{e}");
}

#[test]
fn nan_and_infinite_vertices_are_errors() {
    for bad in ["nan", "inf", "-inf"] {
        let e = parse(&format!("v 0 0 0\nv 1 {bad} 0\nv 0 1 0\nf 1 2 3\n")).unwrap_err();
        match &e {
            MeshError::NotFinite { index, .. } => assert_eq!(*index, 1, "{bad}"),
            other => panic!("{bad}: {other:?}"),
        }
        assert!(e.to_string().contains("vertex 1"), "{e}");
    }
}

#[test]
fn broken_obj_is_a_parse_error() {
    let e = parse("v 0 0 0\nf 1 2 7\n").unwrap_err();
    assert!(matches!(e, MeshError::Parse { .. }), "{e:?}");
    assert!(e.to_string().contains("Wavefront OBJ"), "{e}");
}

#[test]
fn bad_scale_is_an_error() {
    let p = Placement {
        scale: 0.0,
        ..Placement::default()
    };
    let e = mesh::parse_obj(
        Path::new("t.obj"),
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        &p,
    )
    .unwrap_err();
    assert!(matches!(e, MeshError::BadScale { .. }), "{e:?}");
}

#[test]
fn open_mesh_loads_with_its_boundary_edges() {
    // A cube without its top face: the four edges around the hole are open.
    let mut cube = generate::cuboid(Vec3::ONE);
    cube.triangles.remove(7);
    cube.triangles.remove(6); // the two +y triangles
    let mut text = Vec::new();
    cube.write_obj(&mut text, "open box").unwrap();
    let m = mesh::parse_obj(Path::new("open.obj"), &text, &Placement::default()).unwrap();
    assert_eq!(m.warnings, vec![MeshWarning::Open { boundary_edges: 4 }]);
    assert!(m.warnings[0].to_string().contains("4 boundary edges"));
    // One triangle alone: three boundary edges. A quad (two triangles): four.
    assert_eq!(
        parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
            .unwrap()
            .warnings,
        vec![MeshWarning::Open { boundary_edges: 3 }]
    );
    assert_eq!(
        parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
            .unwrap()
            .warnings,
        vec![MeshWarning::Open { boundary_edges: 4 }]
    );
}
