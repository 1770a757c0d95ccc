//! Limits: each is a clear error or a documented clamp (README, "Limits"),
//! never a panic, a hang or a lost device. Device limits are tested on a
//! device opened with lowered limits, so the boundary is known exactly.

mod common;

use common::cli::snowdrift;
use snowdrift::runtime::{Gpu, RuntimeError, Simulation};

/// A clean failure: exit code 1, an `error:` line, no panic.
fn fails_with(args: &[&str], want: &str) -> String {
    let run = snowdrift(args);
    let err = run.stderr;
    assert_eq!(run.code, Some(1), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert!(err.contains("error:"), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: want {want:?} in\n{err}");
    err
}

/// The Vulkan adapter opened with `lower` applied to its limits.
fn device_with(lower: impl Fn(&mut wgpu::Limits)) -> Gpu {
    pollster::block_on(async {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .enumerate_adapters(wgpu::Backends::VULKAN)
            .await
            .into_iter()
            .next()
            .expect("these tests need a Vulkan adapter (lavapipe: mesa-vulkan-drivers)");
        let mut limits = adapter.limits();
        lower(&mut limits);
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("lowered limits"),
                required_limits: limits,
                ..Default::default()
            })
            .await
            .expect("a device with lowered limits");
        Gpu::from_device(device, queue)
    })
}

fn compile(name: &str, text: &str) -> snowdrift::Compiled {
    snowdrift::compile_str(name, text)
        .unwrap_or_else(|(f, d)| panic!("{}", snowdrift::diag::render_all(&d, &f)))
        .compiled
}

fn fountain(capacity: u32) -> snowdrift::Compiled {
    let text = std::fs::read_to_string("pipelines/fountain.ron").expect("fountain");
    let text = common::replace_once(&text, "capacity: 65536", &format!("capacity: {capacity}"));
    compile("fountain.ron", &text)
}

#[test]
fn capacity_beyond_the_devices_buffers_is_an_error_naming_what_fits() {
    // Either limit decides: the largest storage binding or the largest
    // buffer (each lowered to 1 MiB in turn).
    let max = 1u64 << 20;
    type Lower = fn(&mut wgpu::Limits, u64);
    let lowered: [(&str, Lower); 2] = [
        ("max_storage_buffer_binding_size", |l, m| {
            l.max_storage_buffer_binding_size = m
        }),
        ("max_buffer_size", |l, m| l.max_buffer_size = m),
    ];
    for (name, lower) in lowered {
        let gpu = device_with(|l| lower(l, max));
        let stride = common::one(&fountain(64)).desc.particle.stride as u64;
        let fits = (max / stride) as u32;
        let err = match Simulation::new(&gpu, &fountain(fits + 1)) {
            Err(RuntimeError::Limit(e)) => e,
            Err(e) => panic!("{name}: not a limit error: {e}"),
            Ok(_) => panic!("{name}: capacity {} fit in {max} bytes", fits + 1),
        };
        assert!(
            err.contains(&format!("lower `capacity` to at most {fits}")),
            "{name}: {err}"
        );
        // The largest capacity it names does fit, and runs.
        let mut sim = Simulation::new(&gpu, &fountain(fits)).expect("the capacity it named");
        sim.step(1.0 / 60.0).expect("a step");
        sim.finish().expect("finished");
        gpu.check().expect("no GPU error");
    }
}

