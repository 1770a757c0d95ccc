//! The sort network on the GPU: keys and order buffers for a capacity, and
//! the dispatches of a frame's part of the network ([`crate::sort`] decides
//! which; this only records them).
//!
//! Per frame, with the frame's occupied range:
//!
//! 1. [`GpuSort::begin`]: adapts the cursor to the range and, when the
//!    network's size changed, resets the order buffer's new positions to
//!    the identity;
//! 2. the key pass (the effect's, not here): for every position
//!    `i < frame.size`, `slot = order[i]`, `keys[i] = sort_key(key of slot)`
//!    or `DEAD_KEY` when `slot >= range` or the slot is dead;
//! 3. [`GpuSort::encode_passes`]: the frame's dispatches.
//!
//! [`GpuSort::encode`] is 1 and 3 for keys written some other way (tests,
//! benchmarks). Each dispatch reads its parameters from one uniform buffer
//! at a dynamic offset; entries are appended, never rewritten while in use,
//! so several frames may be encoded before one submission.
//!
//! Measured on lavapipe (llvmpipe, Mesa 22.3.6, 2 shared cores, load ~5;
//! `cargo bench --bench sort`), ms per frame, fused / unfused:
//!
//! | keys | full           | amortised, P = 4 |
//! |------|----------------|------------------|
//! | 2^16 | 80-106 / 38-45 | 2.9-3.9 / 1.2-1.8 |
//! | 2^18 | 418-629 / 156-255 | 6.4-19 / 2.3-4.6 |
//! | 2^20 | 1030-3300 / 600-980 | 26-79 / 15-25 |
//!
//! On a CPU adapter a pass in workgroup memory costs more than a global
//! pass (caches already make a global pass cheap), so [`GpuSort::new`]
//! fuses only on GPUs.

use std::collections::HashMap;

use super::{Gpu, RuntimeError};
use crate::codegen::registry::Resource;
use crate::codegen::sort::{self as shader, SortModule};
use crate::sort::{Cursor, Dispatch, Frame, Mode, UNFUSED, padded, pass_at};

/// One `SortPass` uniform (see `shaders/sort.wgsl`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct Params {
    p: u32,
    k: u32,
    n: u32,
    stride: u32,
    count: u32,
    first: u32,
    descending: u32,
    pad: u32,
}

impl Params {
    fn new(n: u32) -> Params {
        Params {
            p: 0,
            k: 0,
            n,
            stride: 1,
            count: 0,
            first: 0,
            descending: 0,
            pad: 0,
        }
    }
}

/// Uniform entries kept at once.
const TABLE: u64 = 4096;

/// The sort's buffers and pipelines for up to `capacity` keys.
pub struct GpuSort {
    gpu: Gpu,
    capacity: u32,
    shader: SortModule,
    keys: wgpu::Buffer,
    order: wgpu::Buffer,
    params: wgpu::Buffer,
    in_order: wgpu::Buffer,
    readback: wgpu::Buffer,
    group: wgpu::BindGroup,
    global: wgpu::ComputePipeline,
    local: wgpu::ComputePipeline,
    init: wgpu::ComputePipeline,
    count: wgpu::ComputePipeline,
    encode_keys: wgpu::ComputePipeline,
    entry_size: u64,
    entries: HashMap<Params, u32>,
    /// Elements per fused workgroup, or [`UNFUSED`].
    fusion: u32,
}

impl GpuSort {
    /// Buffers for the network of `capacity` keys (padded to a power of
    /// two); passes fused in workgroup memory except on CPU adapters
    /// (lavapipe), where global passes are faster.
    pub fn new(gpu: &Gpu, capacity: u32) -> Result<GpuSort, RuntimeError> {
        GpuSort::with_fusion(gpu, capacity, !gpu.is_cpu())
    }

