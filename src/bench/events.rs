//! `snowdrift bench --tables events`: what GPU events cost. A step of an
//! effect whose 2^16 parents die every step, each giving 8 children on
//! the GPU (`SubEmitter`), beside the same effect whose children come from
//! a CPU emitter at the same rate instead (the births the events cause,
//! made the old way). The trail effect's frame beside its sprites is in
//! the frame table (`comets`, `comets_sprites`).

use std::time::Instant;

use crate::runtime::{Gpu, Simulation};

/// Parents that die each step, and children per parent.
pub const DEATHS: u32 = 1 << 16;
/// Newborns per event.
pub const CHILDREN: u32 = 8;

/// One row: a configuration and its median time per step or frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EventRow {
    /// What was measured.
    pub case: String,
    /// Births per step it makes.
    pub births_per_step: u32,
    /// Median milliseconds per step of the whole effect.
    pub ms: f64,
}

/// The two systems: parents born and killed in one step, children of
/// lifetime 3 steps; `events` picks how the children are born.
fn effect(events: bool) -> String {
    let per_second = DEATHS as f64 * 60.0;
    let children = if events {
        format!(
            r#""burst": SubEmitter(parent: "parents", on: Death, count: {CHILDREN},
                    init: {{ "velocity": "parent.velocity + direction", "lifetime": 0.05 }}),"#
        )
    } else {
        format!(
            r#""burst": Spawn(rate: {}, shape: Sphere(center: (0.0, 1.0, 0.0), radius: 1.0),
                    init: {{ "velocity": "direction", "lifetime": 0.05 }}),"#,
            per_second * CHILDREN as f64
        )
    };
    format!(
        r#"Effect(
    name: "events_bench",
    systems: {{
        "parents": System(
            capacity: {cap},
            allocator: GpuFreeList,
            nodes: {{
                "emit": Spawn(rate: {per_second}, shape: Sphere(center: (0.0, 1.0, 0.0), radius: 1.0),
                    init: {{ "velocity": "direction", "lifetime": 0.01 }}),
                "expire": Kill(Age),
            }},
            update: ["expire"],
        ),
        "children": System(
            capacity: {child_cap},
            allocator: GpuFreeList,
            nodes: {{
                {children}
                "fall": Gravity((0.0, -9.8, 0.0)),
                "expire_child": Kill(Age),
            }},
            update: ["fall", "expire_child"],
        ),
    }},
)"#,
        cap = 2 * DEATHS,
        child_cap = 4 * DEATHS * CHILDREN,
    )
}

fn compile(text: &str) -> Result<crate::Compiled, String> {
    let file = crate::SourceFile::new("events_bench.ron", text);
    crate::compile(&file)
        .map(|c| c.compiled)
        .map_err(|d| crate::diag::render_all(&d, &file))
}

/// Median of the per-batch milliseconds per step.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Milliseconds per step of `compiled` after a warm-up: `batches` batches
/// of `steps` steps, each timed from the first step to the GPU's end.
fn step_ms(gpu: &Gpu, compiled: &crate::Compiled, steps: u32, batches: u32) -> Result<f64, String> {
    let e = |e: crate::runtime::RuntimeError| e.to_string();
    let mut sim = Simulation::new(gpu, compiled).map_err(e)?;
    for _ in 0..10 {
        sim.step(1.0 / 60.0).map_err(e)?;
    }
    sim.finish().map_err(e)?;
    let mut per = Vec::new();
    for _ in 0..batches {
        let start = Instant::now();
        for _ in 0..steps {
            sim.step(1.0 / 60.0).map_err(e)?;
        }
        sim.finish().map_err(e)?;
        per.push(start.elapsed().as_secs_f64() * 1e3 / steps as f64);
    }
    Ok(median(per))
}

/// The table's two rows: children from events, then from a CPU emitter.
pub fn table(gpu: &Gpu) -> Result<Vec<EventRow>, String> {
    let births = DEATHS * CHILDREN;
    let mut rows = Vec::new();
    for (case, events) in [
        ("children from events (GPU)", true),
        ("children from a CPU emitter", false),
    ] {
        let ms = step_ms(gpu, &compile(&effect(events))?, 10, 7)?;
        rows.push(EventRow {
            case: case.into(),
            births_per_step: births,
            ms,
        });
    }
    Ok(rows)
}
