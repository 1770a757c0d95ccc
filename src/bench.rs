//! `snowdrift bench`: throughput of the generated fountain kernel beside a
//! hand-written kernel doing the same arithmetic and a plain copy of the
//! same bytes, all measured in one run on one adapter; and the frame cost
//! of the two allocators at a high spawn rate.
//!
//! Times are wall clock from submit to completion of a batch of passes in
//! one submission, the median of several batches. The hand-written kernel
//! is checked against the generated one on the same input before it is
//! timed, so the comparison is of equal work.

use std::time::{Duration, Instant};

use crate::codegen::wgsl::WORKGROUP;
use crate::runtime::{Gpu, RuntimeError, Simulation};
use crate::{Overrides, SourceFile, compile_with, effect};

const HANDWRITTEN: &str = include_str!("../benches/fountain_handwritten.wgsl");
/// The effect the hand-written kernel mirrors.
const REFERENCE: &str = include_str!("../pipelines/fountain.ron");

/// One row of the throughput table.
#[derive(Clone, Debug)]
pub struct Throughput {
    pub particles: u32,
    /// Bytes each update reads plus writes per particle.
    pub bytes_per_update: u32,
    /// Particle updates per second.
    pub generated: f64,
    pub handwritten: f64,
    /// A copy of the same bytes, in particles per second.
    pub copy: f64,
    /// Largest difference between the two kernels' outputs.
    pub max_difference: f32,
}

/// One row of the allocator comparison.
#[derive(Clone, Debug)]
pub struct FrameCost {
    pub allocator: &'static str,
    pub births_per_second: f32,
    pub capacity: u32,
    pub live: u32,
    pub ms_per_frame: f64,
}

fn fountain(file: &SourceFile, overrides: &Overrides) -> Result<crate::Compiled, String> {
    compile_with(file, overrides)
        .map(|c| c.compiled)
        .map_err(|d| crate::diag::render_all(&d, file))
}

/// The median of at least one duration.
fn median(mut v: Vec<Duration>) -> Result<Duration, String> {
    v.sort();
    v.get(v.len() / 2)
        .copied()
        .ok_or_else(|| "no batches were timed".to_string())
}

/// The median of several figures with their smallest and largest, so a
/// table can show how much a shared machine moved them.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// The spread of at least one figure (NaN sorts last).
    pub fn of(mut v: Vec<f64>) -> Result<Spread, String> {
        v.sort_by(|a, b| a.total_cmp(b));
        match (v.first(), v.get(v.len() / 2), v.last()) {
            (Some(&min), Some(&median), Some(&max)) => Ok(Spread { median, min, max }),
            _ => Err("no batches were timed".to_string()),
        }
    }

    fn ms(v: Vec<Duration>) -> Result<Spread, String> {
        Spread::of(v.into_iter().map(|d| d.as_secs_f64() * 1e3).collect())
    }

    /// `median (min-max)`, `digits` decimals.
    pub fn show(&self, digits: usize) -> String {
        format!(
            "{:.d$} ({:.d$}-{:.d$})",
            self.median,
            self.min,
            self.max,
            d = digits
        )
    }
}

/// The update pass's WGSL without its first line (which names the effect).
fn update_body(c: &crate::Compiled) -> Option<&str> {
    let wgsl = &c.pass("update")?.wgsl;
    Some(wgsl.split_once('\n').map_or("", |(_, rest)| rest))
}

/// Refuses an effect whose update is not the one the hand-written kernel
/// mirrors (`pipelines/fountain.ron`'s): the comparison would not be of
/// equal work.
fn check_mirrors_fountain(compiled: &crate::Compiled, capacity: u32) -> Result<(), String> {
    let reference = SourceFile::new("pipelines/fountain.ron", REFERENCE);
    let reference = fountain(
        &reference,
        &Overrides {
            capacity: Some(capacity),
            ..Default::default()
        },
    )?;
    match (update_body(compiled), update_body(&reference)) {
        (Some(a), Some(b)) if a == b => Ok(()),
        _ => Err(format!(
            "the hand-written kernel mirrors pipelines/fountain.ron, and effect `{}` has another \
             update pass, so the comparison would not be of equal work; run the throughput table \
             on pipelines/fountain.ron (or a file whose update is the same)",
            compiled.desc.effect
        )),
    }
}

