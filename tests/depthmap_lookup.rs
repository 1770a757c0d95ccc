//! The WGSL lookup (`shaders/depthmap_lookup.wgsl`) run on the GPU over
//! baked maps of every format and kind, against the CPU lookup.

mod common;

use glam::Vec3;
use snowdrift::depthmap::lookup::{LOOKUP_WGSL, MapUniform};
use snowdrift::depthmap::{Collider, Distance, Format, Layers, MapSpec, octahedral};
use snowdrift::runtime::bake;
use wgpu::util::DeviceExt;

const KERNEL: &str = r#"
@group(0) @binding(0) var<storage, read> maps: array<DmMap, 5>;
@group(0) @binding(1) var<storage, read> points: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> out: array<vec4<f32>>;
@group(0) @binding(3) var t0: texture_2d_array<u32>;
@group(0) @binding(4) var t1: texture_2d_array<f32>;
@group(0) @binding(5) var t2: texture_2d_array<u32>;
@group(0) @binding(6) var t3: texture_2d_array<u32>;
@group(0) @binding(7) var t4: texture_2d_array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&points) { return; }
    let p = points[i].xyz;
    var acc = dm_outside();
    // Map 0: orthographic, Fixed16 front and back in one texel.
    {
        let m = maps[0];
        let c = dm_ortho_coords(m, p);
        var front = dm_outside();
        var back = dm_outside();
        if c.w > 0.5 {
            front = dm_ortho_front(dm_filter(dm_gather_fixed16(t0, false, c.xy, m), c.xy, m), c.z, m);
            back = dm_ortho_back(dm_filter(dm_gather_fixed16(t0, true, c.xy, m), c.xy, m), c.z, m);
        }
        acc = front;
        acc = dm_combine(acc, back);
    }
    // Map 1: orthographic, Float, front layer 0 and back layer 1.
    {
        let m = maps[1];
        let c = dm_ortho_coords(m, p);
        var front = dm_outside();
        var back = dm_outside();
        if c.w > 0.5 {
            front = dm_ortho_front(dm_filter(dm_gather_float(t1, 0, c.xy, m), c.xy, m), c.z, m);
            back = dm_ortho_back(dm_filter(dm_gather_float(t1, 1, c.xy, m), c.xy, m), c.z, m);
        }
        acc = dm_combine(acc, front);
        acc = dm_combine(acc, back);
    }
    // Map 2: orthographic, Fixed8, front layer 0 and back layer 1.
    {
        let m = maps[2];
        let c = dm_ortho_coords(m, p);
        var front = dm_outside();
        var back = dm_outside();
        if c.w > 0.5 {
            front = dm_ortho_front(dm_filter(dm_gather_fixed8(t2, 0, c.xy, m), c.xy, m), c.z, m);
            back = dm_ortho_back(dm_filter(dm_gather_fixed8(t2, 1, c.xy, m), c.xy, m), c.z, m);
        }
        acc = dm_combine(acc, front);
        acc = dm_combine(acc, back);
    }
    // Map 3: cube, Fixed8.
    {
        let m = maps[3];
        let k = dm_cube_coords(m, p);
        acc = dm_combine(acc, dm_cube_f(dm_filter(dm_gather_fixed8(t3, k.face, k.at, m), k.at, m), k, m));
    }
    // Map 4: cube, Float.
    {
        let m = maps[4];
        let k = dm_cube_coords(m, p);
        acc = dm_combine(acc, dm_cube_f(dm_filter(dm_gather_float(t4, k.face, k.at, m), k.at, m), k, m));
    }
    out[i] = vec4<f32>(acc.f, acc.n);
}
"#;

fn specs() -> Vec<MapSpec> {
    vec![
        MapSpec::Ortho {
            direction: Vec3::X,
            resolution: 64,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        },
        MapSpec::Ortho {
            direction: -Vec3::Y,
            resolution: 64,
            layers: Layers::FrontBack,
            format: Format::Float,
        },
        MapSpec::Ortho {
            direction: Vec3::new(1.0, 0.0, 1.0),
            resolution: 48,
            layers: Layers::FrontBack,
            format: Format::Fixed8,
        },
        MapSpec::Cube {
            resolution: 32,
            format: Format::Fixed8,
        },
        MapSpec::Cube {
            resolution: 32,
            format: Format::Float,
        },
    ]
}

