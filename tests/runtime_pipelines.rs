//! Pipelines built from the description, and the non-blocking core:
//! every shipped effect's render pass becomes a wgpu render pipeline (with
//! and without depth), stepping with `try_step` makes the same decisions
//! as the blocking `step`, and the particles can be asked for and polled
//! for without waiting.

mod common;

use common::{gpu, sim};
use snowdrift::codegen::desc::{PassKind, PassRole};
use snowdrift::runtime::schedule::READBACK_DELAY;
use snowdrift::runtime::{Backend, Gpu, Simulation};
use snowdrift::{Compiled, SourceFile};

/// The tests of this binary run one at a time: `particles_arrive_without_waiting`
/// times the GPU against the CPU's next call, and the other tests' GPU work
/// on these 2 cores could stall its thread for longer than a step takes.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

fn shipped(name: &str) -> Compiled {
    let file = SourceFile::read(format!("pipelines/{name}.ron").as_ref()).expect("readable");
    snowdrift::compile(&file)
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled
}

#[test]
fn every_render_pass_builds_a_render_pipeline() {
    let _one = serial();
    for name in ["fountain", "snow", "fireworks", "sparks_stateless"] {
        let compiled = shipped(name);
        let s = sim(&compiled);
        // Every system that renders (the fireworks' three).
        let mut rendering = 0;
        for sys in s.systems() {
            let name = format!("{name}/{}", sys.name());
            let Some(render) = sys.desc().pass_with_role(PassRole::Render) else {
                continue;
            };
            rendering += 1;
            assert!(matches!(render.kind, PassKind::Render(_)), "{name}");
            assert!(
                render
                    .bindings
                    .iter()
                    .any(|b| b.name == "camera" && b.group == 1),
                "{name}: the camera is described, not dropped"
            );
            for depth in [None, Some(wgpu::TextureFormat::Depth32Float)] {
                let p = sys
                    .render_pipeline(wgpu::TextureFormat::Rgba8UnormSrgb, depth)
                    .unwrap_or_else(|e| panic!("{name}: {e}"))
                    .unwrap_or_else(|| panic!("{name}: no render pipeline"));
                assert_eq!(p.layouts.len(), 2, "{name}: groups 0 and 1");
                sys.render_bind_group(&p)
                    .unwrap_or_else(|e| panic!("{name}: group 0: {e}"))
                    .unwrap_or_else(|| panic!("{name}: no group 0"));
            }
        }
        assert!(rendering > 0, "{name} renders");
        gpu().check().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn try_step_makes_the_same_decisions_as_step() {
    let _one = serial();
    let compiled = shipped("fireworks");
    let dt = compiled.time_step;
    let mut blocking = sim(&compiled);
    let mut polled = sim(&compiled);
    let mut refused = 0;
    for _ in 0..40 {
        blocking.step(dt).expect("step");
        // A non-blocking caller tries again on a later frame.
        while !polled.try_step(dt).expect("try_step") {
            refused += 1;
            std::thread::yield_now();
        }
        // Readbacks are taken in exactly when due, never earlier: after
        // step s, those of steps 0..s - READBACK_DELAY.
        for s in [&blocking, &polled] {
            for system in s.systems() {
                assert_eq!(
                    system.stats().len() as u32,
                    s.steps().saturating_sub(READBACK_DELAY),
                    "{} after {} steps",
                    system.name(),
                    s.steps()
                );
            }
        }
    }
    assert_eq!(polled.steps(), 40);
    blocking.finish().expect("finish");
    polled.finish().expect("finish");
    // Every system, the sub-emitters fed by events included.
    let names: Vec<String> = blocking
        .systems()
        .iter()
        .map(|s| s.name().to_string())
        .collect();
    assert!(names.len() > 1, "fireworks is an effect of several systems");
    for name in &names {
        let (a, b) = (
            blocking.system(name).expect("system").stats().to_vec(),
            polled.system(name).expect("system").stats().to_vec(),
        );
        assert_eq!(
            a, b,
            "{name}: same stats whatever the GPU's timing ({refused} refusals)"
        );
        let (pa, pb) = (
            common::particles_of(&mut blocking, name),
            common::particles_of(&mut polled, name),
        );
        assert_eq!(pa.to_csv(), pb.to_csv(), "{name}");
    }
}

#[test]
fn particles_arrive_without_waiting() {
    let _one = serial();
    // Nothing here waits for the GPU: the steps are taken with `try_step`,
    // the particles are asked for right after a step over 2^20 particles
    // (over ten milliseconds of update and copy on lavapipe, far more than
    // the microseconds until the first poll), and then only polled. A `try_particles` that
    // waited (or a `request_particles` that did) would hand them over at
    // the first try. The device is this test's own: on the shared one, a
    // concurrent test's blocking wait finishes this test's work too.
    const CAPACITY: u32 = 1 << 20;
    let gpu = Gpu::headless(Backend::Vulkan).expect("a Vulkan adapter (lavapipe)");
    let compiled = common::compile_with(
        include_str!("../pipelines/fountain.ron"),
        &snowdrift::Overrides {
            capacity: Some(CAPACITY),
            ..Default::default()
        },
    );
    let dt = compiled.time_step;
    let mut s = Simulation::new(&gpu, &compiled).expect("a simulation");
    // Full from the first step (lifetimes of 3 to 4 s: none die here).
    s.set_param("rate", &[1e9]).expect("the fountain's rate");
    assert!(
        common::only(&mut s)
            .try_particles()
            .expect("nothing asked")
            .is_none()
    );
    let mut stepped = 0;
    while stepped < READBACK_DELAY + 2 {
        if s.try_step(dt).expect("try_step") {
            stepped += 1;
        } else {
            std::thread::yield_now();
        }
    }
    common::only(&mut s).request_particles().expect("request");
    let mut pending = 0u64;
    let p = loop {
        match common::only(&mut s).try_particles().expect("try_particles") {
            Some(p) => break p,
            None => pending += 1,
        }
        assert!(pending < 100_000_000, "the particle readback never arrived");
        std::thread::yield_now();
    };
    assert!(
        pending > 0,
        "the particles were there at the first try, right after a step of {CAPACITY}: \
         something waited for the GPU"
    );
    assert_eq!(p.len(), CAPACITY as usize, "the particles of the last step");
    // Taken once: nothing is pending any more.
    assert!(
        common::only(&mut s)
            .try_particles()
            .expect("taken")
            .is_none()
    );
}