    /// As [`GpuSort::new`], choosing whether to fuse.
    pub fn with_fusion(gpu: &Gpu, capacity: u32, fuse: bool) -> Result<GpuSort, RuntimeError> {
        let shader = shader::module().map_err(|d| RuntimeError::Gpu(d.message.clone()))?;
        let device = &gpu.device;
        let limits = device.limits();
        let cap = padded(capacity.max(2));
        let bytes = cap as u64 * 4;
        let groups = cap.div_ceil(shader.workgroup);
        if bytes > limits.max_storage_buffer_binding_size
            || groups > limits.max_compute_workgroups_per_dimension
        {
            return Err(RuntimeError::Limit(format!(
                "the sort of {cap} keys needs {bytes} bytes per buffer and {groups} workgroups; \
                 this device allows {} and {}",
                limits.max_storage_buffer_binding_size, limits.max_compute_workgroups_per_dimension
            )));
        }
        let storage = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let keys = storage("sort keys", bytes);
        let order = storage("sort order", bytes);
        let in_order = storage("sort in-order count", 4);
        let align = limits.min_uniform_buffer_offset_alignment as u64;
        let entry_size = (shader.params_size as u64).div_ceil(align) * align;
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sort passes"),
            size: entry_size * TABLE,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("sort readback"),
            size: bytes * 2,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let storage_entry = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: false },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let (b_keys, b_order, b_params, b_in_order) = (
            shader::binding(Resource::SortKeys),
            shader::binding(Resource::SortOrder),
            shader::binding(Resource::SortPass),
            shader::binding(Resource::SortInOrder),
        );
        let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("sort"),
            entries: &[
                storage_entry(b_keys),
                storage_entry(b_order),
                wgpu::BindGroupLayoutEntry {
                    binding: b_params,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: true,
                        min_binding_size: wgpu::BufferSize::new(shader.params_size as u64),
                    },
                    count: None,
                },
                storage_entry(b_in_order),
            ],
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("sort"),
            layout: &bgl,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: b_keys,
                    resource: keys.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: b_order,
                    resource: order.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: b_params,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &params,
                        offset: 0,
                        size: wgpu::BufferSize::new(shader.params_size as u64),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: b_in_order,
                    resource: in_order.as_entire_binding(),
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("sort"),
            bind_group_layouts: &[Some(&bgl)],
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sort"),
            source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(
                shader.validated.module.clone(),
            )),
        });
        let pipeline_with = |entry: &str, zero_workgroup: bool| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    zero_initialize_workgroup_memory: zero_workgroup,
                    ..Default::default()
                },
                cache: None,
            })
        };
        let pipeline = |entry: &str| pipeline_with(entry, true);
        let mut sort = GpuSort {
            gpu: gpu.clone(),
            capacity: cap,
            global: pipeline(shader::GLOBAL),
            // Every element of its workgroup arrays is written before it is
            // read, so the zeroing WGSL asks for is skipped.
            local: pipeline_with(shader::LOCAL, false),
            init: pipeline(shader::INIT),
            count: pipeline(shader::SORTEDNESS),
            encode_keys: pipeline(shader::ENCODE_KEYS),
            shader,
            keys,
            order,
            params,
            in_order,
            readback,
            group,
            entry_size,
            entries: HashMap::new(),
            fusion: UNFUSED,
        };
        gpu.check()?;
        if fuse {
            sort.fusion = sort.shader.local;
        }
        Ok(sort)
    }

    /// The network's largest size: the capacity padded to a power of two.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// Elements per workgroup of the fused dispatches, or [`UNFUSED`]: the
    /// `local` argument of [`Cursor::frame`] for this sort.
    pub fn local(&self) -> u32 {
        self.fusion
    }

    /// `keys[i]`: the sort key at position `i` (the key pass writes it).
    pub fn keys(&self) -> &wgpu::Buffer {
        &self.keys
    }

    /// `order[i]`: the slot at position `i`, 0 drawn first.
    pub fn order(&self) -> &wgpu::Buffer {
        &self.order
    }

    /// The byte offset of a uniform entry, appending it if new.
    fn entry(&mut self, params: Params) -> u32 {
        if let Some(&i) = self.entries.get(&params) {
            return i * self.entry_size as u32;
        }
        if self.entries.len() as u64 >= TABLE {
            // Only reachable after thousands of distinct sizes and modes;
            // entries of earlier submissions are no longer in use.
            self.entries.clear();
        }
        let i = self.entries.len() as u32;
        self.entries.insert(params, i);
        self.gpu.queue.write_buffer(
            &self.params,
            i as u64 * self.entry_size,
            bytemuck::bytes_of(&params),
        );
        i * self.entry_size as u32
    }

    /// Step 1 of a frame: the cursor's plan for `range`, and the order's new
    /// positions reset to the identity when the network's size changed.
    pub fn begin(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        range: u32,
        mode: Mode,
        cursor: &mut Cursor,
    ) -> Result<Frame, RuntimeError> {
        if padded(range) > self.capacity {
            return Err(RuntimeError::Limit(format!(
                "a sort range of {range} exceeds the sort's capacity of {}",
                self.capacity
            )));
        }
        let frame = cursor.frame(range, mode, self.fusion);
        self.encode_reset(encoder, frame.resize.reset(frame.size));
        Ok(frame)
    }

    /// Sets positions `reset` of the order to the identity.
    pub fn encode_reset(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        reset: std::ops::Range<u32>,
    ) {
        let reset = reset.start..reset.end.min(self.capacity);
        if reset.is_empty() {
            return;
        }
        let offset = self.entry(Params {
            first: reset.start,
            ..Params::new(reset.end)
        });
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.init);
        pass.set_bind_group(0, &self.group, &[offset]);
        pass.dispatch_workgroups(
            reset.len().div_ceil(self.shader.workgroup as usize) as u32,
            1,
            1,
        );
    }

    /// Step 3 of a frame: its dispatches, in one compute pass.
    pub fn encode_passes(&mut self, encoder: &mut wgpu::CommandEncoder, frame: &Frame) {
        let n = frame.size;
        let wg = self.shader.workgroup;
        let recorded: Vec<(bool, u32, u32)> = frame
            .dispatches
            .iter()
            .map(|d| match *d {
                Dispatch::Global { pass } => {
                    let ps = pass_at(pass);
                    let offset = self.entry(Params {
                        p: ps.p,
                        k: ps.k,
                        ..Params::new(n)
                    });
                    (false, offset, (n / 2).div_ceil(wg))
                }
                Dispatch::Local { count, stride, .. } => {
                    let first = d.local_first();
                    let offset = self.entry(Params {
                        p: first.p,
                        k: first.k,
                        stride,
                        count,
                        ..Params::new(n)
                    });
                    (true, offset, n / self.shader.local.min(n))
                }
            })
            .collect();
        if recorded.is_empty() {
            return;
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sort"),
            timestamp_writes: None,
        });
        for (local, offset, groups) in recorded {
            pass.set_pipeline(if local { &self.local } else { &self.global });
            pass.set_bind_group(0, &self.group, &[offset]);
            pass.dispatch_workgroups(groups, 1, 1);
        }
    }

    /// Steps 1 and 3 for keys already in place.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        range: u32,
        mode: Mode,
        cursor: &mut Cursor,
    ) -> Result<Frame, RuntimeError> {
        let frame = self.begin(encoder, range, mode, cursor)?;
        self.encode_passes(encoder, &frame);
        Ok(frame)
    }

    /// Turns positions `0..n` of the keys buffer, holding f32 bits, into
    /// sort keys with the shader's `sort_key` (tests, benchmarks).
    pub fn encode_keys(&mut self, encoder: &mut wgpu::CommandEncoder, n: u32, descending: bool) {
        let n = n.min(self.capacity);
        let offset = self.entry(Params {
            descending: descending.into(),
            ..Params::new(n)
        });
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.encode_keys);
        pass.set_bind_group(0, &self.group, &[offset]);
        pass.dispatch_workgroups(n.div_ceil(self.shader.workgroup), 1, 1);
    }

    /// Writes keys and slots at positions `0..keys.len()` (tests, benches).
    pub fn upload(&self, keys: &[u32], order: &[u32]) -> Result<(), RuntimeError> {
        if keys.len() != order.len() || keys.len() > self.capacity as usize {
            return Err(RuntimeError::Limit(format!(
                "{} keys and {} slots for a sort of {}",
                keys.len(),
                order.len(),
                self.capacity
            )));
        }
        self.gpu
            .queue
            .write_buffer(&self.keys, 0, bytemuck::cast_slice(keys));
        self.gpu
            .queue
            .write_buffer(&self.order, 0, bytemuck::cast_slice(order));
        Ok(())
    }

    /// Keys and slots at positions `0..n`, waiting for the GPU.
    pub fn read(&self, n: u32) -> Result<(Vec<u32>, Vec<u32>), RuntimeError> {
        let n = n.min(self.capacity) as u64;
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.keys, 0, &self.readback, 0, n * 4);
        encoder.copy_buffer_to_buffer(&self.order, 0, &self.readback, n * 4, n * 4);
        self.gpu.queue.submit([encoder.finish()]);
        let words = self.map_words(n * 8)?;
        let (k, o) = words.split_at(n as usize);
        Ok((k.to_vec(), o.to_vec()))
    }

    /// The fraction of adjacent positions `i, i + 1 < n` in order, counted
    /// on the GPU; blocks until it is read back.
    pub fn sortedness(&mut self, n: u32) -> Result<f64, RuntimeError> {
        let n = n.min(self.capacity);
        if n < 2 {
            return Ok(1.0);
        }
        let offset = self.entry(Params::new(n));
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&self.in_order, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.count);
            pass.set_bind_group(0, &self.group, &[offset]);
            pass.dispatch_workgroups(n.div_ceil(self.shader.workgroup), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&self.in_order, 0, &self.readback, 0, 4);
        self.gpu.queue.submit([encoder.finish()]);
        let words = self.map_words(4)?;
        Ok(words[0] as f64 / (n - 1) as f64)
    }

    fn map_words(&self, bytes: u64) -> Result<Vec<u32>, RuntimeError> {
        let slice = self.readback.slice(..bytes);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.gpu.wait()?;
        match rx.recv_timeout(std::time::Duration::from_secs(60)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(RuntimeError::Gpu(e.to_string())),
            Err(_) => return Err(RuntimeError::Gpu("the sort readback did not map".into())),
        }
        let words = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
            bytemuck::pod_collect_to_vec::<u8, u32>(&view)
        };
        self.readback.unmap();
        Ok(words)
    }

    /// Milliseconds per frame of `frames` frames of `mode` on keys already
    /// in place (each frame its own submission, as in a running effect).
    pub fn time_frames(
        &mut self,
        range: u32,
        mode: Mode,
        cursor: &mut Cursor,
        frames: u32,
    ) -> Result<f64, RuntimeError> {
        self.gpu.wait()?;
        let start = std::time::Instant::now();
        for _ in 0..frames {
            let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
            self.encode(&mut encoder, range, mode, cursor)?;
            self.gpu.queue.submit([encoder.finish()]);
        }
        self.gpu.wait()?;
        Ok(start.elapsed().as_secs_f64() * 1e3 / frames.max(1) as f64)
    }
}