/// Throughput at each size; `steps` updates per timed batch.
pub fn throughput(
    gpu: &Gpu,
    file: &SourceFile,
    sizes: &[u32],
    steps: u32,
    batches: u32,
) -> Result<Vec<Throughput>, String> {
    let e = |e: RuntimeError| e.to_string();
    if batches == 0 || steps == 0 {
        return Err("the throughput table needs at least one batch of at least one step".into());
    }
    let mut rows = Vec::new();
    for &n in sizes {
        let compiled = fountain(
            file,
            &Overrides {
                capacity: Some(n),
                ..Default::default()
            },
        )?;
        check_mirrors_fountain(&compiled, n)?;
        let dt = compiled.desc.time_step;
        let stride = compiled.desc.particle.stride as u64;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        // Fill every slot in the first step, then stop births.
        sim.set_param("rate", &[n as f32 / dt]).map_err(e)?;
        sim.step(dt).map_err(e)?;
        sim.set_param("rate", &[0.0]).map_err(e)?;
        sim.step(dt).map_err(e)?;
        sim.finish().map_err(e)?;

        let hand = Handwritten::new(gpu, n as u64 * stride);
        let max_difference = hand.check(gpu, &mut sim, n, dt)?;

        // Interleaved, so a slow spell of a shared machine hits all three.
        let (mut gen_times, mut hand_times, mut copy_times) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..batches {
            gen_times.push(time_updates(gpu, &mut sim, steps).map_err(e)?);
            hand_times.push(hand.time(gpu, n, dt, steps)?);
            copy_times.push(hand.time_copy(gpu, steps)?);
        }
        let generated = median(gen_times)?;
        let hand_time = median(hand_times)?;
        let copy_time = median(copy_times)?;
        let rate = |d: Duration| n as f64 * steps as f64 / d.as_secs_f64();
        rows.push(Throughput {
            particles: n,
            bytes_per_update: 2 * stride as u32,
            generated: rate(generated),
            handwritten: rate(hand_time),
            copy: rate(copy_time),
            max_difference,
        });
    }
    Ok(rows)
}

/// Milliseconds per whole frame (births, update, readbacks) in steady state.
pub fn allocators(
    gpu: &Gpu,
    file: &SourceFile,
    capacity: u32,
    births_per_second: f32,
    warmup: u32,
    frames: u32,
) -> Result<Vec<FrameCost>, String> {
    let e = |e: RuntimeError| e.to_string();
    if frames == 0 {
        return Err("the allocator comparison needs at least one frame".into());
    }
    let mut rows = Vec::new();
    for (name, alloc) in [
        ("CpuHeap", effect::Allocator::CpuHeap),
        ("GpuFreeList", effect::Allocator::GpuFreeList),
    ] {
        let compiled = fountain(
            file,
            &Overrides {
                capacity: Some(capacity),
                allocator: Some(alloc),
                ..Default::default()
            },
        )?;
        let dt = compiled.desc.time_step;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        sim.set_param("rate", &[births_per_second]).map_err(e)?;
        for _ in 0..warmup {
            sim.step(dt).map_err(e)?;
        }
        sim.finish().map_err(e)?;
        let start = Instant::now();
        for _ in 0..frames {
            sim.step(dt).map_err(e)?;
        }
        let live = sim.finish().map_err(e)?.last().map_or(0, |s| s.live);
        rows.push(FrameCost {
            allocator: name,
            births_per_second,
            capacity,
            live,
            ms_per_frame: start.elapsed().as_secs_f64() * 1000.0 / frames as f64,
        });
    }
    Ok(rows)
}

/// The hand-written kernel and the buffers for it and the copy.
struct Handwritten {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    frame: wgpu::Buffer,
    a: wgpu::Buffer,
    b: wgpu::Buffer,
    bytes: u64,
}

