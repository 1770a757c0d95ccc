//! The JSON and Markdown reports of `snowdrift bench`.

use std::fmt::Write as _;

use super::{BenchArgs, FILL_SECONDS, MAX_WARMUP, Report};
use snowdrift::bench::Spread;

pub(super) fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// A finite number, or `null`.
pub(super) fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        "null".into()
    }
}

pub(super) fn json(r: &Report) -> String {
    let mut o = String::from("{\n");
    let _ = writeln!(o, "  \"adapter\": {},", json_str(&r.adapter));
    let rows = |items: Vec<String>| {
        if items.is_empty() {
            "[]".to_string()
        } else {
            format!("[\n    {}\n  ]", items.join(",\n    "))
        }
    };
    let t: Vec<String> = r
        .throughput
        .iter()
        .map(|t| {
            format!(
                "{{\"particles\": {}, \"bytes_per_update\": {}, \"generated\": {}, \
                 \"handwritten\": {}, \"copy\": {}, \"generated_per_s\": {}, \
                 \"handwritten_per_s\": {}, \"copy_per_s\": {}, \"max_difference\": {}, \
                 \"ratio\": {}, \"ratio_spread\": [{}, {}]}}",
                t.particles,
                t.bytes_per_update,
                json_num(t.generated),
                json_num(t.handwritten),
                json_num(t.copy),
                json_num(t.generated),
                json_num(t.handwritten),
                json_num(t.copy),
                json_num(t.max_difference as f64),
                json_num(t.ratio.median),
                json_num(t.ratio.min),
                json_num(t.ratio.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"throughput\": {},", rows(t));
    let a: Vec<String> = r
        .allocators
        .iter()
        .map(|c| {
            format!(
                "{{\"allocator\": {}, \"births_per_second\": {}, \"capacity\": {}, \"live\": {}, \
                 \"ms_per_frame\": {}}}",
                json_str(c.allocator),
                json_num(c.births_per_second as f64),
                c.capacity,
                c.live,
                json_num(c.ms_per_frame)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"allocators\": {},", rows(a));
    let f: Vec<String> = r
        .frames
        .iter()
        .map(|f| {
            format!(
                "{{\"effect\": {}, \"particles\": {}, \"live\": {}, \"width\": {}, \"height\": {}, \
                 \"blend\": {}, \"path\": {}, \"simulate_ms\": {}, \"sort_ms\": {}, \"draw_ms\": {}, \
                 \"total_ms\": {}, \"copy_ms\": {}, \"warmup_steps\": {}}}",
                json_str(&f.effect),
                f.particles,
                f.live,
                f.width,
                f.height,
                json_str(&f.blend),
                json_str(&f.path),
                json_num(f.simulate_ms),
                json_num(f.sort_ms),
                json_num(f.draw_ms),
                json_num(f.total_ms),
                json_num(f.copy_ms),
                f.warmup_steps
            )
        })
        .collect();
    let _ = writeln!(o, "  \"frames\": {},", rows(f));
    let s: Vec<String> = r
        .sort
        .iter()
        .map(|s| {
            format!(
                "{{\"particles\": {}, \"mode\": {}, \"passes\": {}, \"passes_per_frame\": {}, \
                 \"frames_per_cycle\": {}, \"dispatches\": {}, \"fused\": {}, \"live\": {}, \
                 \"sort_ms\": {}, \"simulate_ms\": {}, \"spread\": {{\"sort_ms\": [{}, {}], \
                 \"simulate_ms\": [{}, {}]}}}}",
                s.particles,
                json_str(&s.mode),
                s.passes,
                json_num(s.passes_per_frame),
                s.frames_per_cycle,
                json_num(s.dispatches),
                s.fused,
                s.live,
                json_num(s.sort_ms.median),
                json_num(s.simulate_ms.median),
                json_num(s.sort_ms.min),
                json_num(s.sort_ms.max),
                json_num(s.simulate_ms.min),
                json_num(s.simulate_ms.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"sort\": {},", rows(s));
    let c: Vec<String> = r
        .cpu
        .iter()
        .map(|c| {
            format!(
                "{{\"particles\": {}, \"cpu_updates_per_s\": {}, \"gpu_updates_per_s\": {}, \
                 \"threads\": {}, \"max_difference\": {}, \"spread\": {{\"cpu_updates_per_s\": \
                 [{}, {}], \"gpu_updates_per_s\": [{}, {}]}}}}",
                c.particles,
                json_num(c.cpu_updates_per_s.median),
                json_num(c.gpu_updates_per_s.median),
                c.threads,
                json_num(c.max_difference as f64),
                json_num(c.cpu_updates_per_s.min),
                json_num(c.cpu_updates_per_s.max),
                json_num(c.gpu_updates_per_s.min),
                json_num(c.gpu_updates_per_s.max)
            )
        })
        .collect();
    let _ = writeln!(o, "  \"cpu_baseline\": {},", rows(c));
    let k: Vec<String> = r
        .compile
        .iter()
        .map(|k| {
            format!(
                "{{\"effect\": {}, \"modules\": {}, \"total_ms\": {}, \"naga_ms\": {}, \
                 \"naga_share\": {}, \"spread\": {{\"total_ms\": [{}, {}], \"naga_ms\": [{}, {}]}}}}",
                json_str(&k.effect),
                k.modules,
                json_num(k.total_ms.median),
                json_num(k.naga_ms.median),
                json_num(k.naga_share),
                json_num(k.total_ms.min),
                json_num(k.total_ms.max),
                json_num(k.naga_ms.min),
                json_num(k.naga_ms.max)
            )
        })
        .collect();
    super::tables::json_sections(&mut o, &r.passes, &r.paper, &r.scaling, r.largest);
    let _ = writeln!(o, "  \"compile\": {}", rows(k));
    o.push_str("}\n");
    o
}

pub(super) fn markdown(r: &Report, args: &BenchArgs) -> String {
    let mut o = String::from("# Benchmarks\n\n");
    let _ = writeln!(
        o,
        "Written by `snowdrift bench` (do not edit by hand; rerun it).\n\n\
         - adapter: {}\n- date: {}\n- command: `snowdrift {}`\n",
        r.adapter,
        today(),
        std::env::args().skip(1).collect::<Vec<_>>().join(" ")
    );
    if let Some(note) = &args.note {
        let _ = writeln!(o, "Note: {note}\n");
    }
    super::tables::markdown_sections(
        &mut o, &r.passes, &r.paper, &r.scaling, r.largest, &args.plot,
    );
    if !r.frames.is_empty() {
        let _ = writeln!(
            o,
            "## Whole frames\n\n{} frames per row, median; simulate = one step to completion, \
             draw = colliders and sprites to completion (no readback), total = step and draw \
             back to back; copy = a plain copy of the particle state buffer on the same adapter. \
             Capacity filled first (births at capacity / {FILL_SECONDS} s until 98% live and \
             births run again after the first deaths, at most {MAX_WARMUP} steps). `sort` = the sort alone in the effect's mode, as in the sort table (0: not sorted; a sorted effect's simulate includes its sort). Draw paths: \
             `quads` (instanced quads through the rasteriser) and `splat` (compute splat of \
             sprites up to {} px radius, quads for larger; additive only).\n",
            args.frames,
            snowdrift::codegen::wgsl::SPLAT_MAX_RADIUS_PX
        );
        o.push_str(
            "| effect | particles | live | size | blend | path | simulate ms | sort ms | draw ms | total ms | copy ms |\n\
             |---|---:|---:|---|---|---|---:|---:|---:|---:|---:|\n",
        );
        for f in &r.frames {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {}x{} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                f.effect,
                f.particles,
                f.live,
                f.width,
                f.height,
                f.blend,
                f.path,
                f.simulate_ms,
                f.sort_ms,
                f.draw_ms,
                f.total_ms,
                f.copy_ms
            );
        }
        o.push('\n');
    }
    if !r.throughput.is_empty() {
        o.push_str(
            "## Update throughput\n\nMedians of interleaved batches; gen/hand per batch = the \
             generated kernel's rate over the hand-written one's in the same batch, median \
             (min-max).\n\n| particles | generated M/s | hand-written M/s | copy M/s | gen/hand \
             | gen/hand per batch | gen/copy |\n|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for t in &r.throughput {
            let _ = writeln!(
                o,
                "| {} | {:.1} | {:.1} | {:.1} | {:.2} | {} | {:.2} |",
                t.particles,
                t.generated / 1e6,
                t.handwritten / 1e6,
                t.copy / 1e6,
                t.generated / t.handwritten,
                t.ratio.show(3),
                t.generated / t.copy
            );
        }
        o.push('\n');
    }
    if !r.cpu.is_empty() {
        o.push_str(
            "## CPU baseline (the fountain's update, glam + rayon)\n\nM updates/s, median (min-max) \
             of interleaved batches.\n\n| particles | CPU | GPU | GPU/CPU | threads |\n|---:|---:|---:|---:|---:|\n",
        );
        for c in &r.cpu {
            let m = |s: &Spread| Spread {
                median: s.median / 1e6,
                min: s.min / 1e6,
                max: s.max / 1e6,
            };
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.2} | {} |",
                c.particles,
                m(&c.cpu_updates_per_s).show(1),
                m(&c.gpu_updates_per_s).show(1),
                c.gpu_updates_per_s.median / c.cpu_updates_per_s.median,
                c.threads
            );
        }
        o.push('\n');
    }
    if !r.sort.is_empty() {
        o.push_str(
            "## Sort per frame beside the step\n\nThe sort alone on random keys (a batch: one cycle \
             of the network, mean per frame) and one step of the same effect with its sort removed, \
             filled at that capacity; median (min-max) of interleaved batches. See \
             [sorting.md](sorting.md).\n\n| particles | mode | passes | per frame | cycle (frames) | \
             dispatches | sort ms | simulate ms |\n|---:|---|---:|---:|---:|---:|---:|---:|\n",
        );
        for s in &r.sort {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {:.1} | {} | {:.1} | {} | {} |",
                s.particles,
                s.mode,
                s.passes,
                s.passes_per_frame,
                s.frames_per_cycle,
                s.dispatches,
                s.sort_ms.show(2),
                s.simulate_ms.show(2)
            );
        }
        o.push('\n');
    }
    if !r.compile.is_empty() {
        o.push_str(
            "## Compile time (RON text to validated WGSL)\n\nnaga = the part of the compile \
             spent in naga's parse + validation; median (min-max).\n\n| effect | modules | total ms | \
             naga ms | naga share |\n|---|---:|---:|---:|---:|\n",
        );
        for k in &r.compile {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {:.0}% |",
                k.effect,
                k.modules,
                k.total_ms.show(2),
                k.naga_ms.show(2),
                k.naga_share * 100.0
            );
        }
        o.push('\n');
    }
    if !r.allocators.is_empty() {
        o.push_str("## Allocators (whole simulation frames)\n\n| allocator | births/s | capacity | live | ms per frame |\n|---|---:|---:|---:|---:|\n");
        for c in &r.allocators {
            let _ = writeln!(
                o,
                "| {} | {:.0} | {} | {} | {:.3} |",
                c.allocator, c.births_per_second, c.capacity, c.live, c.ms_per_frame
            );
        }
        o.push('\n');
    }
    o
}

/// Today's date (UTC), from the system clock.
fn today() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    // Civil from days (Howard Hinnant's algorithm).
    let z = secs.div_euclid(86400) + 719468;
    let era = z.div_euclid(146097);
    let doe = z - era * 146097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + if m <= 2 { 1 } else { 0 };
    format!("{y:04}-{m:02}-{d:02}")
}
