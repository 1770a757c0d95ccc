//! The compile table: RON text to validated WGSL per effect, and the
//! share of it spent in naga.

use std::time::Instant;

use super::*;

/// One row of the compile table (`"compile"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CompileRow {
    pub effect: String,
    /// RON text to validated WGSL (parse, lower, generate, naga), median.
    pub total_ms: Spread,
    /// naga's parse and validation of the generated modules again, median.
    pub naga_ms: Spread,
    /// `naga_ms / total_ms` (medians).
    pub naga_share: f64,
    pub modules: usize,
}

/// Compile time of each file, `batches` times interleaved; naga's share
/// timed by parsing and validating the generated modules again (the same
/// work `codegen::validate` does inside the compile).
pub fn compile_table(files: &[SourceFile], batches: u32) -> Result<Vec<CompileRow>, String> {
    use naga::valid::{Capabilities, ValidationFlags, Validator};
    if batches == 0 {
        return Err("the compile table needs at least one batch".into());
    }
    let mut totals = vec![Vec::new(); files.len()];
    let mut nagas = vec![Vec::new(); files.len()];
    let mut names = vec![(String::new(), 0); files.len()];
    for _ in 0..batches {
        for (i, file) in files.iter().enumerate() {
            let t = Instant::now();
            let c = fountain(file, &Overrides::default())?;
            totals[i].push(t.elapsed());
            let t = Instant::now();
            for p in &c.passes {
                let m = naga::front::wgsl::parse_str(&p.wgsl)
                    .map_err(|e| format!("{}: {e}", p.desc.name))?;
                Validator::new(ValidationFlags::all(), Capabilities::default())
                    .validate(&m)
                    .map_err(|e| format!("{}: {e}", p.desc.name))?;
            }
            nagas[i].push(t.elapsed());
            names[i] = (c.desc.effect.clone(), c.passes.len());
        }
    }
    let mut rows = Vec::new();
    for ((t, n), (effect, modules)) in totals.into_iter().zip(nagas).zip(names) {
        let (total_ms, naga_ms) = (Spread::ms(t)?, Spread::ms(n)?);
        rows.push(CompileRow {
            effect,
            naga_share: naga_ms.median / total_ms.median,
            total_ms,
            naga_ms,
            modules,
        });
    }
    Ok(rows)
}
