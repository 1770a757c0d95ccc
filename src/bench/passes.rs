//! The per-pass table: GPU time of each pass of a whole frame (births,
//! update or velocity and position, the sort's key pass, reset and
//! network, the draw) from timestamp queries, and the cost of each
//! collider's lookup, which is inlined in the update pass: the update with
//! the collider against the update of the same effect without it.

use std::time::Instant;

use super::sort::{fill, filling};
use super::*;
use crate::runtime::timing::PassTimestamps;

/// One row of the per-pass table (`"passes"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassRow {
    /// The effect's name.
    pub effect: String,
    /// The capacity, filled before timing.
    pub particles: u32,
    /// Live particles when timed.
    pub live: u32,
    /// The pass's name (`birth`, `update`, `sort network`, `draw`, ...),
    /// `lookup <collider>` for a collider's share of the update, or
    /// `frame (wall clock)` for the whole frame timed on the CPU.
    pub pass: String,
    /// Milliseconds per frame from timestamp queries (a pass that runs
    /// twice in a frame counts twice, one that did not run counts 0);
    /// median and spread over the frames. For `frame (wall clock)`, the
    /// frame's wall time.
    pub ms: Spread,
    /// The same pass on the CPU's clock: submitted alone and waited for
    /// (so it includes a submission's overhead, tens of microseconds on
    /// lavapipe). The figure to trust on a CPU adapter.
    pub wall_ms: Spread,
}

/// Milliseconds of each span of `t`, in order, read back (blocking).
fn read_spans(gpu: &Gpu, t: &PassTimestamps) -> Result<Vec<(String, f64)>, String> {
    let n = t.spans.len() as u32 * 2;
    if n == 0 {
        return Ok(Vec::new());
    }
    let bytes = n as u64 * 8;
    let resolve = gpu.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some("timestamps"),
        size: bytes,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = crate::runtime::readback::staging_buffer(gpu, "timestamps readback", bytes);
    let mut enc = gpu.device().create_command_encoder(&Default::default());
    enc.resolve_query_set(&t.query_set, 0..n, &resolve, 0);
    enc.copy_buffer_to_buffer(&resolve, 0, &staging, 0, bytes);
    let mut rb = crate::runtime::readback::Readback::submit(gpu, enc, &staging, bytes, |b| {
        bytemuck::pod_collect_to_vec::<u8, u64>(b)
    });
    let ticks = crate::runtime::blocking::wait(gpu, &mut rb).map_err(|e| e.to_string())?;
    let ns = gpu.queue().get_timestamp_period() as f64;
    t.spans
        .iter()
        .map(|(name, k)| {
            let (a, b) = (ticks[*k as usize], ticks[*k as usize + 1]);
            if b < a {
                return Err(format!(
                    "the adapter's timestamps for `{name}` run backwards ({a} then {b})"
                ));
            }
            Ok((name.clone(), (b - a) as f64 * ns / 1e6))
        })
        .collect()
}

/// Whether the device was opened with timestamp queries.
fn check_timestamps(gpu: &Gpu) -> Result<(), String> {
    if gpu
        .device()
        .features()
        .contains(wgpu::Features::TIMESTAMP_QUERY)
    {
        Ok(())
    } else {
        Err(format!(
            "the per-pass table needs timestamp queries, which {} does not offer",
            gpu.adapter_name()
        ))
    }
}

/// The effect's text with `op` taken out of its `update: [...]` list (the
/// node stays, unused). Errs when the list does not name it.
pub fn without_op(text: &str, op: &str) -> Result<String, String> {
    let quoted = format!("\"{op}\"");
    let mut found = false;
    let out: Vec<String> = text
        .split_inclusive('\n')
        .map(|line| {
            if line.trim_start().starts_with("update:") && line.contains(&quoted) {
                found = true;
                line.replace(&format!("{quoted}, "), "")
                    .replace(&format!(", {quoted}"), "")
                    .replace(&quoted, "")
            } else {
                line.to_string()
            }
        })
        .collect();
    if found {
        Ok(out.concat())
    } else {
        Err(format!(
            "the effect's `update:` line (on one line) does not name `{op}`"
        ))
    }
}

