//! What the sprite tests draw and measure: the picture drawn by the quads,
//! and the lit pixels' principal axis and elongation.

use glam::Vec3;
use snowdrift::Compiled;
use snowdrift::render::{Camera, DrawPath, Image, RenderOptions, Renderer};
use snowdrift::runtime::Simulation;

/// The picture of `sim` from `eye` looking at `target`, drawn by the
/// `Auto` path, which must resolve to the quads (`what` says why).
pub(crate) fn quads_picture(
    compiled: &Compiled,
    sim: &mut Simulation,
    options: RenderOptions,
    (eye, target): (Vec3, Vec3),
    what: &str,
) -> Image {
    let aspect = options.width as f32 / options.height as f32;
    let gpu = crate::common::gpu();
    let mut r = Renderer::with_path(gpu, compiled, options, DrawPath::Auto).expect("renderer");
    assert_eq!(
        r.path(crate::common::one(compiled).name()),
        Some(DrawPath::Quads),
        "{what}"
    );
    r.render(sim, &Camera::look_at(eye, target, aspect))
        .expect("render")
}

/// The lit pixels' principal axis (radians, image y up, in (-pi/2,
/// pi/2]) and the ratio of the spreads along and across it, weighted by
/// brightness; at least `min_lit` pixels must be lit.
pub(crate) fn principal_axis(img: &Image, min_lit: usize) -> (f64, f64) {
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    let mut pts = Vec::new();
    for y in 0..img.height {
        for x in 0..img.width {
            let p = img.pixel(x, y);
            let wgt = (p[0] as f64 + p[1] as f64 + p[2] as f64) / 765.0;
            if wgt > 0.05 {
                // y up, as the camera's.
                let (fx, fy) = (x as f64, -(y as f64));
                pts.push((fx, fy, wgt));
                sw += wgt;
                sx += wgt * fx;
                sy += wgt * fy;
            }
        }
    }
    assert!(
        pts.len() >= min_lit,
        "almost nothing is drawn: {} pixels lit",
        pts.len()
    );
    let (mx, my) = (sx / sw, sy / sw);
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for (x, y, wgt) in pts {
        cxx += wgt * (x - mx) * (x - mx);
        cyy += wgt * (y - my) * (y - my);
        cxy += wgt * (x - mx) * (y - my);
    }
    let angle = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    let mean = 0.5 * (cxx + cyy);
    let d = (0.25 * (cxx - cyy).powi(2) + cxy * cxy).sqrt();
    (angle, ((mean + d) / (mean - d).max(1e-9)).sqrt())
}

/// The angle between two axes (not directions: modulo pi).
pub(crate) fn angle_between(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}
