//! Effect files as Bevy assets: [`EffectLoader`] compiles a `.ron` effect
//! into an [`EffectAsset`], reading the files it names (meshes, the sprite
//! texture) through the same asset server, so that saving any of them
//! reloads the effect (with Bevy's `file_watcher`).

use std::sync::Arc;

use bevy::asset::io::Reader;
use bevy::asset::{Asset, AssetLoader, LoadContext};
use bevy::reflect::TypePath;
use snowdrift::assets::{MemoryAssets, Recorder};
use snowdrift::{Compiled, Overrides, SourceFile};

/// A compiled effect: what [`crate::ParticleEffect`] entities play.
#[derive(Asset, TypePath, Clone, Debug)]
pub struct EffectAsset {
    /// The effect, compiled so that the entity's transform can place it:
    /// every collider movable ([`Overrides::movable_colliders`]).
    pub compiled: Arc<Compiled>,
    /// Warnings the compiler gave, as `file:line:col: warning: ...` text.
    pub warnings: String,
}

/// Compiles `.ron` effect files ([`EffectAsset`]).
#[derive(Default, TypePath)]
pub struct EffectLoader;

/// Why an effect file did not load: the compiler's diagnostics, each
/// `file:line:col: error: ...` with the offending text.
#[derive(Debug)]
pub struct EffectLoadError(pub String);

impl std::fmt::Display for EffectLoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for EffectLoadError {}

/// The most times the files an effect names are gathered and the effect
/// compiled again (each round reads the files the last one asked for).
const MAX_ROUNDS: usize = 8;

impl AssetLoader for EffectLoader {
    type Asset = EffectAsset;
    type Settings = ();
    type Error = EffectLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        ctx: &mut LoadContext<'_>,
    ) -> Result<EffectAsset, EffectLoadError> {
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| EffectLoadError(format!("{}: cannot read: {e}", ctx.path())))?;
        let name = ctx.path().path().to_string_lossy().replace('\\', "/");
        let text = String::from_utf8(bytes)
            .map_err(|_| EffectLoadError(format!("{name}: error: the file is not UTF-8 text")))?;
        let file = SourceFile::new(name.clone(), text);
        let overrides = Overrides {
            movable_colliders: true,
            ..Default::default()
        };
        // The compiler asks for the files by name; they are read through
        // the asset server (which watches them) and the effect compiled
        // again, until it asks for nothing new.
        let mut assets = MemoryAssets::new();
        let mut unreadable: Vec<String> = Vec::new();
        for _ in 0..MAX_ROUNDS {
            let (result, missing) = compile(&file, &overrides, &assets, &unreadable);
            if missing.is_empty() {
                return result;
            }
            for n in missing {
                match ctx.read_asset_bytes(n.clone()).await {
                    Ok(b) => {
                        assets.insert(&n, b);
                    }
                    // Compiled again without it: the compiler says where
                    // the effect names it and why it cannot be read.
                    Err(_) => unreadable.push(n),
                }
            }
        }
        Err(EffectLoadError(format!(
            "{name}: error: the files it names kept changing while it loaded"
        )))
    }

    fn extensions(&self) -> &[&str] {
        &["ron"]
    }
}

/// One compile from `assets`: the effect or its diagnostics, and the files
/// it asked for that `assets` lacks (none of `unreadable`, already tried).
fn compile(
    file: &SourceFile,
    overrides: &Overrides,
    assets: &MemoryAssets,
    unreadable: &[String],
) -> (Result<EffectAsset, EffectLoadError>, Vec<String>) {
    let recorder = Recorder::new(assets);
    let result = snowdrift::compile_with_assets(file, overrides, &recorder);
    let missing = recorder
        .into_read()
        .into_iter()
        .filter(|(n, read)| read.is_none() && !unreadable.contains(n))
        .map(|(n, _)| n)
        .collect();
    let result = match result {
        Ok(c) => Ok(EffectAsset {
            compiled: Arc::new(c.compiled),
            warnings: snowdrift::diag::render_all(&c.warnings, file),
        }),
        Err(d) => Err(EffectLoadError(snowdrift::diag::render_all(&d, file))),
    };
    (result, missing)
}
