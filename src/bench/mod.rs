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

const HANDWRITTEN: &str = include_str!("../../benches/fountain_handwritten.wgsl");
/// The effect the hand-written kernel mirrors.
const REFERENCE: &str = include_str!("../../pipelines/fountain.ron");

/// One row of the throughput table.
#[derive(Clone, Debug)]
pub struct Throughput {
    /// The capacity, every slot filled before timing.
    pub particles: u32,
    /// Bytes each update reads plus writes per particle.
    pub bytes_per_update: u32,
    /// Particle updates per second.
    pub generated: f64,
    /// The hand-written kernel's particle updates per second.
    pub handwritten: f64,
    /// A copy of the same bytes, in particles per second.
    pub copy: f64,
    /// Largest difference between the two kernels' outputs.
    pub max_difference: f32,
    /// Generated / hand-written per batch (the two run back to back in
    /// each batch): median and spread, which says whether a gap is more
    /// than a shared machine's noise.
    pub ratio: Spread,
}

/// One row of the allocator comparison.
#[derive(Clone, Debug)]
pub struct FrameCost {
    /// `CpuHeap` or `GpuFreeList`.
    pub allocator: &'static str,
    /// The `rate` parameter the frames ran at.
    pub births_per_second: f32,
    /// The effect's capacity.
    pub capacity: u32,
    /// Live particles after the timed frames.
    pub live: u32,
    /// Wall-clock milliseconds per step, the readbacks waited for at the
    /// end.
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
    /// The middle figure (the upper of the two middle ones for an even
    /// count).
    pub median: f64,
    /// The smallest figure.
    pub min: f64,
    /// The largest figure.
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

/// The one system of `c`, for a table that measures one system's passes
/// (`table` names it in the message); an effect of several is refused,
/// naming them.
pub fn one_system<'a>(
    c: &'a crate::Compiled,
    table: &str,
) -> Result<&'a crate::codegen::CompiledSystem, String> {
    match c.systems.as_slice() {
        [one] => Ok(one),
        many => Err(format!(
            "the {table} measures one system, and effect `{}` has {} ({}); give it an effect \
             written in the one-system form",
            c.name,
            many.len(),
            many.iter().map(|s| s.name()).collect::<Vec<_>>().join(", ")
        )),
    }
}

/// The one running system of `sim` (see [`one_system`]).
pub fn one_running<'a>(
    sim: &'a mut Simulation,
    table: &str,
) -> Result<&'a mut crate::runtime::RunningSystem, String> {
    one_system(sim.compiled(), table)?;
    sim.systems_mut()
        .first_mut()
        .ok_or_else(|| format!("the {table} found no system"))
}

/// The update pass's WGSL without its first line (which names the effect).
fn update_body(c: &crate::Compiled) -> Option<&str> {
    let wgsl = &one_system(c, "throughput table").ok()?.pass("update")?.wgsl;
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
            compiled.name
        )),
    }
}

/// Throughput at each size; `steps` updates per timed batch, `batches`
/// batches. Blocks: every batch is submitted and waited for.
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
        let dt = compiled.time_step;
        let stride = one_system(&compiled, "throughput table")?
            .desc
            .particle
            .stride as u64;
        let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
        // Fill every slot in the first step, then stop births.
        sim.set_param("rate", &[n as f32 / dt]).map_err(e)?;
        sim.step(dt).map_err(e)?;
        sim.set_param("rate", &[0.0]).map_err(e)?;
        sim.step(dt).map_err(e)?;
        sim.finish().map_err(e)?;

        let hand = Handwritten::new(gpu, n as u64 * stride)?;
        let sys = one_running(&mut sim, "throughput table")?;
        let max_difference = hand.check(gpu, sys, n, dt)?;

        // Interleaved, so a slow spell of a shared machine hits all three.
        let (mut gen_times, mut hand_times, mut copy_times) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..batches {
            gen_times.push(time_updates(gpu, sys, steps).map_err(e)?);
            hand_times.push(hand.time(gpu, n, dt, steps)?);
            copy_times.push(hand.time_copy(gpu, steps)?);
        }
        let ratio = Spread::of(
            gen_times
                .iter()
                .zip(&hand_times)
                .map(|(g, h)| h.as_secs_f64() / g.as_secs_f64())
                .collect(),
        )?;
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
            ratio,
        });
    }
    Ok(rows)
}

