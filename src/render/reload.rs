//! What the live window does when the effect file or a file it names (a
//! mesh, the sprite texture) changes, kept pure so it can be tested without
//! a window or a device: the file's text (or why it could not be read) and
//! an asset source in, and either a new effect to restart with, or the
//! diagnostics to print while the last good effect keeps running. It opens
//! no file itself: the caller reads the effect file, and the asset source
//! the files it names.

use std::path::{Path, PathBuf};

use crate::assets::{AssetSource, FileSystem, Recorder, fingerprint};
use crate::codegen::Compiled;
use crate::diag::{SourceFile, render_all};

/// The outcome of one look at the file.
#[derive(Debug)]
pub enum Reload {
    /// The text compiled: restart with this effect. `warnings` is the
    /// rendered warnings (empty when there are none).
    Compiled {
        /// The effect, with the seed replaced if the reloader was given one.
        compiled: Box<Compiled>,
        /// The warnings, rendered against the file.
        warnings: String,
    },
    /// The text has errors (or the file could not be read): `diagnostics`
    /// is what to print; the last good effect, if any, stays current.
    Failed {
        /// The errors (and warnings), rendered against the file.
        diagnostics: String,
    },
    /// The same text and the same bytes of every file it named as last
    /// time: nothing to do (editors often write a file more than once per
    /// save).
    Unchanged,
}

/// Decides what a change of the effect file means.
#[derive(Debug)]
pub struct Reloader {
    path: PathBuf,
    seed: Option<u32>,
    last_text: Option<String>,
    /// The files the last compile read, with their fingerprints.
    last_assets: Vec<(String, Option<u64>)>,
    assets: Box<dyn AssetSource>,
    current: Option<Compiled>,
}

impl Reloader {
    /// For the file at `path` (the name diagnostics show), with the seed
    /// replaced when `seed` is given.
    /// The named files are read from the file system.
    pub fn new(path: impl Into<PathBuf>, seed: Option<u32>) -> Reloader {
        Reloader::with_assets(path, seed, Box::new(FileSystem))
    }

    /// [`Self::new`] reading the named files from `assets`.
    pub fn with_assets(
        path: impl Into<PathBuf>,
        seed: Option<u32>,
        assets: Box<dyn AssetSource>,
    ) -> Reloader {
        Reloader {
            path: path.into(),
            seed,
            last_text: None,
            last_assets: Vec::new(),
            assets,
            current: None,
        }
    }

    /// The effect file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The files the last compile read (the effect's meshes and texture,
    /// as asset names): what to watch besides the effect file. Known even
    /// when that compile failed.
    pub fn asset_names(&self) -> impl Iterator<Item = &str> {
        self.last_assets.iter().map(|(n, _)| n.as_str())
    }

    /// Whether a file the last compile read has other bytes now.
    fn assets_changed(&self) -> bool {
        self.last_assets.iter().any(|(name, print)| {
            let now = self.assets.read(name).ok().map(|b| fingerprint(&b));
            now != *print
        })
    }

    /// The last effect that compiled, if one ever did.
    pub fn current(&self) -> Option<&Compiled> {
        self.current.as_ref()
    }

    /// Makes `compiled` the current effect again: the caller could not
    /// start the one that just compiled and keeps running this one.
    /// The same text saved again is then tried again.
    pub fn restore(&mut self, compiled: Option<Compiled>) {
        self.current = compiled;
        self.last_text = None;
    }

    /// Looks at what reading the file gave ([`Self::load`] for its text); a
    /// file that could not be read is a failure that keeps the last good
    /// effect.
    pub fn load_read(&mut self, read: std::io::Result<String>) -> Reload {
        match read {
            Ok(text) => self.load(&text),
            Err(e) => {
                // Not the text any more: a later read of the same text
                // than before the failure must reload.
                self.last_text = None;
                Reload::Failed {
                    diagnostics: format!(
                        "{}: error: cannot read the file: {e}\n",
                        self.path.display()
                    ),
                }
            }
        }
    }

