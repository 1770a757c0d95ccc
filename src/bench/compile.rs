//! The compile table: RON text to validated WGSL per effect, and the
//! share of it spent in naga.

use std::time::{Duration, Instant};

use super::*;

/// One row of the compile table (`"compile"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CompileRow {
    /// The effect's name.
    pub effect: String,
    /// RON text to validated WGSL (parse, lower, generate, naga), median.
    pub total_ms: Spread,
    /// The part of that compile spent in naga's parser and validator.
    pub naga_ms: Spread,
    /// Median over batches of each compile's naga time over its total.
    pub naga_share: f64,
    /// Validated modules (passes) the effect compiles to, every system's.
    pub modules: usize,
}

/// Compile time of each file, `batches` times interleaved. naga's share is
/// timed here, not in the compiler (which keeps no clock, so it runs where
/// there is none, as in a browser): after each compile, its modules' WGSL
/// is parsed and validated again by naga alone, the same work the compile
/// did; the share is that time over the compile's, clamped to 1.
pub fn compile_table(files: &[SourceFile], batches: u32) -> Result<Vec<CompileRow>, String> {
    if batches == 0 {
        return Err("the compile table needs at least one batch".into());
    }
    let mut totals = vec![Vec::new(); files.len()];
    let mut nagas = vec![Vec::new(); files.len()];
    let mut shares = vec![Vec::new(); files.len()];
    let mut names = vec![(String::new(), 0); files.len()];
    for _ in 0..batches {
        for (i, file) in files.iter().enumerate() {
            let t = Instant::now();
            let c = fountain(file, &Overrides::default())?;
            let total = t.elapsed();
            let naga = naga_alone(&c)?.min(total);
            totals[i].push(total);
            nagas[i].push(naga);
            shares[i].push(naga.as_secs_f64() / total.as_secs_f64().max(1e-12));
            let modules = c.systems.iter().map(|s| s.passes.len()).sum();
            names[i] = (c.name.clone(), modules);
        }
    }
    let mut rows = Vec::new();
    for (((t, n), mut s), (effect, modules)) in totals.into_iter().zip(nagas).zip(shares).zip(names)
    {
        let (total_ms, naga_ms) = (Spread::ms(t)?, Spread::ms(n)?);
        s.sort_by(f64::total_cmp);
        rows.push(CompileRow {
            effect,
            naga_share: s[s.len() / 2],
            total_ms,
            naga_ms,
            modules,
        });
    }
    Ok(rows)
}

/// naga's parse and validation of every module of every system of `c`,
/// timed (through the one function every source is validated by).
fn naga_alone(c: &crate::Compiled) -> Result<Duration, String> {
    let t = Instant::now();
    for p in c.systems.iter().flat_map(|s| &s.passes) {
        crate::codegen::validate::parse_and_validate(
            &p.wgsl,
            &p.desc.file,
            naga::valid::Capabilities::default(),
        )
        .map_err(|e| format!("{}: {}", p.desc.name, e.message))?;
    }
    Ok(t.elapsed())
}
