//! The uniforms' bytes, laid out at the offsets naga computed (pure; the
//! executor uploads them from the commands that carry them).

use glam::Mat4;

use crate::codegen::desc::PipelineDesc;

/// What the globals uniform holds for one step (or between steps).
#[derive(Clone, Copy, Debug)]
pub struct GlobalsInput<'a> {
    pub step: u32,
    pub time: f32,
    pub dt: f32,
    pub dt_prev: f32,
    pub range: u32,
    pub spawn_total: u32,
    /// Per emitter: the first of this step's births and how many.
    pub starts: &'a [(u32, u32)],
    pub emitter_xf: &'a [Mat4],
    pub collider_xf: &'a [Mat4],
}

/// The globals uniform's bytes.
pub fn globals_bytes(desc: &PipelineDesc, g: &GlobalsInput<'_>) -> Vec<u8> {
    let mut out = vec![0u8; desc.globals.size as usize];
    let put = |out: &mut Vec<u8>, at: Option<u32>, bytes: &[u8]| {
        if let Some(at) = at {
            out[at as usize..at as usize + bytes.len()].copy_from_slice(bytes);
        }
    };
    let off = |m: &str| desc.globals.offset(m);
    put(&mut out, off("time"), &g.time.to_le_bytes());
    put(&mut out, off("dt"), &g.dt.to_le_bytes());
    put(&mut out, off("dt_prev"), &g.dt_prev.to_le_bytes());
    put(&mut out, off("step"), &g.step.to_le_bytes());
    put(&mut out, off("seed"), &desc.seed.to_le_bytes());
    put(&mut out, off("range"), &g.range.to_le_bytes());
    put(&mut out, off("spawn_total"), &g.spawn_total.to_le_bytes());
    put(&mut out, off("capacity"), &desc.capacity.to_le_bytes());
    if let Some(base) = off("emitters") {
        for (i, (start, count)) in g.starts.iter().enumerate() {
            let at = base + i as u32 * desc.emitter.size;
            let xf = g.emitter_xf.get(i).copied().unwrap_or(Mat4::IDENTITY);
            put(
                &mut out,
                desc.emitter.offset("transform").map(|o| at + o),
                bytemuck::cast_slice(&xf.to_cols_array()),
            );
            put(
                &mut out,
                desc.emitter.offset("start").map(|o| at + o),
                &start.to_le_bytes(),
            );
            put(
                &mut out,
                desc.emitter.offset("count").map(|o| at + o),
                &count.to_le_bytes(),
            );
        }
    }
    if let (Some(base), Some(c)) = (off("colliders"), &desc.collider) {
        for (i, m) in g.collider_xf.iter().enumerate() {
            let at = base + i as u32 * c.size;
            let inv = m.inverse().to_cols_array();
            let scale = m.x_axis.truncate().length();
            put(
                &mut out,
                c.offset("world_from_local").map(|o| at + o),
                bytemuck::cast_slice(&m.to_cols_array()),
            );
            put(
                &mut out,
                c.offset("local_from_world").map(|o| at + o),
                bytemuck::cast_slice(&inv),
            );
            put(
                &mut out,
                c.offset("scale").map(|o| at + o),
                &scale.to_le_bytes(),
            );
        }
    }
    out
}

/// The params uniform's bytes.
pub fn params_bytes(desc: &PipelineDesc, values: &[[f32; 4]]) -> Vec<u8> {
    let mut bytes = vec![0u8; desc.params_size as usize];
    for (p, v) in desc.params.iter().zip(values) {
        let at = p.offset as usize;
        let n = p.ty.width();
        bytes[at..at + 4 * n].copy_from_slice(bytemuck::cast_slice(&v[..n]));
    }
    bytes
}
