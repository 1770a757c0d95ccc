//! `EffectRenderer`: an effect drawn into an app's own frame with the
//! app's camera matrices and depth attachment draws what the headless
//! renderer draws, by every path, and is depth-tested against the app's
//! depth (`tests/render_golden.rs` draws every shipped effect so). The
//! app (`common::app`) tone-maps its HDR target with the renderer's
//! `Post`.

mod common;

use common::app::{BACKGROUND, TestApp};
use glam::Vec3;
use snowdrift::render::{
    Camera, CameraMatrices, DrawPath, EffectRenderer, EmbedOptions, RenderOptions, Renderer,
};

const W: u32 = 160;
const H: u32 = 90;

#[test]
fn an_app_pass_draws_what_the_renderer_draws_and_tests_its_depth() {
    let gpu = common::gpu();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/fountain.ron"
    ))
    .expect("fountain.ron");
    let compiled = common::compile(&text);
    let mut sim = common::sim(&compiled);
    common::steps(&mut sim, 40, compiled.time_step);
    sim.finish().expect("finish");
    let camera = Camera::look_at(
        Vec3::new(0.0, 1.2, 4.0),
        Vec3::new(0.0, 1.0, 0.0),
        W as f32 / H as f32,
    );

    let mut renderer = Renderer::new(
        gpu,
        &compiled,
        RenderOptions {
            width: W,
            height: H,
            background: BACKGROUND,
            colliders: false,
        },
    )
    .expect("renderer");
    let reference = renderer.render(&mut sim, &camera).expect("render");
    assert!(reference.lit_pixels(8) > 100, "the fountain is in view");

    let app = TestApp::new(gpu, (W, H), compiled.bloom);
    let matrices = CameraMatrices::of(&camera);
    for path in [DrawPath::Splat, DrawPath::Quads] {
        let options = EmbedOptions {
            paths: path.into(),
            colliders: false,
        };
        let mut effect =
            EffectRenderer::new(gpu, &compiled, app.target(), &options).expect("effect renderer");
        assert_eq!(effect.paths(), [("fountain", path)]);
        assert!(
            !effect.writes_depth(),
            "additive sprites do not write depth"
        );
        let embedded = app.frame(gpu, &mut effect, &sim, &matrices, 1.0);
        let d = embedded.compare(&reference, 2).expect("same size");
        assert!(
            d.fraction < 0.001,
            "the app's frame by {path:?} differs from the renderer: {d:?}"
        );
        // The app's depth says something nearer covers everything: no sprite.
        let hidden = app.frame(gpu, &mut effect, &sim, &matrices, 0.0);
        let bg = hidden.pixel(0, 0);
        assert!(
            hidden.rgba.chunks_exact(4).all(|p| p == bg),
            "{path:?}: sprites ignored the app's depth"
        );
    }
    gpu.check().expect("no GPU errors");
}

#[test]
fn drawing_over_the_apps_finished_pass_is_the_same_frame_as_drawing_in_it() {
    // `draw_over` (its own pass, then the composite) against `draw` in the
    // app's pass and `composite`: the statue fountain with its colliders
    // drawn, by the path `run` picks (the tiles) and by the quads.
    let gpu = common::gpu();
    // Read from its place: the statue's mesh is named relative to it.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/pipelines/statue_fountain.ron");
    let file = snowdrift::SourceFile::read(path.as_ref()).expect("the effect");
    let compiled = snowdrift::compile(&file).expect("compiles").compiled;
    let mut sim = common::sim(&compiled);
    common::steps(&mut sim, 90, compiled.time_step);
    sim.finish().expect("finish");
    let camera = Camera::framing(
        &snowdrift::scene::scene_bounds(compiled.irs()),
        W as f32 / H as f32,
    );
    let camera = CameraMatrices::of(&camera);
    for path in [DrawPath::Auto, DrawPath::Quads] {
        let embed = EmbedOptions {
            paths: path.into(),
            colliders: true,
        };
        let mut app = TestApp::new(gpu, (W, H), compiled.bloom);
        let mut effect =
            EffectRenderer::new(gpu, &compiled, app.target(), &embed).expect("effect renderer");
        let inside = app.frame(gpu, &mut effect, &sim, &camera, 1.0);
        app.draw_over = true;
        let over = app.frame(gpu, &mut effect, &sim, &camera, 1.0);
        assert!(inside.lit_pixels(8) > 40, "{path:?}: in view");
        let d = over.compare(&inside, 0).expect("same size");
        assert!(d.fraction < 0.0005, "{path:?}: {d:?}");
    }
}