#[test]
fn wgsl_lookup_matches_cpu() {
    let gpu = common::gpu();
    let dev = &gpu.device;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("meshes/statue.obj");
    let statue = snowdrift::mesh::load(&path, &Default::default())
        .unwrap()
        .mesh;
    let specs = specs();
    let textures = bake::bake_textures(gpu, &statue, &specs).unwrap_or_else(|e| panic!("{e}"));
    let maps: Vec<_> = textures
        .iter()
        .map(|t| bake::read_back(gpu, t).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let uniforms: Vec<MapUniform> = maps.iter().map(MapUniform::new).collect();
    let collider = Collider {
        maps,
        distance: Distance::AlongRay,
    };

    let (lo, hi) = statue.bounds();
    let (c, e) = ((lo + hi) * 0.5, (hi - lo) * 0.65);
    let mut rng = common::Rng(99);
    let n = 20_000usize;
    let points: Vec<Vec3> = (0..n)
        .map(|_| {
            let mut u = || 2.0 * rng.f64() as f32 - 1.0;
            c + e * Vec3::new(u(), u(), u())
        })
        .collect();

    let src = format!("{}\n{LOOKUP_WGSL}\n{KERNEL}", octahedral::WGSL);
    let module = bake::shader_module(gpu, "lookup test", &src).unwrap_or_else(|e| panic!("{e}"));
    let storage = |read_only: bool| wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    };
    let texture = |format: Format| wgpu::BindingType::Texture {
        sample_type: match format {
            Format::Float => wgpu::TextureSampleType::Float { filterable: false },
            _ => wgpu::TextureSampleType::Uint,
        },
        view_dimension: wgpu::TextureViewDimension::D2Array,
        multisampled: false,
    };
    let mut entries = vec![storage(true), storage(true), storage(false)];
    entries.extend(specs.iter().map(|s| texture(s.format())));
    let entries: Vec<_> = entries
        .into_iter()
        .enumerate()
        .map(|(i, ty)| wgpu::BindGroupLayoutEntry {
            binding: i as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty,
            count: None,
        })
        .collect();
    let bgl = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &entries,
    });
    let layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&bgl)],
        immediate_size: 0,
    });
    let pipeline = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: Some(&layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let init = |bytes: &[u8]| {
        dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytes,
            usage: wgpu::BufferUsages::STORAGE,
        })
    };
    let maps_buf = init(bytemuck::cast_slice(&uniforms));
    let pts: Vec<[f32; 4]> = points.iter().map(|p| [p.x, p.y, p.z, 0.0]).collect();
    let points_buf = init(bytemuck::cast_slice(&pts));
    let bytes = (n * 16) as u64;
    let out = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = dev.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let views: Vec<_> = textures
        .iter()
        .map(|t| {
            t.texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            })
        })
        .collect();
    let mut group_entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: maps_buf.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 1,
            resource: points_buf.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 2,
            resource: out.as_entire_binding(),
        },
    ];
    for (i, v) in views.iter().enumerate() {
        group_entries.push(wgpu::BindGroupEntry {
            binding: 3 + i as u32,
            resource: wgpu::BindingResource::TextureView(v),
        });
    }
    let group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &bgl,
        entries: &group_entries,
    });
    let mut enc = dev.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((n as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&out, 0, &read, 0, bytes);
    gpu.queue.submit([enc.finish()]);
    let got: Vec<[f32; 4]> =
        bytemuck::cast_slice(&bake::read_buffer(gpu, &read, bytes).unwrap()).to_vec();

    let (mut mismatches, mut inside, mut max_err) = (0, 0, 0.0f32);
    for (p, g) in points.iter().zip(&got) {
        let cpu = collider.sample(*p);
        inside += usize::from(cpu.inside());
        let gf = if g[0] >= 1e30 { f32::INFINITY } else { g[0] };
        let same = if cpu.f.is_finite() {
            let err = (gf - cpu.f).abs();
            max_err = max_err.max(err);
            err <= 1e-4 * cpu.f.abs().max(1.0)
                && Vec3::new(g[1], g[2], g[3]).dot(cpu.normal) > 0.999
        } else {
            gf == f32::INFINITY
        };
        if !same {
            mismatches += 1;
            if mismatches <= 5 {
                println!("differs at {p}: cpu {cpu:?}, gpu {g:?}");
            }
        }
    }
    println!(
        "WGSL vs CPU lookup, 5 maps (Fixed16/Float/Fixed8 ortho, Fixed8/Float cubes) on {}: \
         {mismatches} of {n} points differ (max |df| among matching finite {max_err:e}); {inside} inside",
        gpu.adapter_name()
    );
    // Both halves of the test must be exercised: points inside and outside.
    assert!(inside > n / 20 && inside < n / 2, "{inside} of {n} inside");
    // Float rounding may flip a silhouette threshold at a handful of points.
    assert!(mismatches <= n / 1000, "{mismatches} of {n} points differ");
}

