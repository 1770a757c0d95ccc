//! Running a WGSL library on the GPU from a test: a kernel around the
//! library's functions, validated by naga like every module, one dispatch
//! over buffers bound in order, and the output read back.

use snowdrift::runtime::Gpu;

/// `source` validated by naga and handed to wgpu as a module labelled
/// `label`; panics with naga's message when it does not validate.
pub fn module(gpu: &Gpu, label: &str, source: &str) -> wgpu::ShaderModule {
    let module = snowdrift::codegen::hand::validate_library(source)
        .unwrap_or_else(|e| panic!("{label}: the WGSL does not validate: {e}"));
    snowdrift::runtime::pipelines::shader_module(gpu, label, &module)
}

/// A storage buffer of `bytes` the kernel writes and the test reads back.
pub fn output(gpu: &Gpu, bytes: u64) -> wgpu::Buffer {
    gpu.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some("kernel output"),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// Runs entry point `main` of `module` once over `groups` workgroups,
/// with `resources` bound in group 0 at bindings 0, 1, ... in order, and
/// submits it (a later read waits for it).
pub fn dispatch(
    gpu: &Gpu,
    module: &wgpu::ShaderModule,
    resources: Vec<wgpu::BindingResource<'_>>,
    groups: u32,
) {
    let dev = gpu.device();
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .into_iter()
        .enumerate()
        .map(|(i, resource)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource,
        })
        .collect();
    let group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }
    gpu.queue().submit([enc.finish()]);
}

/// `bytes` of `buffer`, read back (waits for the GPU).
pub fn read<T: bytemuck::Pod>(gpu: &Gpu, buffer: &wgpu::Buffer, bytes: u64) -> Vec<T> {
    let raw = snowdrift::runtime::blocking::read_bytes(gpu, buffer, bytes)
        .unwrap_or_else(|e| panic!("reading the kernel's output: {e}"));
    bytemuck::pod_collect_to_vec(&raw)
}