/// A simulation filled at capacity `n`, with its timestamps set.
fn filled(
    gpu: &Gpu,
    file: &SourceFile,
    n: u32,
    (fill_seconds, max_warmup): (f32, u32),
) -> Result<(crate::Compiled, Simulation), String> {
    let e = |e: RuntimeError| e.to_string();
    let (compiled, rate) = filling(file, n, fill_seconds)?;
    let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
    if let Some(r) = rate {
        sim.set_param("rate", &[r]).map_err(e)?;
    }
    fill(&mut sim, n, compiled.time_step, max_warmup)?;
    // Enough spans for a step of every pass and the sort's two.
    let spans = super::one_system(&compiled, "per-pass table")?
        .desc
        .passes
        .len() as u32
        + 4;
    let mut t = PassTimestamps::new(gpu, spans);
    t.wall_clock = true;
    super::one_running(&mut sim, "per-pass table")?.set_timestamps(Some(t));
    Ok((compiled, sim))
}

/// Spans summed by name, in first-seen order.
fn by_name(spans: impl IntoIterator<Item = (String, f64)>) -> Vec<(String, f64)> {
    let mut out: Vec<(String, f64)> = Vec::new();
    for (name, ms) in spans {
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some((_, total)) => *total += ms,
            None => out.push((name, ms)),
        }
    }
    out
}

/// One step's spans, each summed by name.
pub(super) struct TimedStep {
    /// From timestamp queries.
    pub(super) gpu: Vec<(String, f64)>,
    /// On the CPU's clock, each span submitted alone.
    pub(super) wall: Vec<(String, f64)>,
}

/// One timed step.
pub(super) fn timed_step(gpu: &Gpu, sim: &mut Simulation, dt: f32) -> Result<TimedStep, String> {
    let e = |e: RuntimeError| e.to_string();
    sim.finish().map_err(e)?;
    if let Some(t) = super::one_running(sim, "per-pass table")?.timestamps_mut() {
        t.spans.clear();
        t.walls.clear();
    }
    sim.step(dt).map_err(e)?;
    sim.finish().map_err(e)?;
    let t = super::one_running(sim, "per-pass table")?
        .timestamps_mut()
        .ok_or("the simulation lost its timestamps")?;
    Ok(TimedStep {
        gpu: by_name(read_spans(gpu, t)?),
        wall: by_name(t.walls.drain(..)),
    })
}

/// Adds `ms` to `name`'s list for frame `frame`, in first-seen order; a
/// pass first seen late gets 0 for the frames before (it did not run).
fn push(acc: &mut Vec<(String, Vec<f64>)>, frame: usize, name: &str, ms: f64) {
    match acc.iter_mut().find(|(n, _)| n == name) {
        Some((_, v)) => v.push(ms),
        None => {
            let mut v = vec![0.0; frame];
            v.push(ms);
            acc.push((name.to_string(), v));
        }
    }
}

/// Pads every list to `frames` entries with 0: passes that did not run.
fn pad(acc: &mut [(String, Vec<f64>)], frames: usize) {
    for (_, v) in acc {
        v.resize(frames.max(v.len()), 0.0);
    }
}

