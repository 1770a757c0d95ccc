//! The files a page has without a server: the shipped effects and the
//! assets they may name, built into the module (a few hundred KiB, less
//! than a round trip per file would cost on a first visit).
//!
//! Names are the paths from the repository root, the names
//! [`snowdrift::assets::resolve`] gives: an effect is compiled as
//! `pipelines/NAME.ron`, so `../meshes/statue.obj` in it asks for
//! `meshes/statue.obj`, as on the command line run from the root.

use snowdrift::assets::MemoryAssets;

/// The shipped effects: (menu name, file name, text). The default effect
/// is the first.
pub const EXAMPLES: &[(&str, &str, &str)] = &[
    (
        "fountain",
        "pipelines/fountain.ron",
        include_str!("../../pipelines/fountain.ron"),
    ),
    (
        "fireworks",
        "pipelines/fireworks.ron",
        include_str!("../../pipelines/fireworks.ron"),
    ),
    (
        "snow",
        "pipelines/snow.ron",
        include_str!("../../pipelines/snow.ron"),
    ),
    (
        "comets",
        "pipelines/comets.ron",
        include_str!("../../pipelines/comets.ron"),
    ),
    (
        "statue_fountain",
        "pipelines/statue_fountain.ron",
        include_str!("../../pipelines/statue_fountain.ron"),
    ),
    (
        "welding",
        "pipelines/welding.ron",
        include_str!("../../pipelines/welding.ron"),
    ),
    (
        "smoke",
        "pipelines/smoke.ron",
        include_str!("../../pipelines/smoke.ron"),
    ),
    (
        "statue_dust",
        "pipelines/statue_dust.ron",
        include_str!("../../pipelines/statue_dust.ron"),
    ),
    (
        "leaves",
        "pipelines/leaves.ron",
        include_str!("../../pipelines/leaves.ron"),
    ),
    (
        "flock",
        "pipelines/flock.ron",
        include_str!("../../pipelines/flock.ron"),
    ),
    (
        "splash",
        "pipelines/splash.ron",
        include_str!("../../pipelines/splash.ron"),
    ),
    (
        "sparks",
        "pipelines/sparks.ron",
        include_str!("../../pipelines/sparks.ron"),
    ),
    (
        "sparks_stateless",
        "pipelines/sparks_stateless.ron",
        include_str!("../../pipelines/sparks_stateless.ron"),
    ),
];

/// The meshes and textures an effect may name.
const ASSETS: &[(&str, &[u8])] = &[
    ("meshes/box.obj", include_bytes!("../../meshes/box.obj")),
    ("meshes/leaf.obj", include_bytes!("../../meshes/leaf.obj")),
    (
        "meshes/pebble.obj",
        include_bytes!("../../meshes/pebble.obj"),
    ),
    (
        "meshes/sphere.obj",
        include_bytes!("../../meshes/sphere.obj"),
    ),
    (
        "meshes/statue.obj",
        include_bytes!("../../meshes/statue.obj"),
    ),
    ("meshes/torus.obj", include_bytes!("../../meshes/torus.obj")),
    (
        "pipelines/textures/flake.png",
        include_bytes!("../../pipelines/textures/flake.png"),
    ),
    (
        "pipelines/textures/smoke.png",
        include_bytes!("../../pipelines/textures/smoke.png"),
    ),
];

/// The built-in assets as the compiler's asset source.
pub fn assets() -> MemoryAssets {
    let mut m = MemoryAssets::new();
    for (name, bytes) in ASSETS {
        m.insert(name, bytes.to_vec());
    }
    m
}

/// [`EXAMPLES`] as JSON: `[{"name", "file", "text"}]`.
pub fn examples_json() -> String {
    let list: Vec<serde_json::Value> = EXAMPLES
        .iter()
        .map(|(name, file, text)| serde_json::json!({ "name": name, "file": file, "text": text }))
        .collect();
    serde_json::Value::Array(list).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file of a folder with the extension, by repository path.
    fn shipped(folder: &str, ext: &str) -> Vec<String> {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
        let mut names: Vec<String> = std::fs::read_dir(format!("{root}/{folder}"))
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with(ext))
            .map(|n| format!("{folder}/{n}"))
            .collect();
        names.sort();
        names
    }

    #[test]
    fn every_shipped_effect_is_an_example() {
        let mut files: Vec<String> = EXAMPLES.iter().map(|e| e.1.to_string()).collect();
        files.sort();
        assert_eq!(files, shipped("pipelines", ".ron"));
        for (name, file, _) in EXAMPLES {
            assert_eq!(*file, format!("pipelines/{name}.ron"));
        }
    }

    #[test]
    fn every_shipped_mesh_and_texture_is_built_in() {
        let mut want = shipped("meshes", ".obj");
        want.extend(shipped("pipelines/textures", ".png"));
        let mut have: Vec<&str> = ASSETS.iter().map(|a| a.0).collect();
        have.sort();
        want.sort();
        assert_eq!(have, want);
    }

    #[test]
    fn the_examples_list_is_json_with_the_texts() {
        let v: serde_json::Value = serde_json::from_str(&examples_json()).unwrap();
        assert_eq!(v[0]["name"], "fountain");
        assert_eq!(v[0]["text"].as_str(), Some(EXAMPLES[0].2));
        assert_eq!(v.as_array().unwrap().len(), EXAMPLES.len());
    }
}