impl Handwritten {
    fn new(gpu: &Gpu, bytes: u64) -> Self {
        let d = &gpu.device;
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("hand-written fountain"),
            source: wgpu::ShaderSource::Wgsl(HANDWRITTEN.into()),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("hand-written fountain"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &[("workgroup", WORKGROUP as f64)],
                ..Default::default()
            },
            cache: None,
        });
        let layout = pipeline.get_bind_group_layout(0);
        let storage = |label| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Handwritten {
            frame: d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("frame"),
                size: 32,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            a: storage("hand A"),
            b: storage("hand B"),
            pipeline,
            layout,
            bytes,
        }
    }

    fn write_frame(&self, gpu: &Gpu, n: u32, dt: f32) {
        let mut f = [0u8; 32];
        f[0..12].copy_from_slice(bytemuck::cast_slice(&[0.0f32, -9.81, 0.0]));
        f[12..16].copy_from_slice(&dt.to_le_bytes());
        f[16..20].copy_from_slice(&n.to_le_bytes());
        gpu.queue.write_buffer(&self.frame, 0, &f);
    }

    fn group(&self, gpu: &Gpu, src: &wgpu::Buffer, dst: &wgpu::Buffer) -> wgpu::BindGroup {
        gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.frame.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: src.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: dst.as_entire_binding(),
                },
            ],
        })
    }

    fn dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        group: &wgpu::BindGroup,
        n: u32,
        max: u32,
    ) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, group, &[]);
        let groups = n.div_ceil(WORKGROUP);
        let x = groups.min(max);
        pass.dispatch_workgroups(x, groups.div_ceil(x.max(1)).max(1), 1);
    }

    /// Runs one update of each kernel on the simulation's current state and
    /// returns the largest difference between the results.
    fn check(&self, gpu: &Gpu, sim: &mut Simulation, n: u32, dt: f32) -> Result<f32, String> {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(sim.state_buffer(), 0, &self.a, 0, self.bytes);
        gpu.queue.submit([enc.finish()]);
        self.write_frame(gpu, n, dt);
        let group = self.group(gpu, &self.a, &self.b);
        let max = gpu.device.limits().max_compute_workgroups_per_dimension;
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            self.dispatch(&mut pass, &group, n, max);
        }
        gpu.queue.submit([enc.finish()]);
        time_updates(gpu, sim, 1).map_err(|e| e.to_string())?;
        let ours = read(gpu, sim.state_buffer(), self.bytes)?;
        let theirs = read(gpu, &self.b, self.bytes)?;
        Ok(ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| (a - b).abs() / a.abs().max(1.0))
            .fold(0.0, f32::max))
    }

    fn time(&self, gpu: &Gpu, n: u32, dt: f32, steps: u32) -> Result<Duration, String> {
        self.write_frame(gpu, n, dt);
        let ab = self.group(gpu, &self.a, &self.b);
        let ba = self.group(gpu, &self.b, &self.a);
        let max = gpu.device.limits().max_compute_workgroups_per_dimension;
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for k in 0..steps {
                self.dispatch(&mut pass, if k % 2 == 0 { &ab } else { &ba }, n, max);
            }
        }
        submit_timed(gpu, enc)
    }

    fn time_copy(&self, gpu: &Gpu, steps: u32) -> Result<Duration, String> {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        for k in 0..steps {
            let (s, d) = if k % 2 == 0 {
                (&self.a, &self.b)
            } else {
                (&self.b, &self.a)
            };
            enc.copy_buffer_to_buffer(s, 0, d, 0, self.bytes);
        }
        submit_timed(gpu, enc)
    }
}

/// The generated kernel: the per-particle passes run `steps` times over the
/// live range in one submission, without births or readbacks; the wall
/// time from submit to completion.
pub fn time_updates(gpu: &Gpu, sim: &mut Simulation, steps: u32) -> Result<Duration, RuntimeError> {
    sim.finish()?;
    let commands = sim.encode_updates(steps)?;
    gpu.wait()?;
    let start = Instant::now();
    gpu.queue.submit([commands]);
    gpu.wait()?;
    Ok(start.elapsed())
}

fn submit_timed(gpu: &Gpu, enc: wgpu::CommandEncoder) -> Result<Duration, String> {
    gpu.wait().map_err(|e| e.to_string())?;
    let start = Instant::now();
    gpu.queue.submit([enc.finish()]);
    gpu.wait().map_err(|e| e.to_string())?;
    Ok(start.elapsed())
}

fn read(gpu: &Gpu, src: &wgpu::Buffer, bytes: u64) -> Result<Vec<f32>, String> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bench readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    staging.map_async(wgpu::MapMode::Read, .., |_| {});
    gpu.wait().map_err(|e| e.to_string())?;
    let view = staging.get_mapped_range(..).map_err(|e| e.to_string())?;
    Ok(bytemuck::cast_slice(&view).to_vec())
}

/// One row of the frame table: an effect at a capacity, drawn by one path.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FrameRow {
    pub effect: String,
    /// The capacity (the table's size).
    pub particles: u32,
    /// Live particles when the frames were timed.
    pub live: u32,
    pub width: u32,
    pub height: u32,
    /// `Additive` or `Alpha`.
    pub blend: String,
    /// `quads` or `splat`.
    pub path: String,
    /// One simulation step to completion.
    pub simulate_ms: f64,
    /// A sorted effect's sort per frame, alone on as many random keys in the
    /// effect's mode, as in the sort table (0: the effect does not sort).
    /// The step of a sorted effect ends with its sort, so `simulate_ms`
    /// includes it.
    pub sort_ms: f64,
    /// The draw (colliders and sprites) to completion, no readback.
    pub draw_ms: f64,
    /// A whole frame, step then draw, to completion.
    pub total_ms: f64,
    /// A plain copy of the effect's particle state buffer (capacity x
    /// stride bytes), the yardstick.
    pub copy_ms: f64,
    /// Steps of warm-up before timing.
    pub warmup_steps: u32,
}