/// The per-pass table of one effect at capacity `n`: `frames` whole frames
/// (a step, then the draw at `size` by `path`), each pass's GPU time from
/// timestamps (the draw's between two timestamps submitted around it) and
/// on the CPU's clock (each pass submitted alone and waited for), and the
/// frame's wall time. On lavapipe a timestamp is taken when llvmpipe
/// flushes its rasteriser, so the spans of compute passes can read near
/// zero there: the wall-clock figures are the ones to trust on a CPU
/// adapter, the timestamps on a real GPU (where a submission's wait is
/// large beside a short pass). For each collider of the update (`Collide`
/// nodes), the same effect without it runs interleaved and the row
/// `lookup <name>` is the update's time with minus without, frame by frame
/// (the particles move differently without the collider, so this is the
/// lookup and its response together).
pub fn pass_table(
    gpu: &Gpu,
    fx: &FrameEffect<'_>,
    n: u32,
    size: (u32, u32),
    path: crate::render::DrawPaths,
    frames: u32,
    filling_rule: (f32, u32),
) -> Result<Vec<PassRow>, String> {
    use crate::render::{Camera, RenderOptions, Renderer};
    let e = |e: RuntimeError| e.to_string();
    let r = |e: crate::render::RenderError| e.to_string();
    check_timestamps(gpu)?;
    if frames == 0 {
        return Err("the per-pass table needs at least one frame".into());
    }
    let (compiled, mut sim) = filled(gpu, fx.file, n, filling_rule)?;
    let dt = compiled.time_step;
    let colliders: Vec<String> = super::one_system(&compiled, "per-pass table")?
        .ir
        .ops
        .iter()
        .filter(|o| matches!(o.kind, crate::ir::OpKind::Collide(_)))
        .map(|o| o.name.clone())
        .collect();
    let mut without = Vec::new();
    for c in &colliders {
        let text = without_op(fx.file.text(), c)?;
        let file = SourceFile::new(fx.file.name().to_string(), text);
        without.push((c.clone(), filled(gpu, &file, n, filling_rule)?.1));
    }
    let options = RenderOptions {
        width: size.0,
        height: size.1,
        ..Default::default()
    };
    let mut renderer = Renderer::with_path(gpu, &compiled, options, path).map_err(r)?;
    let aspect = size.0 as f32 / size.1 as f32;
    let camera = match fx.view {
        Some((eye, target)) => Camera::look_at(eye, target, aspect),
        None => Camera::framing(&crate::scene::scene_bounds(compiled.irs()), aspect),
    };
    renderer.draw(&mut sim, &camera).map_err(r)?;
    renderer.wait().map_err(r)?;
    let mut draw_ts = PassTimestamps::new(gpu, 1);
    // Per name, the timestamp and the wall-clock figures of each frame.
    let mut acc: Vec<(String, Vec<f64>)> = Vec::new();
    let mut acc_wall: Vec<(String, Vec<f64>)> = Vec::new();
    let mut lookups: Vec<(Vec<f64>, Vec<f64>)> = vec![Default::default(); colliders.len()];
    for frame in 0..frames as usize {
        sim.finish().map_err(e)?;
        let wall = Instant::now();
        let step = timed_step(gpu, &mut sim, dt)?;
        draw_ts.spans.clear();
        let draw_wall = Instant::now();
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        let k = draw_ts.begin(&mut enc, "draw");
        gpu.queue().submit([enc.finish()]);
        renderer.draw(&mut sim, &camera).map_err(r)?;
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        draw_ts.end(&mut enc, k);
        gpu.queue().submit([enc.finish()]);
        renderer.wait().map_err(r)?;
        let draw_wall = draw_wall.elapsed().as_secs_f64() * 1e3;
        let wall = wall.elapsed().as_secs_f64() * 1e3;
        let update = |spans: &[(String, f64)]| {
            spans
                .iter()
                .filter(|(n, _)| matches!(n.as_str(), "update" | "velocity" | "position"))
                .map(|(_, ms)| ms)
                .sum::<f64>()
        };
        for (i, (_, other)) in without.iter_mut().enumerate() {
            let spans = timed_step(gpu, other, dt)?;
            lookups[i].0.push(update(&step.gpu) - update(&spans.gpu));
            lookups[i].1.push(update(&step.wall) - update(&spans.wall));
        }
        for (name, ms) in step.gpu.iter().chain(&read_spans(gpu, &draw_ts)?) {
            push(&mut acc, frame, name, *ms);
        }
        for (name, ms) in &step.wall {
            push(&mut acc_wall, frame, name, *ms);
        }
        push(&mut acc_wall, frame, "draw", draw_wall);
        for (name, ts, wall) in draw_parts(gpu, &mut renderer, &mut sim, &camera)? {
            push(&mut acc, frame, &name, ts);
            push(&mut acc_wall, frame, &name, wall);
        }
        push(&mut acc, frame, "frame (wall clock)", wall);
        push(&mut acc_wall, frame, "frame (wall clock)", wall);
        pad(&mut acc, frame + 1);
        pad(&mut acc_wall, frame + 1);
    }
    sim.finish().map_err(e)?;
    let live = sim.live() as u32;
    let mut rows = Vec::new();
    let row = |pass: String, v: Vec<f64>, w: Vec<f64>| -> Result<PassRow, String> {
        Ok(PassRow {
            effect: compiled.name.clone(),
            particles: n,
            live,
            pass,
            ms: Spread::of(v)?,
            wall_ms: Spread::of(w)?,
        })
    };
    for (name, v) in acc {
        // A span the wall clock did not see (none today) reads 0 there.
        let w = match acc_wall.iter().position(|(n, _)| *n == name) {
            Some(k) => acc_wall.swap_remove(k).1,
            None => vec![0.0; v.len()],
        };
        rows.push(row(name, v, w)?);
    }
    for (c, (v, w)) in colliders.iter().zip(lookups) {
        rows.push(row(format!("lookup {c}"), v, w)?);
    }
    Ok(rows)
}

