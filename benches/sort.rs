//! Sort time per frame at 2^16, 2^18 and 2^20 keys, full and amortised
//! (P = 4), fused and unfused (`SORT_FUSION=on|off` for one), on the best
//! adapter (lavapipe without a GPU).
//!
//! ```text
//! cargo bench --bench sort
//! ```

use snowdrift::bench::measure;
use snowdrift::runtime::{Backend, Gpu};
use snowdrift::sort::Mode;

fn main() {
    let gpu = match Gpu::headless(Backend::Vulkan) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("sort bench: {e}");
            std::process::exit(1);
        }
    };
    println!("adapter: {}", gpu.adapter_name());
    println!(
        "{:>9} {:>14} {:>6} {:>7} {:>11} {:>10}",
        "keys", "mode", "fused", "passes", "dispatches", "ms/frame"
    );
    let fusions: &[bool] = match std::env::var("SORT_FUSION").as_deref() {
        Ok("on") => &[true],
        Ok("off") => &[false],
        _ => &[true, false],
    };
    for k in [16u32, 18, 20] {
        for mode in [
            Mode::Full,
            Mode::Amortised {
                passes_per_frame: 4,
            },
        ] {
            for &fuse in fusions {
                let frames = if matches!(mode, Mode::Full) { 3 } else { 1 };
                match measure(&gpu, 1 << k, mode, frames, fuse) {
                    Ok(t) => println!(
                        "{:>9} {:>14} {:>6} {:>7.1} {:>11.1} {:>10.2}",
                        t.particles, t.mode, t.fused, t.passes, t.dispatches, t.sort_ms
                    ),
                    Err(e) => {
                        eprintln!("sort bench at 2^{k}: {e}");
                        std::process::exit(1);
                    }
                }
            }
        }
    }
}