/// One effect for the frame table: its file, and the camera it is drawn
/// with (eye, target).
pub struct FrameEffect<'a> {
    pub file: &'a SourceFile,
    /// Eye and target; `None`: a camera framing the scene.
    pub view: Option<(glam::Vec3, glam::Vec3)>,
}

/// The effect's text with every constant `rate: <number>` scaled by
/// `factor` (emitters with a constant rate; a `rate` parameter is set
/// through the simulation instead).
fn scale_constant_rates(text: &str, factor: f64) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("rate:") {
        let (head, tail) = rest.split_at(i + "rate:".len());
        out.push_str(head);
        let trimmed = tail.trim_start();
        let spaces = &tail[..tail.len() - trimmed.len()];
        let end = trimmed
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
            .unwrap_or(trimmed.len());
        match trimmed[..end].parse::<f64>() {
            Ok(r) if end > 0 => {
                out.push_str(spaces);
                out.push_str(&format!("{:.1}", r * factor));
                rest = &trimmed[end..];
            }
            _ => rest = tail,
        }
    }
    out.push_str(rest);
    out
}

/// Whole frames at each capacity in `sizes`: `frames` frames timed after a
/// warm-up that fills the effect to its capacity.
///
/// Warm-up: births are raised so that the capacity fills before the
/// shortest-lived particles die (a `rate` parameter is set to
/// `capacity / fill_seconds`; a constant emitter rate is scaled by the same
/// factor in the text), then the effect is stepped until the live count
/// reaches 98% of the capacity or `max_warmup` steps have run.
/// The draw paths tried are those of `paths` the effect has (`quads`
/// always, `splat` for additive effects).
#[allow(clippy::too_many_arguments)]
pub fn frames(
    gpu: &Gpu,
    fx: &FrameEffect<'_>,
    sizes: &[u32],
    (width, height): (u32, u32),
    fill_seconds: f32,
    max_warmup: u32,
    frames: u32,
    paths: &[crate::render::DrawPath],
) -> Result<Vec<FrameRow>, String> {
    use crate::render::{Camera, DrawPath, RenderOptions, Renderer};
    let e = |e: RuntimeError| e.to_string();
    let r = |e: crate::render::RenderError| e.to_string();
    if frames == 0 {
        return Err("the frame table needs at least one frame".into());
    }
    let mut rows = Vec::new();
    for &n in sizes {
        let overrides = Overrides {
            capacity: Some(n),
            ..Default::default()
        };
        // First compile as written, to learn the emitters' rates.
        let plain = fountain(fx.file, &overrides)?;
        let has_rate_param = plain.desc.params.iter().any(|p| p.name == "rate");
        let constant: f64 = plain
            .desc
            .emitters
            .iter()
            .map(|e| match e.rate {
                crate::codegen::desc::RateDesc::Const(r) => r as f64,
                _ => 0.0,
            })
            .sum();
        let target_rate = n as f64 / fill_seconds as f64;
        let compiled = if !has_rate_param && constant > 0.0 {
            let text = scale_constant_rates(fx.file.text(), target_rate / constant);
            let scaled = SourceFile::new(fx.file.name().to_string(), text);
            fountain(&scaled, &overrides)?
        } else {
            plain
        };
        let dt = compiled.desc.time_step;
        let blend = compiled
            .ir
            .render
            .as_ref()
            .map_or("None".to_string(), |r| format!("{:?}", r.blend));
        for &path in paths {
            if path == DrawPath::Auto || path.resolve(&compiled).is_err() {
                continue;
            }
            let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
            if has_rate_param {
                sim.set_param("rate", &[target_rate as f32]).map_err(e)?;
            }
            let mut warmup = 0;
            let mut live = 0;
            while warmup < max_warmup {
                sim.step(dt).map_err(e)?;
                warmup += 1;
                if warmup % 30 == 0 {
                    live = sim.finish().map_err(e)?.last().map_or(0, |s| s.live);
                    if live as f64 >= 0.98 * n as f64 {
                        break;
                    }
                }
            }
            let options = RenderOptions {
                width,
                height,
                ..Default::default()
            };
            let mut renderer = Renderer::with_path(gpu, &compiled, options, path).map_err(r)?;
            let aspect = width as f32 / height as f32;
            let camera = match fx.view {
                Some((eye, target)) => Camera::look_at(eye, target, aspect),
                None => Camera::framing(&crate::render::scene::scene_bounds(&compiled.ir), aspect),
            };
            // One untimed frame (pipelines, first use).
            renderer.draw(&mut sim, &camera).map_err(r)?;
            renderer.wait().map_err(r)?;
            // A sorted effect's sort alone, as in the sort table.
            let mut sorter = match crate::runtime::schedule::sort_mode(&compiled.desc) {
                Some(mode) => Some(SortBench::new(gpu, n, mode)?),
                None => None,
            };
            let mut sort_t = Vec::new();
            let (mut sim_t, mut draw_t, mut total_t) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..frames {
                if let Some(s) = &mut sorter {
                    sort_t.push(s.batch()?);
                }
                sim.finish().map_err(e)?;
                let t = Instant::now();
                sim.step(dt).map_err(e)?;
                sim.finish().map_err(e)?;
                let stepped = t.elapsed();
                let t = Instant::now();
                renderer.draw(&mut sim, &camera).map_err(r)?;
                renderer.wait().map_err(r)?;
                draw_t.push(t.elapsed());
                sim_t.push(stepped);
                // A whole frame back to back.
                let t = Instant::now();
                sim.step(dt).map_err(e)?;
                renderer.draw(&mut sim, &camera).map_err(r)?;
                sim.finish().map_err(e)?;
                renderer.wait().map_err(r)?;
                total_t.push(t.elapsed());
            }
            live = sim.finish().map_err(e)?.last().map_or(live, |s| s.live);
            let copy = time_state_copy(gpu, &sim, compiled.desc.particle.stride, n, frames)?;
            let ms = |v: Vec<Duration>| median(v).map(|d| d.as_secs_f64() * 1e3);
            rows.push(FrameRow {
                effect: compiled.desc.effect.clone(),
                particles: n,
                live,
                width,
                height,
                blend: blend.clone(),
                path: path.name().to_string(),
                simulate_ms: ms(sim_t)?,
                sort_ms: if sort_t.is_empty() {
                    0.0
                } else {
                    Spread::of(sort_t)?.median
                },
                draw_ms: ms(draw_t)?,
                total_ms: ms(total_t)?,
                copy_ms: copy.as_secs_f64() * 1e3,
                warmup_steps: warmup,
            });
        }
    }
    Ok(rows)
}

