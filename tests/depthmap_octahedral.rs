//! Octahedral normals: the error over 10^6 uniform directions against the
//! published figures, and the WGSL twin run on the GPU against the CPU.

mod common;

use glam::Vec3;
use snowdrift::depthmap::octahedral::{self, OctBits, angle_deg, decode, encode, encode_precise};
use wgpu::util::DeviceExt;

/// Cigolle et al. 2014 (JCGT), octahedral, mean / max degrees.
const PUBLISHED: [(OctBits, f64, f64); 3] = [
    (OctBits::B16, 0.337, 0.944),
    (OctBits::B20, 0.0838, 0.235),
    (OctBits::B24, 0.0209, 0.0587),
];
/// The precise encoder's published 16-bit maximum ("about 0.64").
const PUBLISHED_PRECISE_MAX_16: f64 = 0.64;

fn directions(n: usize, seed: u32) -> Vec<Vec3> {
    let mut rng = common::rng::Rng::new(seed.into());
    (0..n)
        .map(|_| {
            let u = rng.unit();
            Vec3::new(u[0] as f32, u[1] as f32, u[2] as f32).normalize()
        })
        .collect()
}

fn errors(dirs: &[Vec3], enc: impl Fn(Vec3, OctBits) -> u32, bits: OctBits) -> (f64, f64) {
    let mut sum = 0.0;
    let mut max = 0.0f64;
    for &n in dirs {
        let e = angle_deg(decode(enc(n, bits), bits), n);
        sum += e;
        max = max.max(e);
    }
    (sum / dirs.len() as f64, max)
}

fn within(measured: f64, published: f64, rel: f64) -> bool {
    (measured - published).abs() <= rel * published
}

