//! The paper's normal-index texture (`normals: Table`), uploaded once.

use wgpu::util::DeviceExt;

use super::Gpu;

/// The paper's normal-index texture (`normals: Table`): 256 x 256
/// `Rgba32Float`, texel (code & 255, code >> 8) the CPU decoder's normal of
/// the 16-bit code ([`crate::depthmap::normals::table`]), uploaded once.
pub struct NormalTable {
    /// The texture.
    pub texture: wgpu::Texture,
    /// Its view, as a kernel binds it.
    pub view: wgpu::TextureView,
}

impl NormalTable {
    /// Builds the table on the CPU and uploads it: allocates a 1 MiB
    /// texture, written through the queue (at the next submission).
    pub fn new(gpu: &Gpu) -> NormalTable {
        let size = crate::depthmap::normals::TABLE_SIZE;
        let texels = crate::depthmap::normals::table();
        let texture = gpu.device().create_texture_with_data(
            gpu.queue(),
            &wgpu::TextureDescriptor {
                label: Some("normal table"),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Float,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytemuck::cast_slice(&texels),
        );
        let view = texture.create_view(&Default::default());
        NormalTable { texture, view }
    }

    /// How a kernel binds it (what naga reports for `texture_2d<f32>` read
    /// with textureLoad, not filterable).
    pub fn binding_type() -> wgpu::BindingType {
        wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: false },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        }
    }
}