/// The median time of a plain copy of the simulation's state buffer.
fn time_state_copy(
    gpu: &Gpu,
    sim: &Simulation,
    stride: u32,
    n: u32,
    times: u32,
) -> Result<Duration, String> {
    let bytes = stride as u64 * n as u64;
    let dst = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bench copy"),
        size: bytes,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut v = Vec::new();
    for _ in 0..times.max(1) {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(sim.state_buffer(), 0, &dst, 0, bytes);
        v.push(submit_timed(gpu, enc)?);
    }
    median(v)
}

/// The effect's text with its `sort:` line replaced by `sort` (`None`:
/// removed, so the effect does not sort). Errs when there is no such line
/// to replace.
fn with_sort(text: &str, sort: Option<&str>) -> Result<String, String> {
    let mut found = false;
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        if line.trim_start().starts_with("sort:") {
            found = true;
            if let Some(s) = sort {
                let indent = &line[..line.len() - line.trim_start().len()];
                out.push_str(&format!("{indent}sort: {s},\n"));
            }
        } else {
            out.push_str(line);
        }
    }
    if found {
        Ok(out)
    } else {
        Err("the sort table needs an effect with a `sort:` line (pipelines/snow.ron)".into())
    }
}

/// A sort network of its own on random keys, timed a cycle of frames at a
/// time (as [`crate::runtime::sort::measure`], one figure per batch).
struct SortBench {
    sort: crate::runtime::sort::GpuSort,
    cursor: crate::sort::Cursor,
    mode: crate::sort::Mode,
    range: u32,
    cycle: u32,
    passes_per_frame: f64,
    dispatches: f64,
}

