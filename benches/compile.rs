//! Compile time of each shipped pipeline: RON text to validated WGSL for
//! every pass (`snowdrift::compile`: parse, lower, generate, naga-validate).
//!
//! ```text
//! cargo bench --bench compile -- --warm-up-time 1 --measurement-time 3
//! ```

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use snowdrift::SourceFile;

fn pipelines() -> Vec<(String, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("pipelines");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("pipelines/ is readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&p).expect("pipeline is readable");
            (stem, text)
        })
        .collect()
}

fn compile(c: &mut Criterion) {
    let mut group = c.benchmark_group("compile");
    for (stem, text) in pipelines() {
        let name = format!("pipelines/{stem}.ron");
        // A benchmark of a failing compile would time the wrong thing.
        if let Err(d) = snowdrift::compile(&SourceFile::new(name.as_str(), text.as_str())) {
            let file = SourceFile::new(name.as_str(), text.as_str());
            panic!("{}", snowdrift::diag::render_all(&d, &file));
        }
        group.bench_function(&stem, |b| {
            b.iter(|| {
                let file = SourceFile::new(name.as_str(), black_box(text.as_str()));
                snowdrift::compile(&file).expect("compiles")
            })
        });
    }
    group.finish();
}

criterion_group!(benches, compile);
criterion_main!(benches);