#[test]
fn the_largest_capacity_on_the_real_device_is_an_error_not_a_crash() {
    // 2^26 particles (the file format's limit) at 48+ bytes each: more than
    // any storage binding lavapipe (or most GPUs) allows.
    let dir = std::env::temp_dir().join(format!("snowdrift-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("huge.ron");
    let text = std::fs::read_to_string("pipelines/fountain.ron").expect("fountain");
    let huge = common::replace_once(&text, "capacity: 65536", "capacity: 67108864");
    std::fs::write(&path, huge).expect("write");
    let p = path.to_str().expect("utf-8");
    fails_with(&["run", p, "--frames", "1"], "lower `capacity` to at most");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_depth_map_beyond_the_devices_textures_is_an_error() {
    let gpu = device_with(|l| l.max_texture_dimension_2d = 256);
    let effect = |resolution: u32| {
        compile(
            "maps.ron",
            &format!(
                r#"Effect(
    name: "maps", capacity: 256,
    nodes: {{
        "emit": Spawn(rate: 10.0, shape: Point((0.0, 2.0, 0.0)), init: {{ "lifetime": 1.0 }}),
        "rock": Collide(shape: Mesh(file: "meshes/box.obj",
            maps: [Ortho(direction: (0.0, -1.0, 0.0), resolution: {resolution})])),
        "expire": Kill(Age),
    }},
    update: ["rock", "expire"],
)"#
            ),
        )
    };
    let err = match Simulation::new(&gpu, &effect(512)) {
        Err(RuntimeError::Limit(e)) => e,
        Err(e) => panic!("not a limit error: {e}"),
        Ok(_) => panic!("a 512 map on a 256 device"),
    };
    assert!(err.contains("use 8 to 256"), "{err}");
    // At the limit it bakes.
    let mut sim = Simulation::new(&gpu, &effect(256)).expect("a 256 map on a 256 device");
    sim.step(1.0 / 60.0).expect("a step");
    sim.finish().expect("finished");
    gpu.check().expect("no GPU error");
}

/// The rows of `run --stats` (all counts: the fountain is not sorted).
fn stats_rows(out: &str) -> Vec<Vec<u64>> {
    out.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().expect("a count")).collect())
        .collect()
}

