//! `render: Meshes(..)`: mesh particles (the OBJ read through the asset
//! source as a mesh collider's is, flattened into corners with face
//! normals), their scale, orientation and colour; and the effect's
//! `light:` that shades them. Must not know how the draw is written.

use super::*;

/// The most triangles a particle's mesh may have: every instance draws all
/// of them, so a mesh past this is a mistake (a scene model, not a
/// particle), not a choice.
pub const MAX_MESH_TRIANGLES: usize = 65536;

impl<'a> Lowerer<'a> {
    pub(super) fn meshes(&mut self, r: &'a fx::Spanned<fx::Render>) -> Option<Render> {
        let fx::Render::Meshes {
            file,
            scale,
            orient,
            color,
        } = &r.value
        else {
            return None;
        };
        let mesh = self.particle_mesh(file);
        let size = match scale {
            Some(s) => self
                .input(s, Some(Ty::F32), Ctx::Render, "the mesh's `scale`")
                .inspect(|&h| self.const_non_negative(h, s.span, "mesh scale")),
            None => Some(self.add(ExprKind::Const([1.0, 0.0, 0.0, 0.0]), Ty::F32, r.span)),
        };
        let color = match color {
            Some(c) => self.input(c, Some(Ty::Vec4), Ctx::Render, "the mesh's `color`"),
            None => Some(self.add(ExprKind::Const([1.0; 4]), Ty::Vec4, r.span)),
        };
        let orient = match orient.as_ref().map(|o| &o.value) {
            None => Some(MeshOrient::Modelled),
            Some(fx::MeshOrient::Random) => Some(MeshOrient::Random),
            Some(fx::MeshOrient::AlongVelocity) => Some(MeshOrient::AlongVelocity),
            Some(fx::MeshOrient::Rotation(i)) => self
                .input(i, Some(Ty::Vec3), Ctx::Render, "the mesh's `Rotation`")
                .map(MeshOrient::Rotation),
        };
        Some(Render {
            size: size?,
            color: color?,
            blend: Blend::Opaque,
            texture: None,
            trail: None,
            weighted: false,
            shape: SpriteShape::default(),
            soft: None,
            mesh: Some(MeshParticles {
                name: mesh.0,
                vertices: mesh.1,
                closed: mesh.2,
                orient: orient?,
                light: self.light,
            }),
        })
    }

    /// The mesh's corners as [`MeshParticles::vertices`] packs them, the
    /// asset name and whether it is closed; an empty or oversized mesh is
    /// an error at `file`.
    fn particle_mesh(&mut self, file: &fx::Spanned<String>) -> (String, Vec<[f32; 4]>, bool) {
        let name = crate::assets::resolve(self.file.name(), &file.value);
        let (mesh, warnings) = self.load_mesh_quietly(file, &crate::mesh::Placement::default());
        let closed = warnings.is_empty() && mesh.boundary_edges() == 0;
        let reported = self
            .diags
            .iter()
            .any(|d| d.is_error() && d.span == file.span);
        if mesh.triangles.is_empty() {
            if !reported {
                self.error(
                    Diagnostic::error(file.span, "the mesh has no triangles to draw")
                        .with_label("this mesh"),
                );
            }
            return (name, Vec::new(), false);
        }
        if mesh.triangles.len() > MAX_MESH_TRIANGLES {
            self.error(
                Diagnostic::error(
                    file.span,
                    format!(
                        "a particle's mesh may have at most {MAX_MESH_TRIANGLES} triangles, this one has {}",
                        mesh.triangles.len()
                    ),
                )
                .with_label("every particle draws all of them")
                .with_help("decimate the mesh in the modelling tool"),
            );
            return (name, Vec::new(), false);
        }
        let vertices = mesh
            .flat_vertices()
            .iter()
            .flat_map(|v| [[v[0], v[1], v[2], 1.0], [v[3], v[4], v[5], 0.0]])
            .collect();
        (name, vertices, closed)
    }

    /// `light: Light(direction, ambient)`: a non-zero direction, an
    /// ambient share in [0, 1].
    pub(super) fn light(&mut self, l: &fx::Light) -> Light {
        Light {
            direction: self.direction(&l.direction, "the light's direction"),
            ambient: l.ambient.as_ref().map_or(Light::default().ambient, |a| {
                self.unit_range(a, "the light's ambient")
            }),
        }
    }
}