    /// Compiles `text` unless it is the text last seen and no file it
    /// named has changed.
    pub fn load(&mut self, text: &str) -> Reload {
        if self.last_text.as_deref() == Some(text) && !self.assets_changed() {
            return Reload::Unchanged;
        }
        self.last_text = Some(text.to_string());
        let file = SourceFile::new(self.path.display().to_string(), text);
        let recorder = Recorder::new(self.assets.as_ref());
        let result = crate::compile_with_assets(&file, &Default::default(), &recorder);
        self.last_assets = recorder.into_read();
        match result {
            Ok(c) => {
                let compiled = match self.seed {
                    Some(s) => c.compiled.with_seed(s),
                    None => c.compiled,
                };
                self.current = Some(compiled.clone());
                Reload::Compiled {
                    compiled: Box::new(compiled),
                    warnings: render_all(&c.warnings, &file),
                }
            }
            Err(diags) => Reload::Failed {
                diagnostics: render_all(&diags, &file),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fountain() -> String {
        std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/pipelines/fountain.ron"
        ))
        .expect("fountain.ron")
    }

    #[test]
    fn good_then_broken_then_fixed() {
        let good = fountain();
        let mut r = Reloader::new("pipelines/fountain.ron", None);
        assert!(r.current().is_none());
        let Reload::Compiled { compiled, .. } = r.load(&good) else {
            panic!("the shipped fountain compiles");
        };
        assert_eq!(compiled.name, "fountain");
        assert_eq!(r.load(&good).kind(), "unchanged");

        // A typo in a node name: the diagnostics say where, the last good
        // effect stays current.
        let broken = good.replace("\"gravity\", \"air\"", "\"gravty\", \"air\"");
        assert_ne!(broken, good);
        let Reload::Failed { diagnostics } = r.load(&broken) else {
            panic!("a misspelt node must fail");
        };
        assert!(
            diagnostics.contains("pipelines/fountain.ron:") && diagnostics.contains("error:"),
            "{diagnostics}"
        );
        assert!(diagnostics.contains("gravty"), "{diagnostics}");
        let kept = r.current().expect("the last good effect is kept");
        assert_eq!(kept.name, "fountain");
        assert_eq!(kept.capacity(), 65536);

        // Fixed, with a change: the new effect replaces the old one.
        let fixed = good.replace("capacity: 65536", "capacity: 4096");
        let Reload::Compiled { compiled, warnings } = r.load(&fixed) else {
            panic!("the fixed file compiles");
        };
        assert!(warnings.is_empty(), "{warnings}");
        assert_eq!(compiled.capacity(), 4096);
        assert_eq!(r.current().map(|c| c.capacity()), Some(4096));
    }

    #[test]
    fn an_effect_that_compiles_but_cannot_start_is_not_current() {
        let good = fountain();
        let mut r = Reloader::new("pipelines/fountain.ron", None);
        assert_eq!(r.load(&good).kind(), "compiled");
        let running = r.current().cloned();
        // Compiles, then (say) the device refuses it: the window puts the
        // running effect back.
        let bigger = good.replace("capacity: 65536", "capacity: 67108864");
        assert_eq!(r.load(&bigger).kind(), "compiled");
        assert_eq!(r.current().map(|c| c.capacity()), Some(67108864));
        r.restore(running);
        assert_eq!(r.current().map(|c| c.capacity()), Some(65536));
        // Saving the same text again tries it again.
        assert_eq!(r.load(&bigger).kind(), "compiled");
    }

    #[test]
    fn a_file_that_cannot_be_read_keeps_the_last_good_effect() {
        let dir = std::env::temp_dir().join(format!("snowdrift-reload-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("effect.ron");
        std::fs::write(&path, fountain()).expect("write");
        let mut r = Reloader::new(&path, Some(7));
        assert_eq!(
            r.load_read(std::fs::read_to_string(&path)).kind(),
            "compiled"
        );
        std::fs::remove_file(&path).expect("remove");
        let Reload::Failed { diagnostics } = r.load_read(std::fs::read_to_string(&path)) else {
            panic!("a missing file fails");
        };
        assert!(diagnostics.contains("cannot read"), "{diagnostics}");
        assert!(r.current().is_some());
        // Written back with the same text: loaded again, not `Unchanged`.
        std::fs::write(&path, fountain()).expect("write");
        assert_eq!(
            r.load_read(std::fs::read_to_string(&path)).kind(),
            "compiled"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Every way a save can go wrong after a good effect ran: each is a
    /// failure with a diagnostic, and the good effect stays current.
    #[test]
    fn every_kind_of_bad_save_keeps_the_last_good_effect() {
        let dir = std::env::temp_dir().join(format!("snowdrift-reload-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("effect.ron");
        let good = fountain();
        std::fs::write(&path, &good).expect("write");
        let mut r = Reloader::new(&path, None);
        assert_eq!(
            r.load_read(std::fs::read_to_string(&path)).kind(),
            "compiled"
        );
        let mesh = good
            .replace(
                "\"gravity\": Gravity(",
                "\"rock\": Collide(shape: Mesh(file: \"missing.obj\")),\n        \"gravity\": Gravity(",
            )
            .replace("\"ground\", \"expire\"]", "\"ground\", \"rock\", \"expire\"]");
        assert_ne!(mesh, good);
        let truncated = &good[..good.len() / 2];
        let bad: [(&str, &[u8], &str); 5] = [
            ("empty", b"", "error:"),
            ("truncated", truncated.as_bytes(), "error:"),
            (
                "a PNG saved over it",
                include_bytes!("../../pipelines/textures/flake.png"),
                "cannot read the file",
            ),
            ("a missing mesh", mesh.as_bytes(), "cannot read mesh"),
            ("not an effect", b"(1, 2, 3)", "error:"),
        ];
        for (what, bytes, says) in bad {
            std::fs::write(&path, bytes).expect("write");
            let Reload::Failed { diagnostics } = r.load_read(std::fs::read_to_string(&path)) else {
                panic!("{what}: must fail");
            };
            assert!(diagnostics.contains(says), "{what}: {diagnostics}");
            assert!(diagnostics.contains("effect.ron"), "{what}: {diagnostics}");
            let kept = r.current().expect("the last good effect is kept");
            assert_eq!(kept.name, "fountain", "{what}");
            assert_eq!(kept.capacity(), 65536, "{what}");
        }
        // The good text again: a reload, not `Unchanged` (the text changed).
        std::fs::write(&path, &good).expect("write");
        assert_eq!(
            r.load_read(std::fs::read_to_string(&path)).kind(),
            "compiled"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    impl Reload {
        fn kind(&self) -> &'static str {
            match self {
                Reload::Compiled { .. } => "compiled",
                Reload::Failed { .. } => "failed",
                Reload::Unchanged => "unchanged",
            }
        }
    }

    /// A source the test changes while the reloader holds it.
    struct Shared(std::rc::Rc<std::cell::RefCell<crate::assets::MemoryAssets>>);

    impl AssetSource for Shared {
        fn read(&self, name: &str) -> Result<Vec<u8>, String> {
            self.0.borrow().read(name)
        }
    }

    #[test]
    fn a_saved_mesh_reloads_the_same_text() {
        let root = env!("CARGO_MANIFEST_DIR");
        let text = std::fs::read_to_string(format!("{root}/pipelines/statue_fountain.ron"))
            .expect("statue_fountain.ron");
        let mesh = std::fs::read(format!("{root}/meshes/statue.obj")).expect("statue.obj");
        let files = std::rc::Rc::new(std::cell::RefCell::new(crate::assets::MemoryAssets::new()));
        files.borrow_mut().insert("meshes/statue.obj", mesh.clone());
        let mut r = Reloader::with_assets(
            "pipelines/statue_fountain.ron",
            None,
            Box::new(Shared(files.clone())),
        );
        assert_eq!(r.load(&text).kind(), "compiled");
        assert_eq!(r.asset_names().collect::<Vec<_>>(), ["meshes/statue.obj"]);
        assert_eq!(r.load(&text).kind(), "unchanged");
        // The mesh saved broken: the same text fails, the last good stays.
        files
            .borrow_mut()
            .insert("meshes/statue.obj", b"f 1 2 3\n".to_vec());
        let Reload::Failed { diagnostics } = r.load(&text) else {
            panic!("a broken mesh must fail the reload");
        };
        assert!(diagnostics.contains("meshes/statue.obj"), "{diagnostics}");
        assert!(r.current().is_some());
        // Saved again, fixed: it compiles again.
        files.borrow_mut().insert("meshes/statue.obj", mesh);
        assert_eq!(r.load(&text).kind(), "compiled");
    }
}