/// Milliseconds per whole frame (births, update, readbacks) in steady state,
/// for each allocator. Blocks (the blocking `Simulation::step`).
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
        let dt = compiled.time_step;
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
        sim.finish().map_err(e)?;
        let live = sim.live() as u32;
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
    /// The kernel (validated by naga like every module handed to wgpu) and
    /// its buffers of `bytes` each.
    fn new(gpu: &Gpu, bytes: u64) -> Result<Self, String> {
        let d = &gpu.device();
        let validated = crate::codegen::validate::parse_and_validate(
            HANDWRITTEN,
            "benches/fountain_handwritten.wgsl",
            naga::valid::Capabilities::default(),
        )
        .map_err(|e| e.message)?;
        let module = crate::runtime::pipelines::shader_module(
            gpu,
            "hand-written fountain",
            &validated.module,
        );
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
        Ok(Handwritten {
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
        })
    }

    fn write_frame(&self, gpu: &Gpu, n: u32, dt: f32) {
        let mut f = [0u8; 32];
        f[0..12].copy_from_slice(bytemuck::cast_slice(&[0.0f32, -9.81, 0.0]));
        f[12..16].copy_from_slice(&dt.to_le_bytes());
        f[16..20].copy_from_slice(&n.to_le_bytes());
        gpu.queue().write_buffer(&self.frame, 0, &f);
    }

    fn group(&self, gpu: &Gpu, src: &wgpu::Buffer, dst: &wgpu::Buffer) -> wgpu::BindGroup {
        gpu.device().create_bind_group(&wgpu::BindGroupDescriptor {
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
    fn check(
        &self,
        gpu: &Gpu,
        sim: &mut crate::runtime::RunningSystem,
        n: u32,
        dt: f32,
    ) -> Result<f32, String> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(sim.state_buffer(), 0, &self.a, 0, self.bytes);
        gpu.queue().submit([enc.finish()]);
        self.write_frame(gpu, n, dt);
        let group = self.group(gpu, &self.a, &self.b);
        let max = gpu.device().limits().max_compute_workgroups_per_dimension;
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            self.dispatch(&mut pass, &group, n, max);
        }
        gpu.queue().submit([enc.finish()]);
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
        let max = gpu.device().limits().max_compute_workgroups_per_dimension;
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            for k in 0..steps {
                self.dispatch(&mut pass, if k % 2 == 0 { &ab } else { &ba }, n, max);
            }
        }
        submit_timed(gpu, enc)
    }

    fn time_copy(&self, gpu: &Gpu, steps: u32) -> Result<Duration, String> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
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

/// The generated kernel: a system's per-particle passes run `steps` times
/// over its live range in one submission, without births or readbacks (no
/// step may be in flight: `Simulation::finish` first); the wall time from
/// submit to completion.
pub fn time_updates(
    gpu: &Gpu,
    sys: &mut crate::runtime::RunningSystem,
    steps: u32,
) -> Result<Duration, RuntimeError> {
    let commands = sys.encode_updates(steps)?;
    gpu.wait()?;
    let start = Instant::now();
    gpu.queue().submit([commands]);
    gpu.wait()?;
    Ok(start.elapsed())
}

fn submit_timed(gpu: &Gpu, enc: wgpu::CommandEncoder) -> Result<Duration, String> {
    gpu.wait().map_err(|e| e.to_string())?;
    let start = Instant::now();
    gpu.queue().submit([enc.finish()]);
    gpu.wait().map_err(|e| e.to_string())?;
    Ok(start.elapsed())
}

/// `bytes` of `src` as floats, through the runtime's one readback helper
/// (waits).
fn read(gpu: &Gpu, src: &wgpu::Buffer, bytes: u64) -> Result<Vec<f32>, String> {
    let mut rb = crate::runtime::readback::read_buffer(gpu, "bench readback", src, 0, bytes, |b| {
        bytemuck::pod_collect_to_vec::<u8, f32>(b)
    });
    crate::runtime::blocking::wait(gpu, &mut rb).map_err(|e| e.to_string())
}

/// One row of the frame table: an effect at a capacity, drawn by one path.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FrameRow {
    /// The effect's name.
    pub effect: String,
    /// The capacity (the table's size).
    pub particles: u32,
    /// Live particles when the frames were timed.
    pub live: u32,
    /// The picture's width in pixels.
    pub width: u32,
    /// The picture's height in pixels.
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
    /// The same frame drawn into an app's target instead
    /// ([`crate::render::EffectRenderer`]: the app's pass, its clear and
    /// the quads, then the compute paths over its depth; the colliders
    /// drawn, no tone map), step then draw, to completion.
    pub app_ms: f64,
    /// The whole frames' median and spread.
    pub total_spread: Spread,
    /// A plain copy of the effect's particle state buffer (capacity x
    /// stride bytes), the yardstick.
    pub copy_ms: f64,
    /// Steps of warm-up before timing.
    pub warmup_steps: u32,
}

