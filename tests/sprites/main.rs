//! Sprites beyond the round camera-facing disc (one test binary):
//! `shapes` (orientation, rotation, oblong sizes, flipbook cells measured
//! in the picture), `flipbook` (the shipped smoke atlas and the code that
//! draws it), `meshes` (mesh particles: shading, size, depth, orientation),
//! `soft` (soft sprites fading by their distance to the scene, every path).

#[path = "../common/mod.rs"]
mod common;
mod flipbook;
mod measure;
mod meshes;
mod shapes;
mod soft;