#[test]
fn huge_spawn_rates_fill_the_capacity_and_drop_the_rest() {
    // 3e38 drops a second (the largest f32): every step asks for u32::MAX
    // births (the clamp of the count), far more than the 65536 slots; the
    // run fills what is free and counts the rest as dropped. (That they
    // are counted at once, not one by one, is
    // `a_full_heap_counts_what_it_drops_at_once` below.)
    let run = snowdrift([
        "run",
        "pipelines/fountain.ron",
        "--frames",
        "5",
        "--set",
        "rate=3e38",
        "--stats",
    ]);
    let out = &run.stdout;
    assert!(run.ok(), "{}", run.stderr);
    let rows = stats_rows(out);
    assert_eq!(rows.len(), 5, "{out}");
    for r in &rows {
        assert!(r[1] <= 65536, "live within capacity: {r:?}");
    }
    assert_eq!(rows[0][1], 65536, "the first step fills it: {out}");
    // 3e38/s asks for more than a u64 counts each step: every frame's
    // dropped is past the counter's range, which the run says on stderr.
    assert!(
        rows.iter().all(|r| r[4] == u64::MAX),
        "and drops the rest, past any counter: {out}"
    );
    assert!(
        run.stderr.contains("than a 64-bit counter holds"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_full_heap_counts_what_it_drops_at_once() {
    // The CPU heap's births: what does not fit is dropped in one count,
    // not refused one by one. Here 10^4 steps each ask a full heap for
    // u32::MAX births: counted one at a time that is 4.3e13 refusals,
    // hours of work. The work is measured: the slots asked of the heap
    // (`Births::heap_requests`) are the free ones and one refusal a step.
    // The watchdog only turns a regression's hours into a failure instead
    // of a hang.
    use snowdrift::runtime::alloc::CpuHeap;
    use snowdrift::runtime::step::{StepTime, decide_births};
    const CAPACITY: u32 = 64;
    const STEPS: u32 = 10_000;
    let compiled = fountain(CAPACITY);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let sys = common::one(&compiled);
        let (desc, fx) = (&sys.desc, &sys.ir);
        let params: Vec<[f32; 4]> = fx.params.iter().map(|(_, p)| p.default).collect();
        let mut heap = CpuHeap::new(CAPACITY);
        let dt = compiled.time_step;
        let mut dropped = Vec::new();
        for step in 0..STEPS {
            let t = StepTime {
                seed: compiled.seed,
                step,
                time: step as f32 * dt,
                dt,
            };
            let b = decide_births(desc, fx, Some(&mut heap), &[u32::MAX as u64], &params, t);
            dropped.push((b.spawn_total, b.dropped, b.heap_requests));
        }
        let _ = tx.send((dropped, heap.live()));
    });
    let (dropped, live) = rx
        .recv_timeout(std::time::Duration::from_secs(120))
        .expect("births past a full heap are counted at once, not one by one");
    assert_eq!(live, CAPACITY);
    assert_eq!(
        dropped[0],
        (CAPACITY, u32::MAX as u64 - CAPACITY as u64, CAPACITY + 1)
    );
    assert!(
        dropped[1..].iter().all(|&d| d == (0, u32::MAX as u64, 1)),
        "nothing dies, so nothing more fits, and one refusal is all it takes"
    );
}

/// The free-list variant of `tests/in/free_list_movable.ron` with its rate
/// raised to `rate`.
fn free_list_at(rate: &str) -> String {
    let text = std::fs::read_to_string("tests/in/free_list_movable.ron").expect("input");
    assert!(text.contains("allocator: GpuFreeList"), "{text}");
    common::replace_once(&text, "rate: 1000.0", &format!("rate: {rate}"))
}

#[test]
fn huge_spawn_rates_on_the_gpu_free_list_ask_the_gpu_for_capacity_at_most() {
    // 1e30 drops a second with the GPU free list: the birth pass is
    // dispatched for at most `capacity` + 2^20 threads (not u32::MAX), so
    // five steps take seconds, not minutes. The dispatch is in the plan
    // each step ran.
    use snowdrift::codegen::desc::PassRole;
    use snowdrift::runtime::schedule::{Command, Size};
    use snowdrift::runtime::step::GPU_BIRTHS_OVER_CAPACITY;
    let compiled = compile("free_list.ron", &free_list_at("1e30"));
    let capacity = compiled.capacity() as u32;
    assert_eq!(capacity, 8192);
    let most = capacity + GPU_BIRTHS_OVER_CAPACITY;
    let mut sim = Simulation::new(common::gpu(), &compiled).expect("a simulation");
    for step in 0..3 {
        sim.step(compiled.time_step).expect("a step");
        let sizes: Vec<(PassRole, u32)> = common::one_running(&sim)
            .last_plan()
            .iter()
            .filter_map(|c| match c {
                Command::Dispatch {
                    role,
                    size: Size::Invocations(n),
                    ..
                } => Some((*role, *n)),
                _ => None,
            })
            .collect();
        // Each step asks for u32::MAX births: the GPU gets `most` of them.
        assert!(
            sizes.contains(&(PassRole::Birth, most)),
            "step {step}: {sizes:?}"
        );
        assert!(
            sizes.iter().all(|&(_, n)| n <= most),
            "step {step}: {sizes:?}"
        );
    }
    sim.finish().expect("finished");
}

#[test]
fn huge_spawn_rates_on_the_gpu_free_list_count_every_drop() {
    // The same from the command line, counted: the free list is full
    // after one step, and every birth past the free slots is dropped.
    let dir = std::env::temp_dir().join(format!("snowdrift-limits-fl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("free_list.ron");
    std::fs::write(&path, free_list_at("1e30")).expect("write");
    let run = snowdrift([
        "run",
        path.to_str().expect("utf-8"),
        "--frames",
        "5",
        "--stats",
    ]);
    let out = &run.stdout;
    assert!(run.ok(), "{}", run.stderr);
    let rows = stats_rows(out);
    assert_eq!(rows.len(), 5, "{out}");
    assert_eq!(rows[0][1..3], [8192, 8192], "full after one step: {out}");
    // The GPU counts the surplus it was asked for (2^20 a step past the
    // capacity, `step::GPU_BIRTHS_OVER_CAPACITY`) and the CPU those it
    // never asked for. At 1e30/s a step asks for more births than a u64
    // counts, so every frame's count is past the counter's range.
    assert!(rows.iter().all(|r| r[4] == u64::MAX), "{out}");
    for r in &rows {
        assert!(r[1] <= 8192 && r[2] <= 8192, "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dt_and_set_values_that_are_not_finite_are_errors() {
    let run = |extra: &[&str], want: &str| {
        let mut args = vec!["run", "pipelines/fountain.ron", "--frames", "1"];
        args.extend_from_slice(extra);
        fails_with(&args, want);
    };
    for dt in ["nan", "NaN", "inf", "-inf", "0", "-0.01", "1e39"] {
        run(&[&format!("--dt={dt}")], "--dt must be");
    }
    // As long as the file's own `time_step` allows.
    run(&["--dt", "1.5"], "at most 1");
    for v in ["nan", "inf", "-inf", "1e39"] {
        run(&["--set", &format!("rate={v}")], "is not a finite number");
    }
    run(&["--set", "gravity=0,nan,0"], "is not a finite number");
    run(&["--set", "rate=fast"], "`fast` is not a number");
}

#[test]
fn huge_sizes_are_errors_before_the_device_is_asked() {
    let run = |size: &str, want: &str| {
        let dir = std::env::temp_dir().join("snowdrift-limits-never-written");
        let d = dir.to_str().expect("utf-8").to_string();
        let args = [
            "run",
            "pipelines/fountain.ron",
            "--frames",
            "1",
            "--size",
            size,
            "--png",
            &d,
        ];
        fails_with(&args, want);
        assert!(!dir.exists(), "{size}: nothing written");
    };
    run("16385x16", "at most 16384 pixels a side");
    run("4294967296x16", "WIDTHxHEIGHT");
    run("16384x16384", "at most 67108864 pixels");
    run("10000x8000", "at most 67108864 pixels");
}

#[test]
fn textures_that_are_not_whole_pngs_are_errors() {
    for (file, want) in [
        ("tests/limits/truncated_texture.ron", "truncated.png"),
        ("tests/limits/corrupt_texture.ron", "corrupt.png"),
    ] {
        // The compiler checks the signature only; these pass it.
        let run = snowdrift(["check", file]);
        assert!(run.ok(), "{file}: {}", run.stderr);
        let dir = std::env::temp_dir().join(format!("snowdrift-limits-tex-{}", std::process::id()));
        let d = dir.to_str().expect("utf-8").to_string();
        let args = ["run", file, "--frames", "2", "--size", "32x32", "--png", &d];
        let err = fails_with(&args, want);
        assert!(err.contains(&format!("{file}: error:")), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_trail_beyond_the_devices_buffers_is_an_error_at_its_length() {
    // comets.ron: 4096 particles, 48 bytes each (192 KiB a state buffer);
    // with a 1 MiB binding limit its ring fits 16 positions, not 24.
    let gpu = device_with(|l| l.max_storage_buffer_binding_size = 1 << 20);
    let text = std::fs::read_to_string("pipelines/comets.ron").expect("comets");
    let err = match Simulation::new(&gpu, &compile("comets.ron", &text)) {
        Err(RuntimeError::Limit(e)) => e,
        Err(e) => panic!("not a limit error: {e}"),
        Ok(_) => panic!("a 1.5 MiB ring fit in a 1 MiB binding"),
    };
    assert!(
        err.contains("lower the trail's `length` to at most 16"),
        "{err}"
    );
    // The length it names fits, and runs.
    let text = common::replace_once(&text, "length: 24", "length: 16");
    let mut sim = Simulation::new(&gpu, &compile("comets.ron", &text)).expect("length 16");
    sim.step(1.0 / 60.0).expect("a step");
    sim.finish().expect("finished");
    gpu.check().expect("no GPU error");
}
