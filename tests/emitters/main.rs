//! Emitters that move and emitters on meshes, on the GPU (one test
//! binary): `moving` (`per_meter`, births spread along a step's motion,
//! `emitter.velocity`, placing, `run --move`), `mesh` (`Spawn(shape:
//! Mesh(..))` on a surface by area and inside a closed mesh).

#[path = "../common/mod.rs"]
mod common;
mod mesh;
mod moving;
