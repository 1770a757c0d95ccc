//! `snowdrift view FILE`: the live window, reloading the effect on save.

use std::path::PathBuf;

use snowdrift::render::camera::{parse_background, parse_camera, parse_size};
use snowdrift::render::window::{self, ViewOptions};

#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// The effect file (`pipelines/*.ron`); reloaded when it changes.
    file: PathBuf,
    /// Window size in pixels.
    #[arg(long, value_name = "WxH", default_value = "960x540")]
    size: String,
    /// Where the camera starts, and optionally what it looks at
    /// (default: a view that frames the effect).
    #[arg(long, value_name = "EYE_X,EYE_Y,EYE_Z[:TARGET_X,TARGET_Y,TARGET_Z]")]
    camera: Option<String>,
    /// Background colour, each channel 0..1.
    #[arg(long, value_name = "R,G,B", default_value = "0.02,0.02,0.04")]
    background: String,
    /// Random seed (default: the effect's seed).
    #[arg(long)]
    seed: Option<u32>,
    /// Run this many frames, then exit.
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// With --frames: save the last frame the window shows as a PNG.
    #[arg(long, value_name = "PATH", requires = "frames")]
    screenshot: Option<PathBuf>,
    /// Do not reload the effect when its file changes.
    #[arg(long)]
    no_watch: bool,
}

pub fn run(args: &ViewArgs) -> bool {
    match run_inner(args) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("{}: error: {e}", args.file.display());
            false
        }
    }
}

fn run_inner(args: &ViewArgs) -> Result<(), String> {
    let size = parse_size(&args.size)?;
    let background = parse_background(&args.background)?;
    let camera = args.camera.as_deref().map(parse_camera).transpose()?;
    if args.frames == Some(0) {
        return Err("--frames must be at least 1".into());
    }
    window::run(ViewOptions {
        path: args.file.clone(),
        size,
        background,
        camera,
        seed: args.seed,
        frames: args.frames,
        screenshot: args.screenshot.clone(),
        watch: !args.no_watch,
    })
}