impl SortBench {
    fn new(gpu: &Gpu, range: u32, mode: crate::sort::Mode) -> Result<SortBench, String> {
        use crate::sort::{Cursor, Mode, padded, pass_count};
        let e = |e: RuntimeError| e.to_string();
        let range = range.max(2);
        let sort = crate::runtime::sort::GpuSort::new(gpu, range).map_err(e)?;
        let n = padded(range);
        let mut x = 0x1234_5678u32;
        let keys: Vec<u32> = (0..n)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                if i < range { x >> 1 } else { crate::sort::DEAD }
            })
            .collect();
        let slots: Vec<u32> = (0..n).collect();
        sort.upload(&keys, &slots).map_err(e)?;
        let cycle = match mode {
            Mode::Full => 1,
            Mode::Amortised { passes_per_frame } => pass_count(n).div_ceil(passes_per_frame.max(1)),
        }
        .max(1);
        let mut plan = Cursor::new();
        let (mut passes, mut dispatches) = (0usize, 0usize);
        for _ in 0..cycle {
            let f = plan.frame(range, mode, sort.local());
            passes += f.passes.len();
            dispatches += f.dispatches.len();
        }
        let mut bench = SortBench {
            sort,
            cursor: Cursor::new(),
            mode,
            range,
            cycle,
            passes_per_frame: passes as f64 / cycle as f64,
            dispatches: dispatches as f64 / cycle as f64,
        };
        // Warm-up: one cycle (pipelines, first use, the cursor's reset).
        bench.batch()?;
        Ok(bench)
    }

    /// Milliseconds per frame over one cycle of frames (each frame its own
    /// submission, as in a running effect).
    fn batch(&mut self) -> Result<f64, String> {
        self.sort
            .time_frames(self.range, self.mode, &mut self.cursor, self.cycle)
            .map_err(|e| e.to_string())
    }
}

/// One row of the sort table (`"sort"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct SortRow {
    /// Keys sorted (the effect's capacity, filled).
    pub particles: u32,
    /// `full` or `amortised(P)`.
    pub mode: String,
    /// Passes of the whole network at the padded size, k(k+1)/2.
    pub passes: u32,
    /// Passes run per frame, averaged over a cycle.
    pub passes_per_frame: f64,
    /// Frames a whole cycle of the network takes.
    pub frames_per_cycle: u32,
    /// Dispatches per frame, averaged over a cycle.
    pub dispatches: f64,
    /// Whether passes were fused in workgroup memory (not on CPU adapters).
    pub fused: bool,
    /// The sort alone, milliseconds per frame: per batch the mean over one
    /// cycle of frames; median and spread over the batches.
    pub sort_ms: Spread,
    /// One simulation step of the same effect with its sort removed, at the
    /// same capacity, filled; timed in the same batches.
    pub simulate_ms: Spread,
    /// Live particles of the simulation when timed.
    pub live: u32,
}

/// The mode's name in tables and JSON.
fn mode_name(mode: crate::sort::Mode) -> String {
    match mode {
        crate::sort::Mode::Full => "full".into(),
        crate::sort::Mode::Amortised { passes_per_frame } => {
            format!("amortised({passes_per_frame})")
        }
    }
}

/// Compiles `file` at capacity `n` with every constant emitter rate scaled
/// so births fill the capacity in `fill_seconds`; also returns the rate a
/// `rate` parameter must be set to (if the effect has one).
fn filling(
    file: &SourceFile,
    n: u32,
    fill_seconds: f32,
) -> Result<(crate::Compiled, Option<f32>), String> {
    let overrides = Overrides {
        capacity: Some(n),
        ..Default::default()
    };
    let plain = fountain(file, &overrides)?;
    let has_rate_param = plain.desc.params.iter().any(|p| p.name == "rate");
    let constant: f64 = plain
        .desc
        .emitters
        .iter()
        .map(|e| match e.rate {
            crate::codegen::desc::RateDesc::Const(r) => r as f64,
            _ => 0.0,
        })
        .sum();
    let target_rate = n as f64 / fill_seconds as f64;
    if has_rate_param {
        Ok((plain, Some(target_rate as f32)))
    } else if constant > 0.0 {
        let text = scale_constant_rates(file.text(), target_rate / constant);
        let scaled = SourceFile::new(file.name().to_string(), text);
        Ok((fountain(&scaled, &overrides)?, None))
    } else {
        Ok((plain, None))
    }
}

/// Steps `sim` until 98% of `n` is live or `max_warmup` steps ran; the
/// steps run and the live count.
fn fill(sim: &mut Simulation, n: u32, dt: f32, max_warmup: u32) -> Result<(u32, u32), String> {
    let e = |e: RuntimeError| e.to_string();
    let (mut warmup, mut live) = (0, 0);
    while warmup < max_warmup {
        sim.step(dt).map_err(e)?;
        warmup += 1;
        if warmup % 30 == 0 || warmup == max_warmup {
            live = sim.finish().map_err(e)?.last().map_or(0, |s| s.live);
            if live as f64 >= 0.98 * n as f64 {
                break;
            }
        }
    }
    Ok((warmup, live))
}

/// One step to completion, after waiting for the last.
fn time_step(sim: &mut Simulation, dt: f32) -> Result<Duration, String> {
    let e = |e: RuntimeError| e.to_string();
    sim.finish().map_err(e)?;
    let t = Instant::now();
    sim.step(dt).map_err(e)?;
    sim.finish().map_err(e)?;
    Ok(t.elapsed())
}

