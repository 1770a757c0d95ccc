//! Depth maps of mesh colliders (the paper's section 4), CPU side.
//!
//! - [`octahedral`]: unit normals as 16/20/24-bit octahedral codes.
pub mod octahedral;
