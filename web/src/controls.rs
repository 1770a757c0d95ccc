//! An effect's `params` as the page's controls: a slider per `F32`, three
//! (or two, or four) per vector, a colour picker and an alpha slider per
//! `Color`. The values go to the running effect through
//! `Simulation::set_param`, so a control never recompiles.
//!
//! A slider's range: from the default, wide enough to halve it and double
//! it (0 to 2x for a positive value, -2x to 2x for a signed vector, -1 to
//! 1 around 0), then clipped to the ranges the compiler checks
//! (`ir::Param::ranges`: an emitter's rate is 0 or more), so a control
//! cannot produce a value `set_param` refuses.

use serde::Serialize;
use snowdrift::ir;

/// One parameter's control.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Control {
    /// The parameter's name (`set_param`'s).
    pub name: String,
    /// `"f32"`, `"vec"` or `"color"`.
    pub kind: &'static str,
    /// The file's value, one number per component.
    pub value: Vec<f32>,
    /// The slider's range, the same for each component.
    pub min: f32,
    /// See `min`.
    pub max: f32,
    /// The slider's step (a thousandth of the range).
    pub step: f32,
}

/// The controls of every parameter of the effect, in the file's order.
pub fn controls<'a>(params: impl IntoIterator<Item = &'a ir::Param>) -> Vec<Control> {
    params.into_iter().map(control).collect()
}

fn control(p: &ir::Param) -> Control {
    let width = match p.ty {
        ir::Ty::F32 => 1,
        ir::Ty::Vec2 => 2,
        ir::Ty::Vec3 => 3,
        _ => 4,
    };
    let value: Vec<f32> = p.default[..width].to_vec();
    let kind = match (p.color, width) {
        (true, _) => "color",
        (false, 1) => "f32",
        _ => "vec",
    };
    let (mut min, mut max) = if p.color {
        (0.0, 1.0f32.max(value.iter().copied().fold(0.0, f32::max)))
    } else {
        let big = value.iter().map(|v| v.abs()).fold(0.0f32, f32::max);
        let all_positive = value.iter().all(|v| *v >= 0.0);
        match (big > 0.0, width == 1 && all_positive) {
            (false, _) => (-1.0, 1.0),
            (true, true) => (0.0, 2.0 * big),
            (true, false) => (-2.0 * big, 2.0 * big),
        }
    };
    for r in &p.ranges {
        min = min.max(r.min);
        max = max.min(r.max);
    }
    if max <= min {
        // A range narrower than the default's neighbourhood: the range.
        let r = p.ranges.iter().fold((f32::MIN, f32::MAX), |(a, b), r| {
            (a.max(r.min), b.min(r.max))
        });
        (min, max) = (r.0, r.1.max(r.0));
    }
    Control {
        name: p.name.clone(),
        kind,
        value,
        min,
        max,
        step: ((max - min) / 1000.0).max(f32::MIN_POSITIVE),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params_of(text: &str) -> Vec<ir::Param> {
        let mut assets = snowdrift::assets::MemoryAssets::new();
        assets.insert("x", Vec::new());
        let file = snowdrift::SourceFile::new("pipelines/t.ron", text);
        let c = snowdrift::compile_with_assets(&file, &Default::default(), &assets)
            .unwrap_or_else(|d| panic!("{}", snowdrift::diag::render_all(&d, &file)));
        c.compiled.params
    }

    #[test]
    fn the_fountains_params_give_sliders_around_their_defaults() {
        let c = controls(&params_of(crate::files::EXAMPLES[0].2));
        let rate = c.iter().find(|c| c.name == "rate").unwrap();
        assert_eq!((rate.kind, rate.min, rate.max), ("f32", 0.0, 24000.0));
        assert_eq!(rate.value, vec![12000.0]);
        let g = c.iter().find(|c| c.name == "gravity").unwrap();
        assert_eq!(g.kind, "vec");
        assert_eq!(g.value.len(), 3);
        assert!(g.min <= -9.81 && g.max >= 9.81, "{g:?}");
        for c in &c {
            for v in &c.value {
                assert!(c.min <= *v && *v <= c.max, "{c:?}");
            }
        }
    }

    #[test]
    fn a_checked_range_clips_the_slider() {
        // A rate is 0 or more: a negative default's slider cannot go below 0.
        let text = crate::files::EXAMPLES[0]
            .2
            .replace("\"rate\": F32(12000.0)", "\"rate\": F32(0.0)");
        let c = controls(&params_of(&text));
        let rate = c.iter().find(|c| c.name == "rate").unwrap();
        assert_eq!((rate.min, rate.max), (0.0, 1.0), "{rate:?}");
    }

    #[test]
    fn a_color_gets_a_picker() {
        let text = crate::files::EXAMPLES[0].2.replace(
            "\"jet_speed\": F32(7.5),",
            "\"jet_speed\": F32(7.5), \"tint\": Color(1.0, 0.5, 0.25, 1.0),",
        );
        let c = controls(&params_of(&text));
        let tint = c.iter().find(|c| c.name == "tint").unwrap();
        assert_eq!(tint.kind, "color");
        assert_eq!(tint.value, vec![1.0, 0.5, 0.25, 1.0]);
        assert_eq!((tint.min, tint.max), (0.0, 1.0));
    }
}
