//! Pipelines built from the description, and the non-blocking core:
//! every shipped effect's render pass becomes a wgpu render pipeline (with
//! and without depth), and stepping with `try_step` makes the same
//! decisions as the blocking `step`.

mod common;

use common::{gpu, sim};
use snowdrift::codegen::desc::{PassKind, PassRole};
use snowdrift::runtime::schedule::READBACK_DELAY;
use snowdrift::{Compiled, SourceFile};

fn shipped(name: &str) -> Compiled {
    let file = SourceFile::read(format!("pipelines/{name}.ron").as_ref()).expect("readable");
    snowdrift::compile(&file)
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled
}

#[test]
fn every_render_pass_builds_a_render_pipeline() {
    for name in ["fountain", "snow", "fireworks", "sparks_stateless"] {
        let compiled = shipped(name);
        let render = compiled
            .desc
            .pass_with_role(PassRole::Render)
            .unwrap_or_else(|| panic!("{name} renders"));
        assert!(matches!(render.kind, PassKind::Render(_)), "{name}");
        assert!(
            render
                .bindings
                .iter()
                .any(|b| b.name == "camera" && b.group == 1),
            "{name}: the camera is described, not dropped"
        );
        let s = sim(&compiled);
        for depth in [None, Some(wgpu::TextureFormat::Depth32Float)] {
            let p = s
                .render_pipeline(wgpu::TextureFormat::Rgba8UnormSrgb, depth)
                .unwrap_or_else(|e| panic!("{name}: {e}"))
                .unwrap_or_else(|| panic!("{name}: no render pipeline"));
            assert_eq!(p.layouts.len(), 2, "{name}: groups 0 and 1");
            s.render_bind_group(&p)
                .unwrap_or_else(|e| panic!("{name}: group 0: {e}"))
                .unwrap_or_else(|| panic!("{name}: no group 0"));
        }
        gpu().check().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn try_step_makes_the_same_decisions_as_step() {
    let compiled = shipped("fireworks");
    let dt = compiled.desc.time_step;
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
            assert_eq!(
                s.stats().len() as u32,
                s.steps().saturating_sub(READBACK_DELAY),
                "after {} steps",
                s.steps()
            );
        }
    }
    assert_eq!(polled.steps(), 40);
    let a = blocking.finish().expect("finish").to_vec();
    let b = polled.finish().expect("finish").to_vec();
    assert_eq!(
        a, b,
        "same stats whatever the GPU's timing ({refused} refusals)"
    );
    let (pa, pb) = (
        blocking.particles().expect("particles"),
        polled.particles().expect("particles"),
    );
    assert_eq!(pa.to_csv(), pb.to_csv());
}

#[test]
fn particles_arrive_without_waiting() {
    let compiled = shipped("fountain");
    let dt = compiled.desc.time_step;
    let mut s = sim(&compiled);
    for _ in 0..5 {
        s.step(dt).expect("step");
    }
    s.finish().expect("finish");
    assert!(s.try_particles().expect("nothing asked").is_none());
    s.request_particles().expect("request");
    let mut got = None;
    for _ in 0..100_000 {
        if let Some(p) = s.try_particles().expect("try_particles") {
            got = Some(p);
            break;
        }
        std::thread::yield_now();
    }
    let p = got.expect("the particle readback arrives");
    assert!(!p.is_empty(), "five steps of a fountain leave particles");
}
