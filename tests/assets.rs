//! The compiler reads the files an effect names through an asset source:
//! the same effect, with a mesh collider and a sprite texture, compiles to
//! the same modules from memory as from the file system, and a name the
//! source does not hold is an error at the string that names it.

use snowdrift::assets::MemoryAssets;
use snowdrift::{Compilation, Overrides, SourceFile};

const EFFECT: &str = "pipelines/statue_fountain.ron";
const MESH: &str = "meshes/statue.obj";
const TEXTURE: &str = "pipelines/textures/flake.png";

/// The shipped statue fountain (a mesh collider) with a sprite texture.
fn textured_statue() -> SourceFile {
    let text = std::fs::read_to_string(EFFECT).expect("the shipped effect");
    let blend = "blend: Opaque,";
    assert_eq!(text.matches(blend).count(), 1, "one `{blend}` to extend");
    let text = text.replace(
        blend,
        "blend: Opaque,\n        texture: \"textures/flake.png\",",
    );
    SourceFile::new(EFFECT, text)
}

fn compiled(r: Result<Compilation, Vec<snowdrift::Diagnostic>>, file: &SourceFile) -> Compilation {
    r.unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, file)))
}

#[test]
fn memory_and_files_give_the_same_modules() {
    let file = textured_statue();
    let from_files = compiled(snowdrift::compile(&file), &file);
    let mut memory = MemoryAssets::new();
    memory.insert(MESH, std::fs::read(MESH).expect("the mesh"));
    memory.insert(TEXTURE, std::fs::read(TEXTURE).expect("the texture"));
    let from_memory = compiled(
        snowdrift::compile_with_assets(&file, &Overrides::default(), &memory),
        &file,
    );

    assert_eq!(from_files.assets, [MESH, TEXTURE]);
    assert_eq!(from_memory.assets, from_files.assets);
    let (a, b) = (&from_files.compiled, &from_memory.compiled);
    assert_eq!(a.systems.len(), b.systems.len());
    for (a, b) in a.systems.iter().zip(&b.systems) {
        assert_eq!(a.passes.len(), b.passes.len());
        for (x, y) in a.passes.iter().zip(&b.passes) {
            assert_eq!(x.desc.name, y.desc.name);
            assert_eq!(x.wgsl, y.wgsl, "pass {}", x.desc.name);
        }
        assert_eq!(format!("{:?}", a.desc), format!("{:?}", b.desc));
    }
    // The mesh's collider and the texture's bytes came through.
    let texture = |c: &snowdrift::Compiled| {
        c.system("statue_fountain")
            .expect("the one system")
            .ir
            .render
            .as_ref()
            .and_then(|r| r.texture.clone())
            .expect("a textured effect")
    };
    assert_eq!(texture(a).name, TEXTURE);
    assert_eq!(&*texture(b).bytes, &std::fs::read(TEXTURE).unwrap()[..]);
    let passes = || a.systems.iter().flat_map(|s| &s.passes);
    assert!(passes().any(|p| p.wgsl.contains("depth_map_0")));
}

#[test]
fn a_name_the_source_lacks_is_an_error_at_its_string() {
    let file = textured_statue();
    let mut memory = MemoryAssets::new();
    memory.insert(TEXTURE, std::fs::read(TEXTURE).expect("the texture"));
    let Err(d) = snowdrift::compile_with_assets(&file, &Overrides::default(), &memory) else {
        panic!("an effect whose mesh is missing compiled");
    };
    let shown = snowdrift::diag::render_all(&d, &file);
    assert!(
        shown.contains("cannot read mesh `meshes/statue.obj`"),
        "{shown}"
    );
    assert!(shown.contains("no such file"), "{shown}");
    // At the `file:` string of the collider.
    let at = file
        .text()
        .find("\"../meshes/statue.obj\"")
        .expect("the string");
    assert!(d.iter().any(|d| d.span.start as usize == at), "{shown}");
}
