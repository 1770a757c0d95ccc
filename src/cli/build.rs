//! `snowdrift build FILE (--out DIR | --check DIR [--bless]) [--target ..]...`
//!
//! `--check` is the snapshot test of an author's own effects: what build
//! would write is compared with DIR file by file (a unified diff of each
//! text that differs), and `--bless` makes DIR what build would write.

use std::path::{Path, PathBuf};

use snowdrift::codegen::targets::{self, Target};
use snowdrift::codegen::{file_stem, output_stem};
use snowdrift::io::write_atomic;

/// Where build's files go.
pub enum Dest {
    /// Written into the directory.
    Out(PathBuf),
    /// Compared with the directory; `bless` rewrites it.
    Check { dir: PathBuf, bless: bool },
}

pub fn run(path: &Path, dest: &Dest, targets: &[Target]) -> bool {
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
    match dest {
        Dest::Out(dir) => write_all(dir, &files),
        Dest::Check { dir, bless } => {
            let owned = Owned {
                prefix: format!("{}.", file_stem(&c.compiled.name)),
                targets: &targets,
            };
            check(dir, &files, &owned, *bless)
        }
    }
}

fn write_all(dir: &Path, files: &[(String, Vec<u8>)]) -> bool {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("{}: error: cannot create the directory: {e}", dir.display());
        return false;
    }
    for (name, bytes) in files {
        let p = dir.join(name);
        if let Err(e) = write_atomic(&p, bytes) {
            eprintln!("{}: error: cannot write: {e}", p.display());
            return false;
        }
        println!("wrote {}", p.display());
    }
    true
}

/// Which files of a checked directory are this build's: the effect's
/// name, a dot, and an extension of a target asked for (or the pass
/// description). A directory may hold several effects' snapshots, and a
/// check of the WGSL alone leaves the other languages' files be.
struct Owned<'a> {
    prefix: String,
    targets: &'a [Target],
}

impl Owned<'_> {
    fn owns(&self, name: &str) -> bool {
        name.starts_with(&self.prefix)
            && (name.ends_with(".pipeline.ron")
                || self
                    .targets
                    .iter()
                    .any(|t| name.ends_with(&format!(".{}", t.extension()))))
    }
}

/// What a checked file is against what build would write.
enum Change<'a> {
    Added(&'a [u8]),
    Changed { old: Vec<u8>, new: &'a [u8] },
    Removed(Vec<u8>),
}

fn check(dir: &Path, files: &[(String, Vec<u8>)], owned: &Owned<'_>, bless: bool) -> bool {
    let mut changes: Vec<(String, Change<'_>)> = Vec::new();
    for (name, bytes) in files {
        let p = dir.join(name);
        match std::fs::read(&p) {
            Ok(old) if old == *bytes => {}
            Ok(old) => changes.push((name.clone(), Change::Changed { old, new: bytes })),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                changes.push((name.clone(), Change::Added(bytes)))
            }
            Err(e) => {
                eprintln!("{}: error: cannot read: {e}", p.display());
                return false;
            }
        }
    }
    // Files of this effect that build no longer writes (a pass renamed or
    // gone). A missing directory holds none: every file is then added.
    let mut stale: Vec<String> = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| owned.owns(n) && !files.iter().any(|(f, _)| f == n))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => {
            eprintln!("{}: error: cannot list the directory: {e}", dir.display());
            return false;
        }
    };
    stale.sort();
    for name in stale {
        let p = dir.join(&name);
        match std::fs::read(&p) {
            Ok(old) => changes.push((name, Change::Removed(old))),
            Err(e) => {
                eprintln!("{}: error: cannot read: {e}", p.display());
                return false;
            }
        }
    }
    if bless {
        return bless_all(dir, &changes, files.len());
    }
    for (name, change) in &changes {
        print_diff(dir, name, change);
    }
    if changes.is_empty() {
        println!("{} files match {}", files.len(), dir.display());
        true
    } else {
        eprintln!(
            "{}: error: {} of the effect's files differ from what build writes \
             (rerun with --bless to accept them)",
            dir.display(),
            changes.len()
        );
        false
    }
}

fn bless_all(dir: &Path, changes: &[(String, Change<'_>)], total: usize) -> bool {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("{}: error: cannot create the directory: {e}", dir.display());
        return false;
    }
    for (name, change) in changes {
        let p = dir.join(name);
        let (done, verb) = match change {
            Change::Added(new) | Change::Changed { new, .. } => (write_atomic(&p, new), "wrote"),
            Change::Removed(_) => (std::fs::remove_file(&p), "removed"),
        };
        if let Err(e) = done {
            eprintln!("{}: error: cannot bless: {e}", p.display());
            return false;
        }
        println!("{verb} {}", p.display());
    }
    println!(
        "{} files blessed in {} ({} changed)",
        total,
        dir.display(),
        changes.len()
    );
    true
}

/// A unified diff (`--- DIR/NAME` the snapshot, `+++ NAME` what build
/// writes), or one line for a file that is not UTF-8 text (SPIR-V).
fn print_diff(dir: &Path, name: &str, change: &Change<'_>) {
    let (old, new): (&[u8], &[u8]) = match change {
        Change::Added(new) => (&[], new),
        Change::Changed { old, new } => (old, new),
        Change::Removed(old) => (old, &[]),
    };
    let old_name = match change {
        Change::Added(_) => "/dev/null".to_string(),
        _ => dir.join(name).display().to_string(),
    };
    let new_name = match change {
        Change::Removed(_) => "/dev/null".to_string(),
        _ => format!("build/{name}"),
    };
    match (std::str::from_utf8(old), std::str::from_utf8(new)) {
        (Ok(old), Ok(new)) => {
            let diff = similar::TextDiff::from_lines(old, new);
            print!(
                "{}",
                diff.unified_diff()
                    .context_radius(3)
                    .header(&old_name, &new_name)
                    .missing_newline_hint(true)
            );
        }
        _ => println!("Binary files {old_name} and {new_name} differ"),
    }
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