/// The kernel `bake::lookup_kernel_wgsl` generates (as the update pass
/// will), over single-layer maps too, on the torus and the sphere.
#[test]
fn generated_lookup_matches_cpu() {
    let gpu = common::gpu();
    let single = vec![
        MapSpec::Ortho {
            direction: Vec3::Z,
            resolution: 64,
            layers: Layers::Front,
            format: Format::Float,
        },
        MapSpec::Ortho {
            direction: Vec3::new(0.0, 1.0, 1.0),
            resolution: 64,
            layers: Layers::Back,
            format: Format::Fixed8,
        },
        MapSpec::Ortho {
            direction: Vec3::X,
            resolution: 32,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        },
        // No cube: from the torus's centre (in its hole) a cube sees only
        // the inner wall, and its "outside beyond the wall" would win.
    ];
    for (name, specs) in [
        ("torus", single),
        ("sphere", snowdrift::depthmap::spec::auto()),
    ] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("meshes/{name}.obj"));
        let mesh = snowdrift::mesh::load(&path, &Default::default())
            .unwrap()
            .mesh;
        let textures = bake::bake_textures(gpu, &mesh, &specs).unwrap_or_else(|e| panic!("{e}"));
        let maps: Vec<_> = textures
            .iter()
            .map(|t| bake::read_back(gpu, t).unwrap())
            .collect();
        let collider = Collider {
            maps,
            distance: Distance::AlongRay,
        };
        let mut rng = common::Rng(7);
        let points: Vec<Vec3> = (0..10_000)
            .map(|_| {
                let mut u = || 2.6 * rng.f64() as f32 - 1.3;
                Vec3::new(u(), u(), u())
            })
            .collect();
        let lookup =
            bake::GpuLookup::new(gpu, &textures, &points).unwrap_or_else(|e| panic!("{e}"));
        let got = lookup.samples(gpu).unwrap_or_else(|e| panic!("{e}"));
        let mut mismatches = 0;
        let mut inside = 0;
        for (p, g) in points.iter().zip(&got) {
            let cpu = collider.sample(*p);
            inside += usize::from(cpu.inside());
            let same = if cpu.f.is_finite() {
                (g.f - cpu.f).abs() <= 1e-4 * cpu.f.abs().max(1.0)
            } else {
                g.f == f32::INFINITY
            };
            if !same {
                mismatches += 1;
                if mismatches <= 5 {
                    println!("{name}: differs at {p}: cpu {cpu:?}, gpu {g:?}");
                }
            }
        }
        println!(
            "{name}: generated lookup vs CPU: {mismatches} of {} differ, {inside} inside",
            points.len()
        );
        assert!(inside > 100, "{name}: {inside} inside");
        assert!(
            mismatches <= points.len() / 1000,
            "{name}: {mismatches} differ"
        );
    }
}