/// The draw again, cut into its parts (`draw: scene`, `draw: tiles
/// binning`, ...), each submitted alone and waited for: per part, its name,
/// its timestamp span and its wall-clock milliseconds.
fn draw_parts(
    gpu: &Gpu,
    renderer: &mut crate::render::Renderer,
    sim: &mut Simulation,
    camera: &crate::render::Camera,
) -> Result<Vec<(String, f64, f64)>, String> {
    let r = |e: crate::render::RenderError| e.to_string();
    let mut ts = PassTimestamps::new(gpu, 16);
    let mut walls = Vec::new();
    let mut failed = None;
    let mut enc = gpu.device().create_command_encoder(&Default::default());
    let mut open = ts.begin(&mut enc, "");
    gpu.queue().submit([enc.finish()]);
    let mut start = Instant::now();
    let mut cut = |name: &'static str, enc: &mut wgpu::CommandEncoder| {
        ts.end(enc, open);
        if let Some(span) = ts.spans.last_mut() {
            span.0 = format!("draw: {name}");
        }
        let done = std::mem::replace(
            enc,
            gpu.device().create_command_encoder(&Default::default()),
        );
        gpu.queue().submit([done.finish()]);
        if let Err(e) = gpu.wait() {
            failed.get_or_insert(e.to_string());
        }
        walls.push(start.elapsed().as_secs_f64() * 1e3);
        open = ts.begin(enc, "");
        start = Instant::now();
    };
    renderer
        .draw_cut(
            sim,
            camera,
            &mut crate::render::draw_path::Cuts::with(&mut cut),
        )
        .map_err(r)?;
    renderer.wait().map_err(r)?;
    if let Some(e) = failed {
        return Err(e);
    }
    // The span opened after the last cut holds nothing.
    ts.spans.pop();
    let spans = read_spans(gpu, &ts)?;
    Ok(spans
        .into_iter()
        .zip(walls)
        .map(|((name, t), w)| (name, t, w))
        .collect())
}

/// One step of `file`'s effect at capacity `n` (filled), wall clock to
/// completion, median of `steps` steps; with the number of depth maps its
/// mesh colliders have and the live count. Wall clock, not timestamps: on
/// lavapipe a compute pass's timestamps do not bracket its work (see
/// [`pass_table`]).
pub fn update_ms(
    gpu: &Gpu,
    file: &SourceFile,
    n: u32,
    steps: u32,
    filling_rule: (f32, u32),
) -> Result<(Spread, u32, u32), String> {
    let (compiled, mut sim) = filled(gpu, file, n, filling_rule)?;
    super::one_running(&mut sim, "depth-map scaling")?.set_timestamps(None);
    let mut v = Vec::new();
    for _ in 0..steps.max(1) {
        let d = super::sort::time_step(&mut sim, compiled.time_step)?;
        v.push(d.as_secs_f64() * 1e3);
    }
    sim.finish().map_err(|e| e.to_string())?;
    let maps = compiled.irs().map(|s| s.depth_maps().len() as u32).sum();
    Ok((Spread::of(v)?, maps, sim.live() as u32))
}

#[cfg(test)]
mod tests {
    use super::without_op;

    #[test]
    fn an_op_is_taken_out_of_the_update_list_only() {
        let text = "\"rock\": Collide(..),\n    update: [\"gravity\", \"rock\", \"ground\"],\n";
        assert_eq!(
            without_op(text, "rock").unwrap(),
            "\"rock\": Collide(..),\n    update: [\"gravity\", \"ground\"],\n"
        );
        assert_eq!(
            without_op(text, "ground").unwrap(),
            "\"rock\": Collide(..),\n    update: [\"gravity\", \"rock\"],\n"
        );
        assert!(without_op(text, "wind").is_err());
    }
}
