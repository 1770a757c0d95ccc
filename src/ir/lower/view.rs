//! The effect's default camera (`view: View(..)`) and its bloom
//! (`bloom: Bloom(..)`, ranges only): eye and target must
//! differ and the field of view must lie strictly between 0 and 180
//! degrees. Must not frame the scene itself (the renderer does that when
//! the file has no view).

use super::*;

impl<'a> Lowerer<'a> {
    pub(super) fn view(&mut self, v: &fx::Spanned<fx::View>) -> View {
        let fx::View { eye, target, fov } = &v.value;
        let (e, t) = (Self::vec3(eye), Self::vec3(target));
        let d = [t[0] - e[0], t[1] - e[1], t[2] - e[2]];
        if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() < 1e-6 {
            self.error(
                Diagnostic::error(target.span, "the view's target is where its eye is")
                    .with_label("the camera would look nowhere")
                    .with_related(eye.span, "the eye")
                    .with_help("move the target to the point the camera looks at"),
            );
        }
        if !(fov.value > 0.0 && fov.value < 180.0) {
            self.error(
                Diagnostic::error(
                    fov.span,
                    format!(
                        "the view's fov must be between 0 and 180 degrees, found {}",
                        fov.value
                    ),
                )
                .with_label("vertical field of view in degrees, both ends excluded")
                .with_help("45.0 is a usual choice"),
            );
        }
        View {
            eye: e,
            target: t,
            fov_degrees: fov.value as f32,
        }
    }

    pub(super) fn bloom(&mut self, b: &fx::Bloom) -> Bloom {
        let threshold = b.threshold.as_ref().map_or(Bloom::THRESHOLD, |n| {
            self.non_negative(n, "the bloom's threshold")
        });
        let strength = b.strength.as_ref().map_or(Bloom::STRENGTH, |n| {
            self.non_negative(n, "the bloom's strength")
        });
        let radius = match &b.radius {
            None => Bloom::RADIUS,
            Some(n) => {
                if !(n.value > 0.0 && n.value <= Bloom::MAX_RADIUS as f64) {
                    self.error(
                        Diagnostic::error(
                            n.span,
                            format!(
                                "the bloom's radius must be more than 0 and at most {}, found {}",
                                Bloom::MAX_RADIUS,
                                n.value
                            ),
                        )
                        .with_label("a fraction of the picture's height")
                        .with_help("0.02 is a glow of about 7 pixels at 360 pixels high"),
                    );
                }
                n.value as f32
            }
        };
        Bloom {
            threshold,
            strength,
            radius,
        }
    }
}