#[test]
fn an_app_frame_is_the_renderers_picture_for_weighted_alpha_and_trails() {
    // The weighted splat (its weights measured from the scene, not the
    // camera's target: both renderers agree whatever the app looks at) and
    // trails, each by its own path, against the offscreen renderer.
    let gpu = common::gpu();
    for (file, path, eye, target) in [
        (
            "tests/in/weighted_alpha.ron",
            DrawPath::Splat,
            Vec3::new(0.0, 1.0, 4.0),
            Vec3::new(0.5, 0.5, 0.0),
        ),
        (
            "pipelines/comets.ron",
            DrawPath::Quads,
            Vec3::new(0.0, 3.5, 11.0),
            Vec3::new(0.0, 2.5, 0.0),
        ),
    ] {
        let text = std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR")))
            .expect("the effect");
        let compiled = common::compile(&text);
        let mut sim = common::sim(&compiled);
        sim.set_camera(eye);
        common::steps(&mut sim, 60, compiled.time_step);
        sim.finish().expect("finish");
        let camera = Camera::look_at(eye, target, W as f32 / H as f32);
        let options = RenderOptions {
            width: W,
            height: H,
            background: BACKGROUND,
            colliders: false,
        };
        let mut renderer = Renderer::with_path(gpu, &compiled, options, path).expect("renderer");
        let reference = renderer.render(&mut sim, &camera).expect("render");
        assert!(reference.lit_pixels(8) > 40, "{file}: in view");
        let app = TestApp::new(gpu, (W, H), compiled.bloom);
        let embed = EmbedOptions {
            paths: path.into(),
            colliders: false,
        };
        let mut effect =
            EffectRenderer::new(gpu, &compiled, app.target(), &embed).expect("effect renderer");
        assert!(effect.paths().iter().all(|(_, p)| *p == path), "{file}");
        let img = app.frame(gpu, &mut effect, &sim, &CameraMatrices::of(&camera), 1.0);
        let d = img.compare(&reference, 2).expect("same size");
        assert!(d.fraction < 0.001, "{file} by {path:?}: {d:?}");
    }
}

#[test]
fn a_reverse_z_app_frame_is_the_same_picture_and_its_depth_hides_the_sprites() {
    // An engine's camera (Bevy's): an infinite reverse-Z projection, depth
    // cleared to 0 and tested nearer-is-larger. The same fountain by the
    // splat and by the quads, and snow by the tiles, as the standard
    // convention draws them.
    let gpu = common::gpu();
    for (file, path, steps) in [
        ("fountain", DrawPath::Splat, 40),
        ("fountain", DrawPath::Quads, 40),
        ("snow", DrawPath::Tiles, 60),
    ] {
        let text = std::fs::read_to_string(format!(
            "{}/pipelines/{file}.ron",
            env!("CARGO_MANIFEST_DIR")
        ))
        .expect("the effect");
        let compiled = common::compile(&text);
        let eye = Vec3::new(0.0, 1.2, 4.0);
        let mut sim = common::sim(&compiled);
        sim.set_camera(eye);
        common::steps(&mut sim, steps, compiled.time_step);
        sim.finish().expect("finish");
        let camera = Camera::look_at(eye, Vec3::new(0.0, 1.0, 0.0), W as f32 / H as f32);
        let standard = CameraMatrices::of(&camera);
        let reversed = CameraMatrices {
            proj: glam::camera::rh::proj::directx::perspective_infinite_reverse(
                camera.fov_y,
                camera.aspect,
                camera.near,
            ),
            ..standard
        };
        let plain = TestApp::new(gpu, (W, H), compiled.bloom);
        let mut reverse = TestApp::new(gpu, (W, H), compiled.bloom);
        reverse.reversed_depth = true;
        let options = EmbedOptions {
            paths: path.into(),
            colliders: false,
        };
        let mut a = EffectRenderer::new(gpu, &compiled, plain.target(), &options).expect("a");
        let mut b = EffectRenderer::new(gpu, &compiled, reverse.target(), &options).expect("b");
        let want = plain.frame(gpu, &mut a, &sim, &standard, 1.0);
        assert!(want.lit_pixels(8) > 100, "{file}: in view");
        let got = reverse.frame(gpu, &mut b, &sim, &reversed, 0.0);
        let d = got.compare(&want, 2).expect("same size");
        assert!(
            d.fraction < 0.002,
            "{file} by {path:?}: reverse-Z differs: {d:?}"
        );
        // Depth 1 is the nearest in reverse-Z: everything is hidden.
        let hidden = reverse.frame(gpu, &mut b, &sim, &reversed, 1.0);
        let bg = hidden.pixel(0, 0);
        assert!(
            hidden.rgba.chunks_exact(4).all(|p| p == bg),
            "{file} by {path:?}: sprites ignored the reverse-Z depth"
        );
    }
}

#[test]
fn an_app_depth_the_compute_paths_cannot_copy_is_an_error_that_says_so() {
    let gpu = common::gpu();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/pipelines/fountain.ron"
    ))
    .expect("fountain.ron");
    let compiled = common::compile(&text);
    let depth = gpu.device().create_texture(&wgpu::TextureDescriptor {
        label: Some("app depth without COPY_SRC"),
        size: wgpu::Extent3d {
            width: W,
            height: H,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let target = snowdrift::render::AppTarget {
        size: (W, H),
        color: wgpu::TextureFormat::Rgba16Float,
        depth: Some(&depth),
        reversed_depth: false,
    };
    let e = EffectRenderer::new(gpu, &compiled, target, &EmbedOptions::default())
        .err()
        .expect("the splat cannot copy this depth");
    assert!(e.to_string().contains("COPY_SRC"), "{e}");
    // By quads it draws.
    let quads = EmbedOptions {
        paths: DrawPath::Quads.into(),
        colliders: false,
    };
    assert!(EffectRenderer::new(gpu, &compiled, target, &quads).is_ok());
    // Without a depth, `Auto` is quads; the splat asked for is an error.
    let no_depth = snowdrift::render::AppTarget {
        depth: None,
        ..target
    };
    let auto = EffectRenderer::new(gpu, &compiled, no_depth, &EmbedOptions::default())
        .expect("quads without a depth");
    assert_eq!(auto.paths(), [("fountain", DrawPath::Quads)]);
    let splat = EmbedOptions {
        paths: DrawPath::Splat.into(),
        colliders: false,
    };
    let e = EffectRenderer::new(gpu, &compiled, no_depth, &splat)
        .err()
        .expect("the splat needs a depth");
    assert!(e.to_string().contains("depth texture"), "{e}");
}
