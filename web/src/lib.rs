//! The browser playground's Rust side: snowdrift's compiler, runtime and
//! renderer compiled to `wasm32-unknown-unknown` and handed to the page
//! through wasm-bindgen.
//!
//! - [`files`]: what the page can open without a server: the shipped
//!   effects (the examples menu) and the meshes and textures they may
//!   name, built into the module.
//! - [`check`]: an edit's text to what `snowdrift check` and `snowdrift
//!   build` would say of it (diagnostics rendered byte for byte as the
//!   command line renders them, the summary lines, each pass's WGSL), as
//!   JSON for the page. Pure, so it is tested natively.
//! - [`controls`]: the effect's `params` as the page's sliders and colour
//!   pickers (ranges chosen from the defaults and the ranges the compiler
//!   checks).
//! - `player` (wasm32 only): the running effect on the page's canvas: the
//!   `Simulation` and the `Renderer` of `snowdrift view`, the picture
//!   copied onto the canvas's WebGPU surface, the orbit camera.
//!
//! Boundaries: the page (JavaScript) owns the editor, the timers and the
//! DOM; this crate owns everything snowdrift decides. Every answer to the
//! page is JSON text (one `JSON.parse` on the other side), so the
//! interface is a handful of functions and no generated glue per type.

pub mod check;
pub mod controls;
pub mod files;
#[cfg(target_arch = "wasm32")]
mod player;

#[cfg(target_arch = "wasm32")]
pub use wasm::*;

/// The functions the page calls (wasm32 only).
#[cfg(target_arch = "wasm32")]
mod wasm {
    use wasm_bindgen::prelude::*;

    pub use crate::player::Player;

    /// The shipped effects, as JSON: `[{"name", "file", "text"}]`.
    #[wasm_bindgen]
    pub fn examples() -> String {
        crate::files::examples_json()
    }

    /// Compiles `text` as the file `file` (`pipelines/NAME.ron`) with no
    /// GPU: what `snowdrift check` prints and `snowdrift build` writes, as
    /// JSON ([`crate::check::Report`]). `capacity` (0: the file's own)
    /// replaces the file's capacity, as `Overrides` does.
    #[wasm_bindgen]
    pub fn check(file: &str, text: &str, capacity: u32) -> String {
        crate::check::check_json(file, text, capacity)
    }
}