/// The sort table: at each size, the sort alone in each of `modes` on as
/// many random keys, beside one step of `file`'s effect with its sort
/// removed at that capacity (filled as the frame table fills it), in
/// `batches` interleaved batches.
pub fn sort_table(
    gpu: &Gpu,
    file: &SourceFile,
    sizes: &[u32],
    modes: &[crate::sort::Mode],
    batches: u32,
    (fill_seconds, max_warmup): (f32, u32),
) -> Result<Vec<SortRow>, String> {
    let e = |e: RuntimeError| e.to_string();
    if batches == 0 {
        return Err("the sort table needs at least one batch".into());
    }
    let unsorted = SourceFile::new(file.name().to_string(), with_sort(file.text(), None)?);
    let mut rows = Vec::new();
    for &n in sizes {
        let (compiled, rate) = filling(&unsorted, n, fill_seconds)?;
        let dt = compiled.desc.time_step;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        if let Some(r) = rate {
            sim.set_param("rate", &[r]).map_err(e)?;
        }
        fill(&mut sim, n, dt, max_warmup)?;
        let mut sorts = modes
            .iter()
            .map(|&m| SortBench::new(gpu, n, m))
            .collect::<Result<Vec<_>, String>>()?;
        let mut sort_t = vec![Vec::new(); sorts.len()];
        let mut sim_t = Vec::new();
        for _ in 0..batches {
            for (s, t) in sorts.iter_mut().zip(&mut sort_t) {
                t.push(s.batch()?);
            }
            sim_t.push(time_step(&mut sim, dt)?);
        }
        let live = sim.finish().map_err(e)?.last().map_or(0, |s| s.live);
        let simulate_ms = Spread::ms(sim_t)?;
        for (s, t) in sorts.iter().zip(sort_t) {
            rows.push(SortRow {
                particles: n,
                mode: mode_name(s.mode),
                passes: crate::sort::pass_count(crate::sort::padded(n)),
                passes_per_frame: s.passes_per_frame,
                frames_per_cycle: s.cycle,
                dispatches: s.dispatches,
                fused: s.sort.local() != crate::sort::UNFUSED,
                sort_ms: Spread::of(t)?,
                simulate_ms,
                live,
            });
        }
    }
    Ok(rows)
}

/// One fountain particle as the GPU lays it out (two vec4 lanes).
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
pub struct CpuParticle {
    pub position: glam::Vec3,
    pub age: f32,
    pub velocity: glam::Vec3,
    /// 0 for a dead slot.
    pub lifetime: f32,
}

/// One step of `pipelines/fountain.ron`'s update on the CPU, the
/// arithmetic of its generated WGSL: gravity, drag 0.1, the ground plane
/// (restitution 0.3, friction 0.2), semi-implicit Euler, kill by age.
pub fn fountain_cpu_step(p: &mut CpuParticle, gravity: glam::Vec3, dt: f32) {
    // `!(lifetime > 0)`, as the WGSL: NaN is dead too.
    if p.lifetime.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        p.lifetime = 0.0;
        return;
    }
    let mut velocity = p.velocity + gravity * dt;
    velocity *= (-0.1 * dt).exp();
    let mut position = p.position;
    let pred = position + velocity * dt;
    if pred.y < 0.0 {
        let depth = -pred.y;
        let mut q = pred;
        let mut v = velocity;
        if velocity.y < 0.0 {
            v *= 0.8;
            v.y = -0.3 * velocity.y;
        }
        q.y += depth * 1.3;
        velocity = v;
        position = q - v * dt;
    }
    position += velocity * dt;
    let age = p.age + dt;
    if age > p.lifetime {
        p.lifetime = 0.0;
        return;
    }
    *p = CpuParticle {
        position,
        age,
        velocity,
        lifetime: p.lifetime,
    };
}

/// `steps` fountain updates of every particle, on rayon's threads.
pub fn fountain_cpu(particles: &mut [CpuParticle], gravity: glam::Vec3, dt: f32, steps: u32) {
    use rayon::prelude::*;
    particles.par_iter_mut().with_min_len(4096).for_each(|p| {
        for _ in 0..steps {
            fountain_cpu_step(p, gravity, dt);
        }
    });
}

/// The fountain's state after filling every slot (births in one step, then
/// one step without births), and the simulation.
fn filled_fountain(
    gpu: &Gpu,
    file: &SourceFile,
    n: u32,
) -> Result<(Simulation, crate::Compiled), String> {
    let e = |e: RuntimeError| e.to_string();
    let compiled = fountain(
        file,
        &Overrides {
            capacity: Some(n),
            ..Default::default()
        },
    )?;
    check_mirrors_fountain(&compiled, n)?;
    let dt = compiled.desc.time_step;
    let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
    sim.set_param("rate", &[n as f32 / dt]).map_err(e)?;
    sim.step(dt).map_err(e)?;
    sim.set_param("rate", &[0.0]).map_err(e)?;
    sim.step(dt).map_err(e)?;
    sim.finish().map_err(e)?;
    Ok((sim, compiled))
}

