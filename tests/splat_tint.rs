//! The compute splat accumulates one channel instead of three when every
//! sprite's hue is the same constant (`codegen::wgsl::splat_tint`): the
//! analysis must find the fountain's gradient tint and refuse colours whose
//! hue varies per particle. (That the one-channel splat draws the quads'
//! picture is checked by `render_golden`.) The bound on what one sample
//! adds (`splat_sample_bound`, which sets the fixed-point scale) comes from
//! the same structure: a tint's largest alpha where it is known, else the
//! shader's clamp.

mod common;

use snowdrift::codegen::wgsl::{SPLAT_SAMPLE_MAX, splat_channels, splat_sample_bound, splat_tint};
use snowdrift::{Compiled, Overrides, SourceFile};

fn compile_text(name: &str, text: String) -> Compiled {
    let file = SourceFile::new(name.to_string(), text);
    match snowdrift::compile_with(&file, &Overrides::default()) {
        Ok(c) => c.compiled,
        Err(d) => panic!("{}", snowdrift::diag::render_all(&d, &file)),
    }
}

fn shipped(name: &str) -> String {
    let path = format!("{}/pipelines/{name}.ron", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).expect("the effect file")
}

const FOUNTAIN_COLOR: &str = "Gradient([(0.0, (0.6, 0.8, 1.0, 0.9)), (1.0, (0.6, 0.8, 1.0, 0.0))])";

fn fountain_with_color(color: &str) -> Compiled {
    let text = shipped("fountain");
    assert!(
        text.contains(FOUNTAIN_COLOR),
        "the fountain's colour changed"
    );
    compile_text(
        "fountain.ron",
        common::replace_once(&text, FOUNTAIN_COLOR, color),
    )
}

#[test]
fn a_gradient_whose_keys_share_one_colour_is_a_tint() {
    let c = fountain_with_color(FOUNTAIN_COLOR);
    assert_eq!(splat_tint(&common::one(&c).ir), Some([0.6, 0.8, 1.0]));
    assert_eq!(splat_channels(&common::one(&c).ir), 1);
    // The resolve multiplies the one channel by the tint.
    let resolve = common::one(&c)
        .passes
        .iter()
        .find(|p| p.desc.name == "splat_resolve")
        .expect("a resolve pass");
    assert!(
        resolve.wgsl.contains("vec3<f32>(0.6, 0.8, 1.0)"),
        "{}",
        resolve.wgsl
    );
}

#[test]
fn a_constant_colour_is_a_tint() {
    let c = fountain_with_color("(1.0, 0.5, 0.25, 0.7)");
    assert_eq!(splat_tint(&common::one(&c).ir), Some([1.0, 0.5, 0.25]));
}

#[test]
fn a_hue_that_varies_is_not_a_tint() {
    // Keys of different colours.
    let c =
        fountain_with_color("Gradient([(0.0, (0.6, 0.8, 1.0, 0.9)), (1.0, (1.0, 0.8, 1.0, 0.0))])");
    assert_eq!(splat_tint(&common::one(&c).ir), None);
    assert_eq!(splat_channels(&common::one(&c).ir), 3);
    // The shipped effects whose colour depends on the particle.
    for (name, system) in [
        ("sparks_stateless", "sparks_stateless"),
        ("welding", "sparks"),
    ] {
        let c = compile_text(&format!("{name}.ron"), shipped(name));
        let ir = &c
            .system(system)
            .unwrap_or_else(|| panic!("{name} has {system}"))
            .ir;
        assert_eq!(splat_tint(ir), None, "{name}.{system}");
        assert_eq!(splat_channels(ir), 3, "{name}.{system}");
    }
    // The welding splash's colour is a constant hue, so it is a tint.
    let c = compile_text("welding.ron", shipped("welding"));
    let splash = &c.system("splash").expect("welding has splash").ir;
    assert_eq!(splat_tint(splash), Some([1.0, 0.9, 0.6]));
}

#[test]
fn a_sample_adds_at_most_the_tints_largest_alpha() {
    let bound = |color: &str| splat_sample_bound(&common::one(&fountain_with_color(color)).ir);
    // The fountain's gradient fades from 0.9 to 0.
    assert_eq!(bound(FOUNTAIN_COLOR), 0.9);
    assert_eq!(bound("(1.0, 0.5, 0.25, 0.7)"), 0.7);
    // The largest key, wherever it is.
    assert_eq!(
        bound(
            "Gradient([(0.0, (1.0, 1.0, 1.0, 0.2)), (0.5, (1.0, 1.0, 1.0, 0.95)), (1.0, (1.0, 1.0, 1.0, 0.0))])"
        ),
        0.95
    );
    // Brighter than the clamp: the clamp.
    assert_eq!(bound("(1.0, 1.0, 1.0, 40.0)"), SPLAT_SAMPLE_MAX);
    // An alpha the analysis cannot bound, and a hue that varies: the clamp.
    assert_eq!(
        bound("\"vec4(0.6, 0.8, 1.0, 2.0 * life)\""),
        SPLAT_SAMPLE_MAX
    );
    assert_eq!(
        bound("Gradient([(0.0, (1.0, 0.0, 0.0, 1.0)), (1.0, (0.0, 0.0, 1.0, 0.5))])"),
        SPLAT_SAMPLE_MAX
    );
}
