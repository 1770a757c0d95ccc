//! The JSON and Markdown reports of `snowdrift bench`.

use std::fmt::Write as _;

use serde::Serialize;

use super::{BenchArgs, FILL_SECONDS, MAX_WARMUP, Report};
use snowdrift::bench::Spread;

/// `[min, max]` of a spread (its median is the row's own field).
pub(super) fn range(s: &Spread) -> [f64; 2] {
    [s.min, s.max]
}

// The rows of `--json`, field for field in the order written (serde keeps
// a struct's declaration order; non-finite numbers are written `null`).

#[derive(Serialize)]
struct ThroughputJson {
    particles: u32,
    bytes_per_update: u32,
    generated: f64,
    handwritten: f64,
    copy: f64,
    generated_per_s: f64,
    handwritten_per_s: f64,
    copy_per_s: f64,
    max_difference: f64,
    ratio: f64,
    ratio_spread: [f64; 2],
}

#[derive(Serialize)]
struct AllocatorJson<'a> {
    allocator: &'a str,
    births_per_second: f64,
    capacity: u32,
    live: u32,
    ms_per_frame: f64,
}

#[derive(Serialize)]
struct FrameJson<'a> {
    effect: &'a str,
    particles: u32,
    live: u32,
    width: u32,
    height: u32,
    blend: &'a str,
    path: &'a str,
    simulate_ms: f64,
    sort_ms: f64,
    draw_ms: f64,
    total_ms: f64,
    app_ms: f64,
    copy_ms: f64,
    warmup_steps: u32,
}

#[derive(Serialize)]
struct SortJson<'a> {
    particles: u32,
    mode: &'a str,
    passes: u32,
    passes_per_frame: f64,
    frames_per_cycle: u32,
    dispatches: f64,
    fused: bool,
    live: u32,
    sort_ms: f64,
    simulate_ms: f64,
    spread: SortSpread,
}

#[derive(Serialize)]
struct SortSpread {
    sort_ms: [f64; 2],
    simulate_ms: [f64; 2],
}

#[derive(Serialize)]
struct CpuJson {
    particles: u32,
    cpu_updates_per_s: f64,
    gpu_updates_per_s: f64,
    threads: usize,
    max_difference: f64,
    spread: CpuSpread,
}

#[derive(Serialize)]
struct CpuSpread {
    cpu_updates_per_s: [f64; 2],
    gpu_updates_per_s: [f64; 2],
}

#[derive(Serialize)]
struct CompileJson<'a> {
    effect: &'a str,
    modules: usize,
    total_ms: f64,
    naga_ms: f64,
    naga_share: f64,
    spread: CompileSpread,
}

#[derive(Serialize)]
struct CompileSpread {
    total_ms: [f64; 2],
    naga_ms: [f64; 2],
}

/// The whole `--json` file.
#[derive(Serialize)]
struct ReportJson<'a> {
    adapter: &'a str,
    throughput: Vec<ThroughputJson>,
    allocators: Vec<AllocatorJson<'a>>,
    frames: Vec<FrameJson<'a>>,
    sort: Vec<SortJson<'a>>,
    cpu_baseline: Vec<CpuJson>,
    /// `passes`, `paper`, `scaling` and `largest_capacity`.
    #[serde(flatten)]
    tables: super::tables::JsonSections<'a>,
    compile: Vec<CompileJson<'a>>,
    events: &'a [snowdrift::bench::EventRow],
    neighbors: &'a [snowdrift::bench::NeighborRow],
}