fn read_particles(gpu: &Gpu, sim: &Simulation, n: u32) -> Result<Vec<CpuParticle>, String> {
    let words = read(gpu, sim.state_buffer(), n as u64 * 32)?;
    Ok(bytemuck::pod_collect_to_vec::<f32, CpuParticle>(&words))
}

/// The fountain's gravity parameter as the effect declares it.
const GRAVITY: glam::Vec3 = glam::Vec3::new(0.0, -9.81, 0.0);

/// Largest relative difference between the CPU loop and the generated GPU
/// update after `steps` steps from the same filled state of `n` particles
/// (slots dead on both sides are skipped: the GPU leaves their other lanes).
pub fn cpu_matches_gpu(gpu: &Gpu, file: &SourceFile, n: u32, steps: u32) -> Result<f32, String> {
    let (mut sim, compiled) = filled_fountain(gpu, file, n)?;
    let mut cpu = read_particles(gpu, &sim, n)?;
    fountain_cpu(&mut cpu, GRAVITY, compiled.desc.time_step, steps);
    time_updates(gpu, &mut sim, steps).map_err(|e| e.to_string())?;
    let ours = read_particles(gpu, &sim, n)?;
    let rel = |a: f32, b: f32| (a - b).abs() / a.abs().max(1.0);
    Ok(ours
        .iter()
        .zip(&cpu)
        .filter(|(g, c)| g.lifetime > 0.0 || c.lifetime > 0.0)
        .map(|(g, c)| {
            let (g, c): (&[f32; 8], &[f32; 8]) = (bytemuck::cast_ref(g), bytemuck::cast_ref(c));
            g.iter()
                .zip(c)
                .map(|(a, b)| rel(*a, *b))
                .fold(0.0, f32::max)
        })
        .fold(0.0, f32::max))
}

/// One row of the CPU baseline (`"cpu_baseline"` in the JSON).
#[derive(Clone, Debug, serde::Serialize)]
pub struct CpuRow {
    pub particles: u32,
    /// Updates per second, median of the batches (spread: min-max).
    pub cpu_updates_per_s: Spread,
    pub gpu_updates_per_s: Spread,
    /// rayon's threads.
    pub threads: usize,
    /// Largest relative difference of the two after the first batch's steps.
    pub max_difference: f32,
}

/// The fountain's update as a multi-threaded CPU loop (glam + rayon) beside
/// the generated GPU update, same particles and steps, interleaved batches.
pub fn cpu_baseline(
    gpu: &Gpu,
    file: &SourceFile,
    sizes: &[u32],
    steps: u32,
    batches: u32,
) -> Result<Vec<CpuRow>, String> {
    if batches == 0 || steps == 0 {
        return Err("the CPU baseline needs at least one batch of at least one step".into());
    }
    let mut rows = Vec::new();
    for &n in sizes {
        let max_difference = cpu_matches_gpu(gpu, file, n, steps)?;
        let (mut sim, compiled) = filled_fountain(gpu, file, n)?;
        let dt = compiled.desc.time_step;
        let mut cpu = read_particles(gpu, &sim, n)?;
        let (mut cpu_t, mut gpu_t) = (Vec::new(), Vec::new());
        let rate = |d: Duration| n as f64 * steps as f64 / d.as_secs_f64();
        for _ in 0..batches {
            let t = Instant::now();
            fountain_cpu(&mut cpu, GRAVITY, dt, steps);
            cpu_t.push(rate(t.elapsed()));
            gpu_t.push(rate(
                time_updates(gpu, &mut sim, steps).map_err(|e| e.to_string())?,
            ));
        }
        rows.push(CpuRow {
            particles: n,
            cpu_updates_per_s: Spread::of(cpu_t)?,
            gpu_updates_per_s: Spread::of(gpu_t)?,
            threads: rayon::current_num_threads(),
            max_difference,
        });
    }
    Ok(rows)
}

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

#[cfg(test)]
mod tests {
    use super::scale_constant_rates;

    #[test]
    fn constant_rates_are_scaled_and_the_rest_kept() {
        let text = "Spawn(rate: 30000.0, shape: Box)\n rate: Param(\"rate\")";
        assert_eq!(
            scale_constant_rates(text, 2.0),
            "Spawn(rate: 60000.0, shape: Box)\n rate: Param(\"rate\")"
        );
    }
}