/// One effect for the frame table: its file, and the camera it is drawn
/// with (eye, target).
pub struct FrameEffect<'a> {
    /// The effect file.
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
/// reaches 98% of the capacity and births run again after the first deaths
/// (a steady state), or `max_warmup` steps have run.
/// The draw paths tried are those of `paths` the effect has (`quads`
/// always, `splat` for additive effects, `tiles` for ordered alpha ones;
/// `Auto` is the one `run` chooses). Blocks: every timed part is waited
/// for.
#[allow(clippy::too_many_arguments)]
pub fn frames(
    gpu: &Gpu,
    fx: &FrameEffect<'_>,
    sizes: &[u32],
    (width, height): (u32, u32),
    fill_seconds: f32,
    max_warmup: u32,
    frames: u32,
    paths: &[crate::render::DrawPaths],
) -> Result<Vec<FrameRow>, String> {
    use crate::render::{Camera, RenderOptions, Renderer};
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
        let has_rate_param = plain.params.iter().any(|p| p.name == "rate");
        let constant: f64 = plain
            .systems
            .iter()
            .flat_map(|s| &s.desc.emitters)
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
        let dt = compiled.time_step;
        let blend = compiled
            .systems
            .iter()
            .filter_map(|s| s.ir.render.as_ref())
            .map(|r| format!("{:?}", r.blend))
            .collect::<Vec<_>>();
        let blend = if blend.is_empty() {
            "None".to_string()
        } else {
            blend.join("+")
        };
        let capacity = compiled.capacity();
        for asked in paths {
            // `Auto`: the path `run` would choose; a path a system lacks
            // is skipped. The tiles are named with their form.
            if compiled
                .systems
                .iter()
                .any(|s| asked.all.resolve(s).is_err())
            {
                continue;
            }
            let form = asked.tile_form.resolve(gpu);
            let path = compiled
                .systems
                .iter()
                .filter_map(|s| s.ir.render.as_ref().map(|_| asked.all.resolve(s)))
                .filter_map(Result::ok)
                .map(|p| match p {
                    crate::render::DrawPath::Tiles => format!("tiles/{}", form.name()),
                    p => p.name().to_string(),
                })
                .collect::<Vec<_>>()
                .join("+");
            let mut sim = Simulation::new(gpu, &compiled).map_err(e)?;
            if has_rate_param {
                sim.set_param("rate", &[target_rate as f32]).map_err(e)?;
            }
            let mut warmup = 0;
            let mut live = 0;
            while warmup < max_warmup {
                sim.step(dt).map_err(e)?;
                warmup += 1;
                if warmup % 30 == 0 || live as f64 >= 0.98 * capacity as f64 {
                    sim.finish().map_err(e)?;
                    live = sim.live();
                    let totals = sim.totals();
                    let last = totals.last().copied().unwrap_or_default();
                    if sort::steady(&last, capacity.min(u32::MAX as u64) as u32) {
                        break;
                    }
                }
            }
            let options = RenderOptions {
                width,
                height,
                ..Default::default()
            };
            let mut renderer =
                Renderer::with_path(gpu, &compiled, options, asked.clone()).map_err(r)?;
            let aspect = width as f32 / height as f32;
            let camera = match fx.view {
                Some((eye, target)) => Camera::look_at(eye, target, aspect),
                None => Camera::framing(&crate::scene::scene_bounds(compiled.irs()), aspect),
            };
            let mut app =
                AppFrame::new(gpu, &compiled, (width, height), asked.clone()).map_err(r)?;
            let matrices = crate::render::CameraMatrices::of(&camera);
            // One untimed frame of each (pipelines, first use).
            renderer.draw(&mut sim, &camera).map_err(r)?;
            renderer.wait().map_err(r)?;
            app.frame(gpu, &sim, &matrices).map_err(r)?;
            renderer.wait().map_err(r)?;
            // Each sorted system's sort alone, as in the sort table.
            let mut sorters = Vec::new();
            for s in &compiled.systems {
                if let Some(mode) = crate::runtime::schedule::sort_mode(&s.desc) {
                    sorters.push(SortBench::new(gpu, s.desc.capacity, mode)?);
                }
            }
            let mut sort_t = Vec::new();
            let (mut sim_t, mut draw_t, mut total_t) = (Vec::new(), Vec::new(), Vec::new());
            let mut app_t = Vec::new();
            for _ in 0..frames {
                if !sorters.is_empty() {
                    let mut sum = 0.0;
                    for s in &mut sorters {
                        sum += s.batch()?;
                    }
                    sort_t.push(sum);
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
                // The same into the app's frame.
                let t = Instant::now();
                sim.step(dt).map_err(e)?;
                app.frame(gpu, &sim, &matrices).map_err(r)?;
                sim.finish().map_err(e)?;
                renderer.wait().map_err(r)?;
                app_t.push(t.elapsed());
            }
            sim.finish().map_err(e)?;
            live = sim.live();
            let copy = time_state_copy(gpu, &sim, frames)?;
            let ms = |v: Vec<Duration>| median(v).map(|d| d.as_secs_f64() * 1e3);
            rows.push(FrameRow {
                effect: compiled.name.clone(),
                particles: n,
                live: live.min(u32::MAX as u64) as u32,
                width,
                height,
                blend: blend.clone(),
                path,
                simulate_ms: ms(sim_t)?,
                sort_ms: if sort_t.is_empty() {
                    0.0
                } else {
                    Spread::of(sort_t)?.median
                },
                draw_ms: ms(draw_t)?,
                total_ms: ms(total_t.clone())?,
                app_ms: ms(app_t)?,
                total_spread: Spread::ms(total_t)?,
                copy_ms: copy.as_secs_f64() * 1e3,
                warmup_steps: warmup,
            });
        }
    }
    Ok(rows)
}