pub(super) fn json(r: &Report) -> String {
    let report = ReportJson {
        adapter: &r.adapter,
        throughput: r
            .throughput
            .iter()
            .map(|t| ThroughputJson {
                particles: t.particles,
                bytes_per_update: t.bytes_per_update,
                generated: t.generated,
                handwritten: t.handwritten,
                copy: t.copy,
                generated_per_s: t.generated,
                handwritten_per_s: t.handwritten,
                copy_per_s: t.copy,
                max_difference: t.max_difference as f64,
                ratio: t.ratio.median,
                ratio_spread: range(&t.ratio),
            })
            .collect(),
        allocators: r
            .allocators
            .iter()
            .map(|c| AllocatorJson {
                allocator: c.allocator,
                births_per_second: c.births_per_second as f64,
                capacity: c.capacity,
                live: c.live,
                ms_per_frame: c.ms_per_frame,
            })
            .collect(),
        frames: r
            .frames
            .iter()
            .map(|f| FrameJson {
                effect: &f.effect,
                particles: f.particles,
                live: f.live,
                width: f.width,
                height: f.height,
                blend: &f.blend,
                path: &f.path,
                simulate_ms: f.simulate_ms,
                sort_ms: f.sort_ms,
                draw_ms: f.draw_ms,
                total_ms: f.total_ms,
                app_ms: f.app_ms,
                copy_ms: f.copy_ms,
                warmup_steps: f.warmup_steps,
            })
            .collect(),
        sort: r
            .sort
            .iter()
            .map(|s| SortJson {
                particles: s.particles,
                mode: &s.mode,
                passes: s.passes,
                passes_per_frame: s.passes_per_frame,
                frames_per_cycle: s.frames_per_cycle,
                dispatches: s.dispatches,
                fused: s.fused,
                live: s.live,
                sort_ms: s.sort_ms.median,
                simulate_ms: s.simulate_ms.median,
                spread: SortSpread {
                    sort_ms: range(&s.sort_ms),
                    simulate_ms: range(&s.simulate_ms),
                },
            })
            .collect(),
        cpu_baseline: r
            .cpu
            .iter()
            .map(|c| CpuJson {
                particles: c.particles,
                cpu_updates_per_s: c.cpu_updates_per_s.median,
                gpu_updates_per_s: c.gpu_updates_per_s.median,
                threads: c.threads,
                max_difference: c.max_difference as f64,
                spread: CpuSpread {
                    cpu_updates_per_s: range(&c.cpu_updates_per_s),
                    gpu_updates_per_s: range(&c.gpu_updates_per_s),
                },
            })
            .collect(),
        events: &r.events,
        neighbors: &r.neighbors,
        tables: super::tables::json_sections(&r.passes, &r.paper, &r.scaling, r.largest),
        compile: r
            .compile
            .iter()
            .map(|k| CompileJson {
                effect: &k.effect,
                modules: k.modules,
                total_ms: k.total_ms.median,
                naga_ms: k.naga_ms.median,
                naga_share: k.naga_share,
                spread: CompileSpread {
                    total_ms: range(&k.total_ms),
                    naga_ms: range(&k.naga_ms),
                },
            })
            .collect(),
    };
    // Only strings, numbers and sequences: serialising cannot fail.
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, Rows::default());
    report.serialize(&mut ser).expect("the report serialises");
    out.push(b'\n');
    String::from_utf8(out).expect("serde_json writes UTF-8")
}

/// The report's layout: the top-level object and the sections in it one
/// entry a line, as `serde_json::to_string_pretty` would, and each row on
/// a line of its own (`{"particles": 1024, "mode": "full", ...}`), so the
/// file stays a line a row.
#[derive(Default)]
struct Rows {
    depth: usize,
    has_value: bool,
}

impl Rows {
    /// Containers this deep or less are laid out one entry a line.
    const LAID_OUT: usize = 2;

    fn open<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        bracket: &[u8],
    ) -> std::io::Result<()> {
        self.depth += 1;
        self.has_value = false;
        w.write_all(bracket)
    }

    fn close<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        bracket: &[u8],
    ) -> std::io::Result<()> {
        let level = self.depth;
        self.depth -= 1;
        if level <= Self::LAID_OUT && self.has_value {
            w.write_all(b"\n")?;
            w.write_all(&b"  ".repeat(self.depth))?;
        }
        w.write_all(bracket)
    }

    fn entry<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        if self.depth <= Self::LAID_OUT {
            w.write_all(if first { b"\n" } else { b",\n" })?;
            w.write_all(&b"  ".repeat(self.depth))
        } else if first {
            Ok(())
        } else {
            w.write_all(b", ")
        }
    }
}

