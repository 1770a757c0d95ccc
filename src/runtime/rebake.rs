//! Re-baking a deforming mesh collider: [`RunningSystem::rebake`] (an app
//! calls `Simulation::rebake`, which finds the system that has it).
//!
//! Rigid motion needs no re-bake (`movable: true` and
//! `Simulation::set_collider_transform` change only the transform the
//! update pass reads). A mesh that changes shape is rasterised again from
//! its new vertex positions into the same textures with the pipelines the
//! load built (`bake::Baker`), so no shader or pipeline is made and the
//! passes' bind groups stay; the maps' frames are fitted to the new
//! positions and their `DmMap` uniforms rewritten, and the update pass's
//! lookup (whose bounds and guard spacing come from those uniforms)
//! follows from the next step.

use glam::Vec3;

use super::RuntimeError;
use super::system::RunningSystem;
use crate::ir::{Collide, OpKind, Shape};

impl RunningSystem {
    /// Bakes mesh collider `collider` (the node's name) again with its
    /// vertices at `positions`: in the OBJ file's coordinates, one per
    /// vertex of the file in its order (the effect's `scale`, `rotate` and
    /// `translate` are applied as at load); the triangles stay. Takes
    /// effect from the next step. Fails with [`RuntimeError::Unknown`] for
    /// a name that is no mesh collider and [`RuntimeError::Mesh`] for
    /// positions it cannot use. Never waits (no readback): submits one
    /// bake, allocating only its transient vertex buffer, z-buffers and
    /// per-draw uniforms, and writes the maps' uniforms through the queue.
    pub fn rebake(&mut self, collider: &str, positions: &[Vec3]) -> Result<(), RuntimeError> {
        let effect = self.effect();
        let compiled = &effect.systems[self.index()];
        let Some(k) = self.mesh_collider(collider) else {
            return Err(RuntimeError::Unknown {
                what: "mesh collider",
                name: collider.into(),
                known: self
                    .mesh_colliders()
                    .map(|(n, _)| n)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        };
        let shape = compiled
            .ir
            .mesh_colliders()
            .nth(k)
            .ok_or_else(|| RuntimeError::Internal("mesh collider out of range".into()))?;
        let bad = |message: String| RuntimeError::Mesh {
            name: collider.into(),
            message,
        };
        if positions.len() != shape.mesh.positions.len() {
            return Err(bad(format!(
                "{} positions given; the mesh `{}` has {} vertices",
                positions.len(),
                shape.file,
                shape.mesh.positions.len()
            )));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(bad(format!(
                "vertex {i} is not finite: {:?}",
                positions[i].to_array()
            )));
        }
        let placement = shape.placement.matrix();
        let mesh = crate::mesh::Mesh {
            positions: positions
                .iter()
                .map(|p| placement.transform_point3(*p))
                .collect(),
            triangles: shape.mesh.triangles.clone(),
        };
        let depth = self
            .buf
            .depth
            .as_mut()
            .ok_or_else(|| RuntimeError::Internal("mesh collider without depth maps".into()))?;
        depth.rebake(&self.gpu, &compiled.ir, k, &mesh)?;
        if self.rebaked.len() <= k {
            self.rebaked.resize(k + 1, None);
        }
        self.rebaked[k] = Some(mesh);
        self.rebakes += 1;
        Ok(())
    }

    /// The system's mesh colliders, by node name, in op order (the order
    /// their maps are numbered in).
    pub fn mesh_colliders(&self) -> impl Iterator<Item = (&str, &crate::ir::MeshShape)> {
        self.compiled().ir.ops.iter().filter_map(|o| match &o.kind {
            OpKind::Collide(Collide {
                shape: Shape::Mesh(m),
                ..
            }) => Some((o.name.as_str(), &**m)),
            _ => None,
        })
    }

    /// Mesh collider `name`'s place among [`Self::mesh_colliders`].
    pub(super) fn mesh_collider(&self, name: &str) -> Option<usize> {
        self.mesh_colliders().position(|(n, _)| n == name)
    }
}