/// An app's frame for the frame table: its own HDR colour target and
/// depth texture, its clear, and the effect drawn into them by
/// `EffectRenderer` (colliders included, as the renderer draws them).
struct AppFrame {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    effect: crate::render::EffectRenderer,
}

impl AppFrame {
    fn new(
        gpu: &Gpu,
        compiled: &crate::Compiled,
        size: (u32, u32),
        paths: crate::render::DrawPaths,
    ) -> Result<AppFrame, crate::render::RenderError> {
        let texture =
            |label, format, usage| crate::render::post::texture(gpu, label, size, format, usage);
        use wgpu::TextureUsages as U;
        let format = crate::render::post::HDR_FORMAT;
        let color = texture("bench app colour", format, U::RENDER_ATTACHMENT);
        let depth_texture = texture(
            "bench app depth",
            wgpu::TextureFormat::Depth32Float,
            U::RENDER_ATTACHMENT | U::COPY_SRC,
        );
        let target = crate::render::AppTarget {
            size,
            color: format,
            depth: Some(&depth_texture),
            reversed_depth: false,
        };
        let options = crate::render::EmbedOptions {
            paths,
            colliders: true,
        };
        let effect = crate::render::EffectRenderer::new(gpu, compiled, target, &options)?;
        Ok(AppFrame {
            color: color.create_view(&Default::default()),
            depth: depth_texture.create_view(&Default::default()),
            effect,
        })
    }

    /// The app's frame, submitted (not waited for).
    fn frame(
        &mut self,
        gpu: &Gpu,
        sim: &Simulation,
        camera: &crate::render::CameraMatrices,
    ) -> Result<(), crate::render::RenderError> {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        {
            let mut pass = crate::render::draw_path::cleared_pass(
                &mut enc,
                "bench app pass",
                &self.color,
                [0.0; 3],
                &self.depth,
            );
            self.effect.draw(&mut pass, sim, camera)?;
        }
        self.effect
            .composite(&mut enc, sim, camera, &self.color, &self.depth)?;
        gpu.queue().submit([enc.finish()]);
        Ok(())
    }
}

/// The median time of a plain copy of every system's state buffer (the
/// whole capacity of each), all in one submission.
fn time_state_copy(gpu: &Gpu, sim: &Simulation, times: u32) -> Result<Duration, String> {
    let dsts: Vec<(wgpu::Buffer, u64)> = sim
        .systems()
        .iter()
        .map(|s| {
            let bytes = s.desc().particle.stride as u64 * s.desc().capacity as u64;
            let dst = gpu.device().create_buffer(&wgpu::BufferDescriptor {
                label: Some("bench copy"),
                size: bytes,
                usage: wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            (dst, bytes)
        })
        .collect();
    let mut v = Vec::new();
    for _ in 0..times.max(1) {
        let mut enc = gpu.device().create_command_encoder(&Default::default());
        for (s, (dst, bytes)) in sim.systems().iter().zip(&dsts) {
            enc.copy_buffer_to_buffer(s.state_buffer(), 0, dst, 0, *bytes);
        }
        v.push(submit_timed(gpu, enc)?);
    }
    median(v)
}

mod compile;
mod cpu;
pub mod events;
pub mod neighbors;
mod paper;
mod passes;
mod sort;

pub use compile::*;
pub use cpu::*;
pub use events::{EventRow, table as events_table};
pub use neighbors::{NeighborRow, table as neighbors_table};
pub use paper::*;
pub use passes::*;
pub use sort::*;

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
