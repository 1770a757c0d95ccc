//! `snowdrift build FILE --out DIR [--target ..]...`

use std::path::Path;

use snowdrift::codegen::output_stem;
use snowdrift::codegen::targets::{self, Target};
use snowdrift::io::write_atomic;

pub fn run(path: &Path, out: &Path, targets: &[Target]) -> bool {
    let Some((_, c)) = super::compile_file(path) else {
        return false;
    };
    let mut targets = targets.to_vec();
    if targets.is_empty() {
        targets.push(Target::Wgsl);
    }
    targets.sort();
    targets.dedup();
    // Translate everything first, so a failing target writes nothing.
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    for system in &c.compiled.systems {
        if !system_files(path, &c.compiled, system, &targets, &mut files) {
            return false;
        }
    }
    if let Err(e) = std::fs::create_dir_all(out) {
        eprintln!("{}: error: cannot create the directory: {e}", out.display());
        return false;
    }
    for (name, bytes) in &files {
        let p = out.join(name);
        if let Err(e) = write_atomic(&p, bytes) {
            eprintln!("{}: error: cannot write: {e}", p.display());
            return false;
        }
        println!("wrote {}", p.display());
    }
    true
}

/// One system's files: each pass in each target, and its description
/// (`EFFECT.PASS.EXT`; `EFFECT.SYSTEM.PASS.EXT` in an effect with
/// `systems`).
fn system_files(
    path: &Path,
    effect: &snowdrift::Compiled,
    compiled: &snowdrift::codegen::CompiledSystem,
    targets: &[Target],
    files: &mut Vec<(String, Vec<u8>)>,
) -> bool {
    let stem = output_stem(effect, compiled);
    for pass in &compiled.passes {
        for t in targets {
            let outputs = match t {
                // The WGSL naga validated, byte for byte.
                Target::Wgsl => vec![(String::new(), pass.wgsl.clone().into_bytes())],
                _ => match targets::translate(&pass.validated, *t) {
                    Ok(o) => o,
                    Err(e) => {
                        eprintln!(
                            "{}: error: cannot write pass `{}` as {t:?}: {e}",
                            path.display(),
                            pass.desc.name
                        );
                        return false;
                    }
                },
            };
            for (stage, bytes) in outputs {
                let stage = if stage.is_empty() {
                    String::new()
                } else {
                    format!("{stage}.")
                };
                files.push((
                    format!("{stem}.{}.{stage}{}", pass.desc.name, t.extension()),
                    bytes,
                ));
            }
        }
    }
    let pretty = ron::ser::PrettyConfig::new().struct_names(true);
    let desc = match ron::ser::to_string_pretty(&compiled.desc, pretty) {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "{}: error: cannot write the pass description: {e}",
                path.display()
            );
            return false;
        }
    };
    files.push((format!("{stem}.pipeline.ron"), (desc + "\n").into_bytes()));
    true
}