impl serde_json::ser::Formatter for Rows {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"[")
    }

    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"]")
    }

    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.entry(w, first)
    }

    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }

    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"{")
    }

    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"}")
    }

    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.entry(w, first)
    }

    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        w.write_all(b": ")
    }

    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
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
    if !r.events.is_empty() {
        let _ = writeln!(
            o,
            "## Events

A step of two systems: {} parents born and dead every step, each \
             death giving {} children of another system (lifetime 3 steps), from GPU events \
             (`SubEmitter`) or from a CPU emitter at the same rate; median of 7 batches of 10 \
             steps, each to the GPU's end.

| children | births per step | ms per step |\n|---|---:|---:|",
            snowdrift::bench::events::DEATHS,
            snowdrift::bench::events::CHILDREN
        );
        for e in &r.events {
            let _ = writeln!(o, "| {} | {} | {:.2} |", e.case, e.births_per_step, e.ms);
        }
        let _ = writeln!(o);
    }
    if !r.neighbors.is_empty() {
        let _ = writeln!(
            o,
            "## Neighbour grid

The `Fluid` step (weakly compressible SPH: a density pass, then a pressure and \
             viscosity pass, radius {}, particles filling a cube at about 30 neighbours each): \
             the grid's passes (count, scan, block scan, offsets, scatter, the cells' sort) and \
             the two neighbour passes on the CPU's clock, each submitted alone; the whole step \
             waited for; and the same grid, passes and update on the CPU with rayon ({} threads) \
             from the same particles, in the same run. Median (min-max) of 5 steps, ms; ns per particle of the \
             GPU's grid + sums and of the CPU's step.

| particles | neighbours | grid ms | neighbour passes ms | GPU step ms | CPU (rayon) step ms | GPU ns/particle | CPU ns/particle |\n|---:|---:|---:|---:|---:|---:|---:|---:|",
            snowdrift::bench::neighbors::RADIUS,
            rayon::current_num_threads()
        );
        for row in &r.neighbors {
            let per = |ms: f64| ms * 1e6 / row.particles as f64;
            let _ = writeln!(
                o,
                "| {} | {:.1} | {} | {} | {} | {} | {:.1} | {:.1} |",
                row.particles,
                row.neighbours,
                row.grid_ms.show(2),
                row.sums_ms.show(2),
                row.step_ms.show(2),
                row.cpu_ms.show(2),
                per(row.grid_ms.median + row.sums_ms.median),
                per(row.cpu_ms.median)
            );
        }
        let _ = writeln!(o);
    }
    if !r.frames.is_empty() {
        let _ = writeln!(
            o,
            "## Whole frames\n\n{} frames per row, median; simulate = one step to completion, \
             draw = colliders and sprites to completion (no readback), total = step and draw \
             back to back; app = the same frame drawn into an app's own target by \
             `EffectRenderer` (the app's pass and clear, the quads, the compute paths after it; no \
             tone map); copy = a plain copy of the particle state buffer on the same adapter. \
             Capacity filled first (births at capacity / {FILL_SECONDS} s until 98% live and \
             births run again after the first deaths, at most {MAX_WARMUP} steps). `sort` = the sort alone in the effect's mode, as in the sort table (0: not sorted; a sorted effect's simulate includes its sort). Draw paths: \
             `quads` (instanced quads through the rasteriser) and `splat` (compute splat of \
             sprites up to {} px radius, quads for larger; additive only).\n",
            args.frames,
            snowdrift::codegen::wgsl::SPLAT_MAX_RADIUS_PX
        );
        o.push_str(
            "| effect | particles | live | size | blend | path | simulate ms | sort ms | draw ms | total ms | app ms | copy ms |\n\
             |---|---:|---:|---|---|---|---:|---:|---:|---:|---:|---:|\n",
        );
        for f in &r.frames {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {}x{} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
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
                f.app_ms,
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
