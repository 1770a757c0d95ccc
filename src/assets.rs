//! Where the compiler gets the files an effect names (collider meshes,
//! the sprite texture): an [`AssetSource`] maps a name to bytes. The
//! compiler opens no file itself, so the same effect compiles from the
//! file system ([`FileSystem`], what [`crate::compile`] uses), from memory
//! ([`MemoryAssets`]: tests, a browser), or from an app's own asset system.
//!
//! A name is the path as written in the effect, joined to the effect
//! file's folder, with `.` and `dir/..` folded away and `/` between parts
//! ([`resolve`]): `pipelines/statue.ron` naming `../meshes/box.obj` asks
//! for `meshes/box.obj`, the path a reader would type.

use std::collections::BTreeMap;
use std::sync::Arc;

/// A name to bytes: the files an effect names.
pub trait AssetSource {
    /// The bytes of `name` ([`resolve`]d), or why there are none (shown
    /// after "cannot read ...", so say what is wrong: "no such file").
    fn read(&self, name: &str) -> Result<Vec<u8>, String>;
}

impl std::fmt::Debug for dyn AssetSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AssetSource")
    }
}

/// The file system, names relative to the working directory.
#[derive(Clone, Copy, Debug, Default)]
pub struct FileSystem;

impl AssetSource for FileSystem {
    fn read(&self, name: &str) -> Result<Vec<u8>, String> {
        std::fs::read(name).map_err(|e| e.to_string())
    }
}

/// Files in memory, by name.
#[derive(Clone, Debug, Default)]
pub struct MemoryAssets {
    files: BTreeMap<String, Vec<u8>>,
}

impl MemoryAssets {
    /// No files.
    pub fn new() -> MemoryAssets {
        MemoryAssets::default()
    }

    /// Adds (or replaces) `name`; the name is folded as [`resolve`] folds.
    pub fn insert(&mut self, name: &str, bytes: impl Into<Vec<u8>>) -> &mut Self {
        self.files.insert(fold(name), bytes.into());
        self
    }

    /// The names held, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.keys().map(String::as_str)
    }
}

impl AssetSource for MemoryAssets {
    fn read(&self, name: &str) -> Result<Vec<u8>, String> {
        self.files.get(name).cloned().ok_or_else(|| {
            let known: Vec<&str> = self.names().collect();
            if known.is_empty() {
                "no such file (the asset source holds none)".to_string()
            } else {
                format!("no such file (the asset source holds {})", known.join(", "))
            }
        })
    }
}

/// An asset source that notes what was read through it: each name once,
/// in order, with a fingerprint of its bytes (`None`: unreadable). What a
/// reloader watches, even when the compile failed.
pub struct Recorder<'a> {
    inner: &'a dyn AssetSource,
    read: std::cell::RefCell<Vec<(String, Option<u64>)>>,
}

impl<'a> Recorder<'a> {
    /// Reads through `inner`.
    pub fn new(inner: &'a dyn AssetSource) -> Recorder<'a> {
        Recorder {
            inner,
            read: Default::default(),
        }
    }

    /// The names read so far and their fingerprints.
    pub fn into_read(self) -> Vec<(String, Option<u64>)> {
        self.read.into_inner()
    }
}

impl AssetSource for Recorder<'_> {
    fn read(&self, name: &str) -> Result<Vec<u8>, String> {
        let r = self.inner.read(name);
        let mut read = self.read.borrow_mut();
        if !read.iter().any(|(n, _)| n == name) {
            read.push((name.to_string(), r.as_deref().ok().map(fingerprint)));
        }
        r
    }
}

/// A 64-bit FNV-1a hash: whether a file's bytes changed between reads.
pub fn fingerprint(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Bytes the compiler read, shared by the IR and whoever uses them (the
/// renderer decodes a sprite texture from them). Prints as its length.
#[derive(Clone, PartialEq, Eq)]
pub struct AssetBytes(pub Arc<[u8]>);

impl std::fmt::Debug for AssetBytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "AssetBytes({} bytes)", self.0.len())
    }
}

impl std::ops::Deref for AssetBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        &self.0
    }
}

/// The name of the file `written` in an effect file named `effect_file`.
pub fn resolve(effect_file: &str, written: &str) -> String {
    let folder = match effect_file.replace('\\', "/").rsplit_once('/') {
        Some((folder, _)) => folder.to_string(),
        None => String::new(),
    };
    if written.starts_with('/') || folder.is_empty() {
        fold(written)
    } else {
        fold(&format!("{folder}/{written}"))
    }
}

/// `.` and `dir/..` folded away, `/` between parts; `..` past the start is
/// kept (the folder above the working directory).
fn fold(path: &str) -> String {
    let path = path.replace('\\', "/");
    let absolute = path.starts_with('/');
    let mut parts: Vec<&str> = Vec::new();
    for p in path.split('/') {
        match p {
            "" | "." => {}
            ".." if parts.last().is_some_and(|l| *l != "..") => {
                parts.pop();
            }
            ".." if absolute => {}
            other => parts.push(other),
        }
    }
    let joined = parts.join("/");
    match (absolute, joined.is_empty()) {
        (true, _) => format!("/{joined}"),
        (false, true) => ".".to_string(),
        (false, false) => joined,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_folded_against_the_effect_folder() {
        assert_eq!(
            resolve("pipelines/statue.ron", "../meshes/box.obj"),
            "meshes/box.obj"
        );
        assert_eq!(
            resolve("tests/in/a.ron", "../../meshes/./box.obj"),
            "meshes/box.obj"
        );
        assert_eq!(resolve("a.ron", "box.obj"), "box.obj");
        assert_eq!(resolve("a.ron", "../box.obj"), "../box.obj");
        assert_eq!(resolve("x/a.ron", "/abs/m.obj"), "/abs/m.obj");
        assert_eq!(resolve("/r/x/a.ron", "../../../m.obj"), "/m.obj");
        assert_eq!(resolve("x\\a.ron", "m\\box.obj"), "x/m/box.obj");
    }

    #[test]
    fn memory_assets_say_what_they_hold() {
        let mut m = MemoryAssets::new();
        m.insert("./meshes/box.obj", b"v 0 0 0".to_vec());
        assert_eq!(m.read("meshes/box.obj").as_deref(), Ok(&b"v 0 0 0"[..]));
        let e = m.read("meshes/ball.obj").unwrap_err();
        assert!(e.contains("meshes/box.obj"), "{e}");
    }
}
