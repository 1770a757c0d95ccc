//! The sort network on the GPU: keys and order buffers for a capacity, and
//! the dispatches of a frame's part of the network ([`crate::sort`] decides
//! which; this only records them).
//!
//! Per frame, with the frame's occupied range:
//!
//! 1. [`GpuSort::begin`]: adapts the cursor to the range and, when the
//!    network's size changed, sets the order buffer's new positions to the
//!    identity (growth) or compacts it to the slots below the new size
//!    (shrink);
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

use super::readback::{Readback, staging_buffer};
use super::{Gpu, RuntimeError};
use crate::codegen::registry::Resource;
use crate::codegen::sort::{self as shader, SortModule};
use crate::sort::{Cursor, Dispatch, Frame, Mode, UNFUSED, padded, pass_at};

/// One `SortPass` uniform ([`crate::structs::SortPass`]).
use crate::structs::SortPass as Params;

/// A pass over positions `0..n` with nothing else set.
fn params(n: u32) -> Params {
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

/// Keys and slots by position, read back ([`GpuSort::request_read`]).
pub type SortReadback = Readback<(Vec<u32>, Vec<u32>)>;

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
    group: wgpu::BindGroup,
    global: wgpu::ComputePipeline,
    local: wgpu::ComputePipeline,
    init: wgpu::ComputePipeline,
    compact: wgpu::ComputePipeline,
    count: wgpu::ComputePipeline,
    encode_keys: wgpu::ComputePipeline,
    entry_size: u64,
    /// Entries written, by their words (`SortPass` is all `u32`).
    entries: HashMap<[u32; 8], u32>,
    /// Elements per fused workgroup, or [`UNFUSED`].
    fusion: u32,
}

impl GpuSort {
    /// Buffers for the network of `capacity` keys (padded to a power of
    /// two); passes fused in workgroup memory except on CPU adapters
    /// (lavapipe), where global passes are faster. Allocates as
    /// [`GpuSort::with_fusion`] does.
    pub fn new(gpu: &Gpu, capacity: u32) -> Result<GpuSort, RuntimeError> {
        GpuSort::with_fusion(gpu, capacity, !gpu.is_cpu())
    }

    /// As [`GpuSort::new`], choosing whether to fuse. Allocates the keys
    /// and order buffers (4 bytes per padded key each), a table of 4096
    /// uniform entries, a bind group and five compute pipelines; submits
    /// nothing. Fails with [`RuntimeError::Limit`] when the padded
    /// capacity exceeds the device's storage binding or dispatch size.
    pub fn with_fusion(gpu: &Gpu, capacity: u32, fuse: bool) -> Result<GpuSort, RuntimeError> {
        let shader = shader::module().map_err(|d| RuntimeError::Internal(d.message.clone()))?;
        let device = &gpu.device();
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
        let module = super::pipelines::shader_module(gpu, "sort", &shader.validated.module);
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
            compact: pipeline(shader::COMPACT),
            count: pipeline(shader::SORTEDNESS),
            encode_keys: pipeline(shader::ENCODE_KEYS),
            shader,
            keys,
            order,
            params,
            in_order,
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
        let key: [u32; 8] = bytemuck::cast(params);
        if let Some(&i) = self.entries.get(&key) {
            return i * self.entry_size as u32;
        }
        if self.entries.len() as u64 >= TABLE {
            // Only reachable after thousands of distinct sizes and modes;
            // entries of earlier submissions are no longer in use.
            self.entries.clear();
        }
        let i = self.entries.len() as u32;
        self.entries.insert(key, i);
        self.gpu.queue().write_buffer(
            &self.params,
            i as u64 * self.entry_size,
            bytemuck::bytes_of(&params),
        );
        i * self.entry_size as u32
    }

