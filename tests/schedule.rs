//! The step schedule as data: printed plans for each shipped effect and
//! the allocator / pass-layout variants, snapshot-tested without a GPU.

mod common;

use snowdrift::codegen::desc::{AllocatorDesc, PipelineDesc};
use snowdrift::runtime::schedule::{FrameState, StepInput, plan_step, render};
use snowdrift::{Overrides, SourceFile, compile_with, effect};

fn plan_text(path: &str, overrides: &Overrides) -> String {
    let file = SourceFile::read(path.as_ref()).expect("shipped pipelines are readable");
    let compiled = compile_with(&file, overrides)
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled;
    // Every system of the effect plans its own step; an effect of several
    // prints one plan per system, headed by its name.
    let several = compiled.systems.len() > 1;
    let mut out = String::new();
    for system in &compiled.systems {
        if several {
            out.push_str(&format!("system {}:\n", system.name()));
        }
        out.push_str(&plan_system(&system.desc, compiled.time_step));
    }
    out
}

/// The first two steps of one system's schedule, as text.
fn plan_system(desc: &PipelineDesc, time_step: f32) -> String {
    let mut out = String::new();
    // Step 0 births and reads A; step 1 runs from wherever step 0 left off.
    // 200 births a step where the system has emitters; a system fed only
    // by events births on the GPU.
    let births = if desc.emitters.is_empty() { 0 } else { 200 };
    let mut frame = FrameState::default();
    for step in 0..2 {
        let heap = desc.allocator == AllocatorDesc::CpuHeap;
        let input = StepInput {
            step,
            time: step as f32 * time_step,
            dt: time_step,
            range: births * (step + 1),
            spawn_total: births,
            globals: vec![0; desc.globals.size as usize],
            params: (step == 0).then(|| vec![0; desc.params_size as usize]),
            spawn_slots: if heap {
                (births * step..births * (step + 1)).collect()
            } else {
                Vec::new()
            },
        };
        let plan = plan_step(desc, &input, &frame);
        out.push_str(&format!("step {step}:\n{}", render(&plan)));
        frame.apply(&plan);
    }
    out
}

#[test]
fn shipped_effects() {
    for name in [
        "fountain",
        "snow",
        "fireworks",
        "sparks_stateless",
        "statue_fountain",
    ] {
        let text = plan_text(&format!("pipelines/{name}.ron"), &Overrides::default());
        insta::assert_snapshot!(name, text);
    }
}

#[test]
fn split_passes_keep_the_state_in_place() {
    let text = plan_text(
        "pipelines/fountain.ron",
        &Overrides {
            passes: Some(effect::PassLayout::Split),
            ..Default::default()
        },
    );
    // The paper's layout: velocity A -> B, position B -> A, no swap.
    assert!(text.contains("dispatch velocity"), "{text}");
    assert!(text.contains("dispatch position"), "{text}");
    assert!(!text.contains("swap"), "{text}");
    insta::assert_snapshot!("fountain_split", text);
}

#[test]
fn gpu_free_list_dispatches_indirectly() {
    let text = plan_text(
        "pipelines/fountain.ron",
        &Overrides {
            allocator: Some(effect::Allocator::GpuFreeList),
            ..Default::default()
        },
    );
    assert!(!text.contains("upload spawn_slots"), "{text}");
    assert!(text.contains("dispatch prepare"), "{text}");
    assert!(text.contains("indirect"), "{text}");
    insta::assert_snapshot!("fountain_gpu_free_list", text);
}

#[test]
fn fused_steps_alternate_the_buffers() {
    let text = plan_text("pipelines/fountain.ron", &Overrides::default());
    let step1 = text.split("step 1:").nth(1).expect("two steps");
    assert!(text.contains("reads state A, writes state B"), "{text}");
    assert!(step1.contains("reads state B, writes state A"), "{text}");
}

