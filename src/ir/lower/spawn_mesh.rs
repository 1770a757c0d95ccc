//! `Spawn(shape: Mesh(..))`: the emitter's triangles, packed for the birth
//! pass with each one's cumulative share of the area (so a birth picks a
//! triangle by area with one binary search), and the closed-mesh check of
//! `on: Volume`. Must not know how the birth pass samples them.

use super::*;

impl Lowerer<'_> {
    pub(super) fn spawn_mesh(
        &mut self,
        file: &fx::Spanned<String>,
        placement: &crate::mesh::Placement,
        volume: bool,
        on: Option<Span>,
    ) -> SpawnShape {
        let (mesh, warnings) = self.load_mesh_quietly(file, placement);
        let corners = |t: &[u32; 3]| t.map(|i| mesh.positions[i as usize]);
        let areas: Vec<f32> = mesh
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .collect();
        let total: f64 = areas.iter().map(|&a| a as f64).sum();
        let empty = SpawnShape::Mesh {
            base: 0,
            triangles: 0,
            volume,
            lo: [0.0; 3],
            hi: [0.0; 3],
        };
        if mesh.triangles.is_empty() {
            // An unreadable file was reported at `file` already.
            if !self
                .diags
                .iter()
                .any(|d| d.is_error() && d.span == file.span)
            {
                self.error(
                    Diagnostic::error(file.span, "the mesh has no triangles to spawn on")
                        .with_label("this mesh"),
                );
            }
            return empty;
        }
        if !(total > 0.0 && total.is_finite()) {
            self.error(
                Diagnostic::error(file.span, "the mesh has no area to spawn on")
                    .with_label("every triangle is degenerate"),
            );
            return empty;
        }
        if volume && let Some(crate::mesh::MeshWarning::Open { boundary_edges }) = warnings.first()
        {
            self.error(
                Diagnostic::error(
                    on.unwrap_or(file.span),
                    "births inside a mesh need a closed mesh",
                )
                .with_label(format!("the mesh has {boundary_edges} boundary edges"))
                .with_related(file.span, "this mesh")
                .with_help("close the mesh in the modelling tool, or spawn on its `Surface`"),
            );
            return empty;
        }
        let base = self.spawn_meshes.len() as u32;
        let mut running = 0.0f64;
        for (t, area) in mesh.triangles.iter().zip(&areas) {
            running += *area as f64;
            let [a, b, c] = corners(t);
            let share = (running / total) as f32;
            self.spawn_meshes.push([a.x, a.y, a.z, share]);
            self.spawn_meshes.push([b.x, b.y, b.z, 0.0]);
            self.spawn_meshes.push([c.x, c.y, c.z, 0.0]);
        }
        // The last share is exactly 1, whatever the rounding (the mesh has
        // a triangle: an empty one returned above).
        let last = self.spawn_meshes.len() - 3;
        self.spawn_meshes[last][3] = 1.0;
        let (lo, hi) = mesh.positions.iter().fold(
            (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        SpawnShape::Mesh {
            base,
            triangles: mesh.triangles.len() as u32,
            volume,
            lo: lo.into(),
            hi: hi.into(),
        }
    }
}