    /// Step 1 of a frame: the cursor's plan for `range`, and the order's new
    /// positions reset to the identity when the network's size changed.
    /// Records into `encoder` (and writes any new uniform entry through the
    /// queue); submits nothing. Fails with [`RuntimeError::Limit`] when
    /// `range` pads past the capacity.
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
        if let Some(from) = frame.resize.compacted_from() {
            self.encode_compact(encoder, from, frame.size);
        }
        Ok(frame)
    }

    /// After a shrink from `from` positions to `size`: positions `0..size`
    /// keep, in their order, the slots below `size` (one workgroup; a
    /// shrink is rare, at most one per quarter of the range lost). Records
    /// one dispatch (and writes any new uniform entry through the queue).
    pub fn encode_compact(&mut self, encoder: &mut wgpu::CommandEncoder, from: u32, size: u32) {
        let from = from.min(self.capacity);
        if size >= from {
            return;
        }
        let offset = self.entry(Params {
            first: from,
            ..params(size)
        });
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.compact);
        pass.set_bind_group(0, &self.group, &[offset]);
        pass.dispatch_workgroups(1, 1, 1);
    }

    /// Sets positions `reset` of the order to the identity: records one
    /// dispatch (and writes any new uniform entry through the queue).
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
            ..params(reset.end)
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

    /// Step 3 of a frame: its dispatches, in one compute pass. Records only
    /// (and writes any new uniform entries through the queue).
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
                        ..params(n)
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
                        ..params(n)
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

    /// Steps 1 and 3 for keys already in place; records only, as they do.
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
    /// sort keys with the shader's `sort_key` (tests, benchmarks). Records
    /// one dispatch.
    pub fn encode_keys(&mut self, encoder: &mut wgpu::CommandEncoder, n: u32, descending: bool) {
        let n = n.min(self.capacity);
        let offset = self.entry(Params {
            descending: descending.into(),
            ..params(n)
        });
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&self.encode_keys);
        pass.set_bind_group(0, &self.group, &[offset]);
        pass.dispatch_workgroups(n.div_ceil(self.shader.workgroup), 1, 1);
    }

    /// Writes keys and slots at positions `0..keys.len()` (tests, benches)
    /// through the queue, applied at the next submission. Fails with
    /// [`RuntimeError::Limit`] when the lengths differ or exceed the
    /// capacity.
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
            .queue()
            .write_buffer(&self.keys, 0, bytemuck::cast_slice(keys));
        self.gpu
            .queue()
            .write_buffer(&self.order, 0, bytemuck::cast_slice(order));
        Ok(())
    }

    /// Asks for the keys and slots at positions `0..n`; never waits (take
    /// them with [`Readback::try_take`], or `blocking::wait`). Allocates a
    /// staging buffer of `8 n` bytes on the GPU per request and submits the
    /// copy.
    pub fn request_read(&self, n: u32) -> SortReadback {
        let n = n.min(self.capacity) as u64;
        let staging = staging_buffer(&self.gpu, "sort readback", n * 8);
        let mut encoder = self
            .gpu
            .device()
            .create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.keys, 0, &staging, 0, n * 4);
        encoder.copy_buffer_to_buffer(&self.order, 0, &staging, n * 4, n * 4);
        Readback::submit(&self.gpu, encoder, &staging, n * 8, move |b| {
            let words = bytemuck::pod_collect_to_vec::<u8, u32>(b);
            let (k, o) = words.split_at(n as usize);
            (k.to_vec(), o.to_vec())
        })
    }

    /// Asks for the fraction of adjacent positions `i, i + 1 < n` in
    /// order, counted on the GPU; never waits. Submits one dispatch and a
    /// copy into a staging buffer of 4 bytes allocated per request.
    pub fn request_sortedness(&mut self, n: u32) -> Readback<f64> {
        let n = n.min(self.capacity);
        let staging = staging_buffer(&self.gpu, "sortedness readback", 4);
        let mut encoder = self
            .gpu
            .device()
            .create_command_encoder(&Default::default());
        if n < 2 {
            return Readback::submit(&self.gpu, encoder, &staging, 0, |_| 1.0);
        }
        let offset = self.entry(params(n));
        encoder.clear_buffer(&self.in_order, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.count);
            pass.set_bind_group(0, &self.group, &[offset]);
            pass.dispatch_workgroups(n.div_ceil(self.shader.workgroup), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&self.in_order, 0, &staging, 0, 4);
        Readback::submit(&self.gpu, encoder, &staging, 4, move |b| {
            let in_order = bytemuck::pod_read_unaligned::<u32>(&b[..4]);
            in_order as f64 / (n - 1) as f64
        })
    }

    /// The device the sort runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }
}
