//! `snowdrift run ... --png DIR --gif PATH`: pictures of a run.

use std::path::PathBuf;

use snowdrift::io::write_atomic;
use snowdrift::render::camera::{Camera, parse_background, parse_camera, parse_size};
use snowdrift::render::image::Gif;
use snowdrift::render::{RenderOptions, Renderer, view};
use snowdrift::runtime::{Gpu, Simulation};

#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// Write a PNG per drawn frame: DIR/frame-00000.png, ...
    #[arg(long, value_name = "DIR")]
    png: Option<PathBuf>,
    /// Write the drawn frames as an animated GIF.
    #[arg(long, value_name = "PATH")]
    gif: Option<PathBuf>,
    /// Draw every K-th step (1: every step).
    #[arg(long, value_name = "K", default_value_t = 1)]
    frame_every: u32,
    /// Picture size in pixels.
    #[arg(long, value_name = "WxH", default_value = "640x360")]
    size: String,
    /// Where the camera stands, and optionally what it looks at
    /// (default: a view that frames the effect).
    #[arg(long, value_name = "EYE_X,EYE_Y,EYE_Z[:TARGET_X,TARGET_Y,TARGET_Z]")]
    pub(super) camera: Option<String>,
    /// Background colour, each channel 0..1.
    #[arg(long, value_name = "R,G,B", default_value = "0.02,0.02,0.04")]
    background: String,
}

/// Draws the frames a run asked for and writes them.
pub struct Recorder {
    renderer: Renderer,
    camera: Camera,
    every: u32,
    png: Option<PathBuf>,
    gif: Option<(PathBuf, Gif)>,
    drawn: u32,
}

impl Recorder {
    /// `None` when the run asked for no pictures. Arguments are checked
    /// either way, so a bad `--size` is an error even without `--png`.
    pub fn new(
        args: &RenderArgs,
        gpu: &Gpu,
        compiled: &snowdrift::Compiled,
        params: &[(String, Vec<f32>)],
        frames: u32,
        dt: f32,
    ) -> Result<Option<Recorder>, String> {
        let (width, height) = parse_size(&args.size)?;
        let background = parse_background(&args.background)?;
        let camera = args.camera.as_deref().map(parse_camera).transpose()?;
        if args.frame_every == 0 {
            return Err("--frame-every must be at least 1".into());
        }
        if args.png.is_none() && args.gif.is_none() {
            return Ok(None);
        }
        let options = RenderOptions {
            width,
            height,
            background,
            ..Default::default()
        };
        let renderer = Renderer::new(gpu, compiled, options).map_err(|e| e.to_string())?;
        let aspect = width as f32 / height as f32;
        let camera = match camera {
            Some((eye, Some(target))) => Camera::look_at(eye, target, aspect),
            Some((eye, None)) => {
                // Keep the default view's target, move the eye.
                let d = view::default_camera(gpu, compiled, params, frames, dt, aspect)
                    .map_err(|e| e.to_string())?;
                Camera::look_at(eye, d.target, aspect)
            }
            None => view::default_camera(gpu, compiled, params, frames, dt, aspect)
                .map_err(|e| e.to_string())?,
        };
        if let Some(dir) = &args.png {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let gif = match &args.gif {
            Some(p) => Some((
                p.clone(),
                Gif::new(width, height, dt * args.frame_every as f32)?,
            )),
            None => None,
        };
        Ok(Some(Recorder {
            renderer,
            camera,
            every: args.frame_every,
            png: args.png.clone(),
            gif,
            drawn: 0,
        }))
    }

    /// The eye the pictures are drawn from (the sort's eye too).
    pub fn eye(&self) -> glam::Vec3 {
        self.camera.eye
    }

    /// After step `frame` (0-based): draws it when it is one to draw.
    pub fn after_step(&mut self, frame: u32, sim: &mut Simulation) -> Result<(), String> {
        if !(frame + 1).is_multiple_of(self.every) {
            return Ok(());
        }
        let img = self
            .renderer
            .render(sim, &self.camera)
            .map_err(|e| e.to_string())?;
        if let Some(dir) = &self.png {
            let path = dir.join(format!("frame-{:05}.png", self.drawn));
            write_atomic(&path, &img.to_png()?)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        if let Some((_, gif)) = &mut self.gif {
            gif.push(&img)?;
        }
        self.drawn += 1;
        Ok(())
    }

    /// Writes the GIF and says where the pictures are, and from where they
    /// were seen (as a `--camera` to copy).
    pub fn finish(self) -> Result<(), String> {
        // Two decimals, and no "-0.00".
        let r = |v: f32| {
            let x = (v * 100.0).round() / 100.0;
            if x == 0.0 { 0.0 } else { x }
        };
        let (e, t) = (self.camera.eye, self.camera.target);
        eprintln!(
            "camera: --camera {},{},{}:{},{},{}",
            r(e.x),
            r(e.y),
            r(e.z),
            r(t.x),
            r(t.y),
            r(t.z)
        );
        if let Some(dir) = &self.png {
            eprintln!("wrote {} PNG frames to {}", self.drawn, dir.display());
        }
        if let Some((path, gif)) = self.gif {
            write_atomic(&path, &gif.finish()?)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
            eprintln!("wrote {} frames to {}", self.drawn, path.display());
        }
        Ok(())
    }
}
