//! Other shading languages through naga's back ends: the same validated
//! module written as SPIR-V, MSL, HLSL or GLSL, to show an effect is
//! portable (`snowdrift build --target`).

use super::validate::Validated;

/// A shading language naga can write a validated module in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Target {
    /// WGSL (`.wgsl`).
    Wgsl,
    /// SPIR-V, little-endian words (`.spv`).
    Spirv,
    /// Metal Shading Language 2.0 (`.metal`).
    Msl,
    /// HLSL, naga's default shader model (`.hlsl`).
    Hlsl,
    /// Desktop GLSL 4.30, a file per stage (`.comp.glsl`, `.vert.glsl`, ...).
    Glsl,
}

impl Target {
    /// File extension of the output (GLSL adds the stage before it).
    pub fn extension(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::Spirv => "spv",
            Target::Msl => "metal",
            Target::Hlsl => "hlsl",
            Target::Glsl => "glsl",
        }
    }
}

/// One output file: a suffix before the extension ("" or a stage) and bytes.
pub type Output = (String, Vec<u8>);

/// Writes a pass's module for a target, all entry points included. WGSL is
/// written back out by naga too, so every target is a translation of the
/// same validated module. GLSL has one entry point per file, so it gives
/// one output per stage (`comp`, `vert`, `frag`).
pub fn translate(v: &Validated, target: Target) -> Result<Vec<Output>, String> {
    let one = |bytes: Vec<u8>| Ok(vec![(String::new(), bytes)]);
    match target {
        Target::Wgsl => one(naga::back::wgsl::write_string(
            &v.module,
            &v.info,
            naga::back::wgsl::WriterFlags::empty(),
        )
        .map_err(|e| e.to_string())?
        .into_bytes()),
        Target::Spirv => {
            let words = naga::back::spv::write_vec(&v.module, &v.info, &Default::default(), None)
                .map_err(|e| e.to_string())?;
            one(words.iter().flat_map(|w| w.to_le_bytes()).collect())
        }
        Target::Msl => {
            let options = naga::back::msl::Options {
                lang_version: (2, 0),
                ..Default::default()
            };
            let (text, _) =
                naga::back::msl::write_string(&v.module, &v.info, &options, &Default::default())
                    .map_err(|e| e.to_string())?;
            one(text.into_bytes())
        }
        Target::Hlsl => {
            let mut out = String::new();
            let options = naga::back::hlsl::Options::default();
            let pipeline = naga::back::hlsl::PipelineOptions::default();
            let mut w = naga::back::hlsl::Writer::new(&mut out, &options, &pipeline);
            w.write(&v.module, &v.info, None)
                .map_err(|e| e.to_string())?;
            one(out.into_bytes())
        }
        Target::Glsl => v
            .module
            .entry_points
            .iter()
            .map(|ep| {
                let mut out = String::new();
                let options = naga::back::glsl::Options {
                    version: naga::back::glsl::Version::Desktop(430),
                    ..Default::default()
                };
                let pipeline = naga::back::glsl::PipelineOptions {
                    shader_stage: ep.stage,
                    entry_point: ep.name.clone(),
                    multiview: None,
                };
                let mut w = naga::back::glsl::Writer::new(
                    &mut out,
                    &v.module,
                    &v.info,
                    &options,
                    &pipeline,
                    naga::proc::BoundsCheckPolicies::default(),
                )
                .map_err(|e| e.to_string())?;
                w.write().map_err(|e| e.to_string())?;
                let stage = match ep.stage {
                    naga::ShaderStage::Vertex => "vert",
                    naga::ShaderStage::Fragment => "frag",
                    _ => "comp",
                };
                Ok((stage.to_string(), out.into_bytes()))
            })
            .collect(),
    }
}