#[test]
fn commands_carry_their_data() {
    let file = SourceFile::read("pipelines/fountain.ron".as_ref()).expect("readable");
    let compiled = compile_with(&file, &Overrides::default())
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled;
    let desc = &common::one(&compiled).desc;
    let input = StepInput {
        step: 3,
        time: 0.05,
        dt: compiled.time_step,
        range: 10,
        spawn_total: 3,
        globals: vec![7; desc.globals.size as usize],
        params: Some(vec![9; desc.params_size as usize]),
        spawn_slots: vec![4, 1, 8],
    };
    let plan = plan_step(desc, &input, &FrameState::default());
    use snowdrift::runtime::schedule::Command;
    assert!(
        plan.iter()
            .any(|c| matches!(c, Command::WriteGlobals { bytes, .. } if *bytes == input.globals))
    );
    assert!(plan.iter().any(
        |c| matches!(c, Command::WriteParams { bytes } if Some(bytes) == input.params.as_ref())
    ));
    assert!(
        plan.iter()
            .any(|c| matches!(c, Command::UploadSpawnSlots { slots } if *slots == [4, 1, 8]))
    );
    // Unchanged parameters are not written again.
    let quiet = StepInput {
        params: None,
        ..input
    };
    let plan = plan_step(desc, &quiet, &FrameState::default());
    assert!(
        !plan
            .iter()
            .any(|c| matches!(c, Command::WriteParams { .. }))
    );
}

/// A sorted effect's step ends with the key pass and the next passes of the
/// network, continuing where the last frame stopped, and a full sort runs
/// the whole network each frame.
#[test]
fn sorted_steps_continue_the_network() {
    use snowdrift::runtime::schedule::Command;
    let run = |overrides: &Overrides, frames: u32| {
        let file = SourceFile::read("pipelines/snow.ron".as_ref()).expect("readable");
        let compiled = compile_with(&file, overrides)
            .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
            .compiled;
        let desc = common::one(&compiled).desc.clone();
        let mut frame = FrameState::default();
        let mut ran = Vec::new();
        for step in 0..frames {
            let input = StepInput {
                step,
                time: step as f32 * compiled.time_step,
                dt: compiled.time_step,
                range: 1000,
                spawn_total: 0,
                globals: vec![0; desc.globals.size as usize],
                params: None,
                spawn_slots: Vec::new(),
            };
            let plan = plan_step(&desc, &input, &frame);
            let key = plan
                .iter()
                .position(
                    |c| matches!(c, Command::Dispatch { name, .. } if name == "sort_key_pass"),
                )
                .expect("a key pass");
            let passes = plan
                .iter()
                .position(|c| matches!(c, Command::SortPasses { .. }))
                .expect("sort passes");
            assert!(key < passes, "keys before the network");
            if let Command::SortPasses { frame: f, total } = &plan[passes] {
                assert_eq!((f.size, *total), (1024, 55));
                ran.push(f.passes.clone());
            }
            frame.apply(&plan);
        }
        ran
    };
    let amortised = run(&Overrides::default(), 15);
    assert_eq!(amortised[0], 0..4);
    assert_eq!(amortised[1], 4..8);
    // 55 passes at 4 per frame: 14 frames, the last one runs 3, then over.
    assert_eq!(amortised[13], 52..55);
    assert_eq!(amortised[14], 0..4);
    let text = std::fs::read_to_string("pipelines/snow.ron").expect("readable");
    let full = common::replace_once(&text, "OddEvenMerge(passes_per_frame: 4)", "Full");
    let dir = std::env::temp_dir().join("snowdrift-schedule-full");
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("snow_full.ron");
    std::fs::write(&path, full).expect("writable");
    let file = SourceFile::read(&path).expect("readable");
    let compiled = compile_with(&file, &Overrides::default())
        .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)))
        .compiled;
    let input = StepInput {
        step: 0,
        time: 0.0,
        dt: compiled.time_step,
        range: 1000,
        spawn_total: 0,
        globals: vec![0; common::one(&compiled).desc.globals.size as usize],
        params: None,
        spawn_slots: Vec::new(),
    };
    let plan = plan_step(&common::one(&compiled).desc, &input, &FrameState::default());
    assert!(
        plan.iter()
            .any(|c| matches!(c, Command::SortPasses { frame, .. } if frame.passes == (0..55))),
        "{}",
        render(&plan)
    );
}