#[test]
fn error_matches_the_published_figures() {
    let dirs = directions(1_000_000, 0x2014_c1d0);
    println!(
        "octahedral error over {} uniform directions (degrees)",
        dirs.len()
    );
    println!(
        "bits   | rounded mean | rounded max | precise mean | precise max | published mean / max"
    );
    let mut failures = Vec::new();
    for (bits, mean_pub, max_pub) in PUBLISHED {
        let (rm, rx) = errors(&dirs, encode, bits);
        let (pm, px) = errors(&dirs, encode_precise, bits);
        println!(
            "{:>2}+{:<2}  | {rm:>12.4} | {rx:>11.4} | {pm:>12.4} | {px:>11.4} | {mean_pub} / {max_pub}",
            bits.per_component(),
            bits.per_component()
        );
        if !within(rm, mean_pub, 0.05) {
            failures.push(format!("{bits:?} rounded mean {rm} vs {mean_pub}"));
        }
        if !within(rx, max_pub, 0.05) {
            failures.push(format!("{bits:?} rounded max {rx} vs {max_pub}"));
        }
        // The precise encoder is never worse than rounding, direction by direction.
        if pm > rm || px > rx + 1e-9 {
            failures.push(format!(
                "{bits:?} precise ({pm}, {px}) worse than rounded ({rm}, {rx})"
            ));
        }
        if bits == OctBits::B16 && !within(px, PUBLISHED_PRECISE_MAX_16, 0.05) {
            failures.push(format!(
                "precise 16-bit max {px} vs about {PUBLISHED_PRECISE_MAX_16}"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn precise_is_never_worse_per_direction() {
    for bits in OctBits::ALL {
        for n in directions(20_000, 77) {
            let r = angle_deg(decode(encode(n, bits), bits), n);
            let p = angle_deg(decode(encode_precise(n, bits), bits), n);
            assert!(p <= r + 1e-6, "{n} {bits:?}: precise {p} > rounded {r}");
        }
    }
}

/// A compute kernel around `shaders/octahedral.wgsl`: per direction, the
/// rounded and precise codes at 8/10/12 bits, and the rounded codes decoded.
const KERNEL: &str = r#"
@group(0) @binding(0) var<storage, read> dirs: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> codes: array<u32>;
@group(0) @binding(2) var<storage, read_write> decoded: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&dirs) { return; }
    let n = dirs[i].xyz;
    for (var b = 0u; b < 3u; b++) {
        let bits = 8u + 2u * b;
        let r = oct_encode(n, bits);
        codes[i * 6u + 2u * b] = r;
        codes[i * 6u + 2u * b + 1u] = oct_encode_precise(n, bits);
        decoded[i * 3u + b] = vec4<f32>(oct_decode(r, bits), 0.0);
    }
}
"#;

#[test]
fn wgsl_matches_cpu_on_the_gpu() {
    let src = format!("{}\n{KERNEL}", octahedral::WGSL);
    let gpu = common::gpu();
    let module = common::kernel::module(gpu, "octahedral test", &src);
    let n = 1 << 16;
    let dirs = directions(n, 4242);
    let input: Vec<[f32; 4]> = dirs.iter().map(|d| [d.x, d.y, d.z, 0.0]).collect();
    let dirs_buf = gpu
        .device()
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&input),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let codes_bytes = (n * 6 * 4) as u64;
    let dec_bytes = (n * 3 * 16) as u64;
    let codes = common::kernel::output(gpu, codes_bytes);
    let decoded = common::kernel::output(gpu, dec_bytes);
    common::kernel::dispatch(
        gpu,
        &module,
        vec![
            dirs_buf.as_entire_binding(),
            codes.as_entire_binding(),
            decoded.as_entire_binding(),
        ],
        (n as u32).div_ceil(64),
    );
    let codes: Vec<u32> = common::kernel::read(gpu, &codes, codes_bytes);
    let decoded: Vec<[f32; 4]> = common::kernel::read(gpu, &decoded, dec_bytes);

    let mut code_mismatch = [0usize; 6];
    let mut max_ulps = 0u32;
    for (i, &d) in dirs.iter().enumerate() {
        for (b, bits) in OctBits::ALL.into_iter().enumerate() {
            let cpu = [encode(d, bits), encode_precise(d, bits)];
            for k in 0..2 {
                let g = codes[i * 6 + 2 * b + k];
                if g != cpu[k] {
                    code_mismatch[2 * b + k] += 1;
                    // A mismatch may only be a tie the GPU's last bit broke the
                    // other way: both codes must decode equally close to d.
                    let eg = angle_deg(decode(g, bits), d);
                    let ec = angle_deg(decode(cpu[k], bits), d);
                    assert!(
                        (eg - ec).abs() < 1e-3,
                        "{d} {bits:?}: gpu {g:#x} ({eg}) cpu {:#x} ({ec})",
                        cpu[k]
                    );
                }
            }
            let c = decode(cpu[0], bits);
            let g = decoded[i * 3 + b];
            for (a, gv) in c.to_array().into_iter().zip(g) {
                let ulps = (a.to_bits() as i64 - gv.to_bits() as i64).unsigned_abs() as u32;
                if a.abs() > 1e-6 || gv.abs() > 1e-6 {
                    max_ulps = max_ulps.max(ulps);
                }
            }
        }
    }
    println!(
        "GPU ({}) vs CPU over {n} directions: code mismatches per (bits, rounded/precise) {code_mismatch:?}; decode max ulps {max_ulps}",
        gpu.adapter_name()
    );
    // Rounded codes: identical. Precise codes: at most one tie in 10^4 differs.
    for b in 0..3 {
        assert_eq!(
            code_mismatch[2 * b],
            0,
            "rounded codes differ at {} bits",
            8 + 2 * b
        );
        assert!(
            code_mismatch[2 * b + 1] <= n / 10_000,
            "precise codes differ: {code_mismatch:?}"
        );
    }
    assert!(max_ulps <= 4, "decoded vectors differ by {max_ulps} ulps");
}