/// One row of the sort's benchmark (`"sort"` in `snowdrift bench`'s JSON).
#[derive(Clone, Debug, PartialEq)]
pub struct SortTiming {
    pub particles: u32,
    /// `"full"` or `"amortised(P)"`.
    pub mode: String,
    /// Whether passes were fused in workgroup memory.
    pub fused: bool,
    /// Passes per frame, averaged over a cycle.
    pub passes: f64,
    /// Dispatches per frame, averaged over a cycle.
    pub dispatches: f64,
    /// Milliseconds per frame, averaged over the measured frames.
    pub sort_ms: f64,
}

/// Times the sort alone on `particles` random keys: a whole cycle of frames
/// in amortised mode (so every part of the network is in the average), at
/// least `min_frames` frames, after one cycle of warm-up.
pub fn measure(
    gpu: &Gpu,
    particles: u32,
    mode: Mode,
    min_frames: u32,
    fuse: bool,
) -> Result<SortTiming, RuntimeError> {
    let mut sort = GpuSort::with_fusion(gpu, particles, fuse)?;
    let n = padded(particles);
    let mut x = 0x1234_5678u32;
    let keys: Vec<u32> = (0..n)
        .map(|i| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            if i < particles {
                x >> 1
            } else {
                crate::sort::DEAD
            }
        })
        .collect();
    let slots: Vec<u32> = (0..n).collect();
    sort.upload(&keys, &slots)?;
    let mut cursor = Cursor::new();
    let cycle = match mode {
        Mode::Full => 1,
        Mode::Amortised { passes_per_frame } => {
            crate::sort::pass_count(n).div_ceil(passes_per_frame.max(1))
        }
    }
    .max(1);
    let mut plan = cursor;
    let (mut passes, mut dispatches) = (0usize, 0usize);
    for _ in 0..cycle {
        let f = plan.frame(particles, mode, sort.local());
        passes += f.passes.len();
        dispatches += f.dispatches.len();
    }
    let frames = min_frames.max(1).div_ceil(cycle) * cycle;
    sort.time_frames(particles, mode, &mut cursor, cycle)?;
    let sort_ms = sort.time_frames(particles, mode, &mut cursor, frames)?;
    Ok(SortTiming {
        particles,
        mode: match mode {
            Mode::Full => "full".into(),
            Mode::Amortised { passes_per_frame } => format!("amortised({passes_per_frame})"),
        },
        fused: fuse,
        passes: passes as f64 / cycle as f64,
        dispatches: dispatches as f64 / cycle as f64,
        sort_ms,
    })
}
