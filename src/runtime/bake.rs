//! Baking mesh colliders into depth maps on the GPU (the paper's section 4).
//!
//! The mesh is rasterised with wgpu render passes into each map of its set
//! ([`crate::depthmap::MapSpec`]): orthographic maps with a depth test that
//! keeps the nearest fragment (front layer) or the farthest (back layer),
//! depth cubes as six perspective faces from the mesh's centre keeping the
//! nearest. The fragment shader (`shaders/depthmap.wgsl`, with
//! `shaders/octahedral.wgsl` in front of it) writes the distance and the
//! octahedral normal in the map's [`crate::depthmap::Format`]. The WGSL is
//! validated by naga before wgpu sees it, and wgpu gets naga's module.
//!
//! [`bake`] returns the maps read back to the CPU ([`BakedMap`]), which the
//! CPU lookup ([`crate::depthmap::lookup`]) and the PNG writer
//! ([`crate::depthmap::image`]) use; [`bake_textures`] keeps them on the
//! GPU for the update pass.

use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};

use super::{Gpu, RuntimeError};

/// Parses and validates WGSL with naga, then hands naga's module to wgpu.
pub fn shader_module(
    gpu: &Gpu,
    label: &str,
    wgsl: &str,
) -> Result<wgpu::ShaderModule, RuntimeError> {
    let module = validate_wgsl(wgsl).map_err(|e| RuntimeError::Gpu(format!("{label}: {e}")))?;
    Ok(gpu
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Naga(std::borrow::Cow::Owned(module)),
        }))
}

/// naga's parse and validation of a WGSL source, errors rendered as text.
pub fn validate_wgsl(wgsl: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(wgsl).map_err(|e| e.emit_to_string(wgsl))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(wgsl))?;
    Ok(module)
}

/// Copies `bytes` of a `MAP_READ` buffer to the CPU, waiting for the GPU.
pub fn read_buffer(gpu: &Gpu, buffer: &wgpu::Buffer, bytes: u64) -> Result<Vec<u8>, RuntimeError> {
    let state = Arc::new(AtomicU8::new(0));
    let s = state.clone();
    buffer.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
        s.store(if r.is_ok() { 1 } else { 2 }, Ordering::Release);
    });
    gpu.wait()?;
    let start = std::time::Instant::now();
    while state.load(Ordering::Acquire) == 0 {
        if start.elapsed() > std::time::Duration::from_secs(30) {
            break;
        }
        gpu.device
            .poll(wgpu::PollType::Poll)
            .map_err(|e| RuntimeError::Gpu(e.to_string()))?;
        std::thread::yield_now();
    }
    if state.load(Ordering::Acquire) != 1 {
        return Err(RuntimeError::Gpu("a readback did not map".into()));
    }
    let out = buffer
        .get_mapped_range(..bytes)
        .map_err(|e| RuntimeError::Gpu(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(out)
}
