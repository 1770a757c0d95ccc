//! Triangle meshes for mesh colliders: OBJ loading ([`load`], with `tobj`),
//! the effect's placement ([`Placement`]), validation with errors that say
//! what to fix ([`MeshError`]), and procedural generators ([`generate`])
//! that made the OBJ files shipped under `meshes/`.
//!
//! Validation rejects what would make a depth map meaningless (no faces,
//! NaN or infinite coordinates, a file that cannot be read or parsed) and
//! accepts an open mesh with a [`MeshWarning::Open`] naming its boundary
//! edges: the maps of an open mesh still bound it, but "inside" is only
//! meaningful for a closed surface.

pub mod generate;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{Mat4, Quat, Vec3};

/// An indexed triangle mesh in object (collider) coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// The vertices.
    pub positions: Vec<Vec3>,
    /// Indices into `positions`, three per triangle (the generators' are
    /// counter-clockwise seen from outside).
    pub triangles: Vec<[u32; 3]>,
}

/// The effect's `scale`, `rotate` (degrees about x, then y, then z) and
/// `translate` of a mesh, applied in that order when it loads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Uniform scale (positive and finite, else [`MeshError::BadScale`]).
    pub scale: f32,
    /// Rotations in degrees about x, y and z, applied in that order.
    pub rotate_deg: Vec3,
    /// The offset added last.
    pub translate: Vec3,
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            scale: 1.0,
            rotate_deg: Vec3::ZERO,
            translate: Vec3::ZERO,
        }
    }
}

impl Placement {
    /// The matrix `translate * rotate_z * rotate_y * rotate_x * scale`.
    pub fn matrix(&self) -> Mat4 {
        let r = self.rotate_deg * (std::f32::consts::PI / 180.0);
        let q =
            Quat::from_rotation_z(r.z) * Quat::from_rotation_y(r.y) * Quat::from_rotation_x(r.x);
        Mat4::from_scale_rotation_translation(Vec3::splat(self.scale), q, self.translate)
    }
}

/// Why a mesh cannot be used as a collider, each with what to do about it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read.
    #[error(
        "cannot read mesh `{path}`: {message}. Check the path; it is relative to the effect file"
    )]
    Unreadable {
        /// The mesh's path, as the effect names it.
        path: PathBuf,
        /// The I/O error.
        message: String,
    },
    /// The bytes are not OBJ text, or tobj (or the checks before it)
    /// rejected them.
    #[error("mesh `{path}` is not a valid OBJ file: {message}. Export it again as Wavefront OBJ")]
    Parse {
        /// The mesh's path.
        path: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
    /// A triangle names a vertex the mesh does not have (a mesh built in
    /// memory; the OBJ reader refuses such faces itself).
    #[error(
        "mesh `{path}`: triangle {triangle} names vertex {index}, but the mesh has {vertices} \
         vertices; build it again with indices below {vertices}"
    )]
    BadIndex {
        /// The mesh's name.
        path: PathBuf,
        /// The triangle, counted from 0.
        triangle: usize,
        /// The index it names.
        index: u32,
        /// The vertices there are.
        vertices: usize,
    },
    /// No triangles.
    #[error(
        "mesh `{path}` has no faces (only {vertices} vertices); a collider needs triangles \
         (`f` lines): export the surface, not a point cloud"
    )]
    NoFaces {
        /// The mesh's path.
        path: PathBuf,
        /// How many vertices it has (`v` lines, for a file).
        vertices: usize,
    },
    /// A vertex with a NaN or infinite coordinate.
    #[error(
        "mesh `{path}` has a vertex that is not a finite number (vertex {index}: {value:?}); \
         fix or remove it in the modelling tool"
    )]
    NotFinite {
        /// The mesh's path.
        path: PathBuf,
        /// The vertex's index, from 0.
        index: usize,
        /// Its coordinates.
        value: [f32; 3],
    },
    /// The placement's `scale` is zero, negative or not finite.
    #[error("mesh `{path}`: scale must be a positive finite number, got {scale}")]
    BadScale {
        /// The mesh's path.
        path: PathBuf,
        /// The scale given.
        scale: f32,
    },
    /// A finite vertex that is not finite once placed (f32 overflow).
    #[error(
        "mesh `{path}`: vertex {index} ({value:?}) lies beyond the largest 32-bit float once \
         scaled, rotated and moved; use a smaller `scale` or a mesh nearer the origin"
    )]
    PlacedTooFar {
        /// The mesh's path.
        path: PathBuf,
        /// The vertex's index, from 0.
        index: usize,
        /// Its coordinates before placement.
        value: [f32; 3],
    },
}

/// What is suspicious but usable about a mesh.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MeshWarning {
    /// Edges used by only one triangle (or by more than two): the surface is
    /// not closed, so "inside" is only what the depth maps bound.
    Open {
        /// How many ([`Mesh::boundary_edges`]).
        boundary_edges: usize,
    },
}

impl std::fmt::Display for MeshWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshWarning::Open { boundary_edges } => write!(
                f,
                "the mesh is not watertight: {boundary_edges} boundary edges. Its depth maps \
                 still bound it, but particles may pass through the holes; close it in the \
                 modelling tool for reliable collisions"
            ),
        }
    }
}

/// A loaded, placed and validated mesh with its warnings.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The mesh, placed: positions in collider coordinates.
    pub mesh: Mesh,
    /// What is suspicious about it (empty for a closed mesh).
    pub warnings: Vec<MeshWarning>,
}

/// Loads an OBJ file (all its objects, triangulated), applies `placement`
/// and validates the result.
pub fn load(path: &Path, placement: &Placement) -> Result<Loaded, MeshError> {
    let bytes = std::fs::read(path).map_err(|e| MeshError::Unreadable {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    parse_obj(path, &bytes, placement)
}

/// [`load`] from bytes already read; `path` only names the mesh in errors.
pub fn parse_obj(path: &Path, bytes: &[u8], placement: &Placement) -> Result<Loaded, MeshError> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    if let Some(message) = not_text(bytes).or_else(|| bad_face(bytes)) {
        return Err(MeshError::Parse {
            path: path.to_owned(),
            message,
        });
    }
    let bytes = &positions_only(bytes);
    let mut reader = std::io::BufReader::new(&bytes[..]);
    let (models, _materials) =
        tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed)).map_err(
            |e| MeshError::Parse {
                path: path.to_owned(),
                message: e.to_string(),
            },
        )?;
    let mut mesh = Mesh {
        positions: Vec::new(),
        triangles: Vec::new(),
    };
    for m in &models {
        let base = mesh.positions.len() as u32;
        mesh.positions.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        mesh.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    if mesh.triangles.is_empty() {
        // tobj drops vertices no face uses: count the `v` lines for the message.
        let vertices = bytes
            .split(|&b| b == b'\n')
            .filter(|l| l.starts_with(b"v ") || l.starts_with(b"v\t"))
            .count();
        return Err(MeshError::NoFaces {
            path: path.to_owned(),
            vertices,
        });
    }
    from_mesh(path, mesh, placement)
}

/// What a file that is not OBJ text is instead, said by its first bytes
/// (a picture or another mesh format named `.obj`); `None` for UTF-8 text.
fn not_text(bytes: &[u8]) -> Option<String> {
    if std::str::from_utf8(bytes).is_ok() {
        return None;
    }
    let kind = if bytes.starts_with(b"\x89PNG") {
        "a PNG image"
    } else if bytes.starts_with(&[0xff, 0xd8, 0xff]) {
        "a JPEG image"
    } else if bytes.starts_with(b"glTF") {
        "a binary glTF (.glb) model"
    } else if bytes.starts_with(b"Kaydara FBX Binary") {
        "a binary FBX model"
    } else {
        "binary data (a binary STL or other format?)"
    };
    Some(format!(
        "it is not text but {kind}, and an OBJ file is text (`v` and `f` lines)"
    ))
}

/// The first `f` line that tobj would drop or reject without saying where:
/// fewer than three vertices (what a file cut off in the middle of its last
/// face looks like), or a vertex index that is 0, past the file's last
/// vertex, or (negative, counted back) before its first. A positive index
/// may name a vertex defined later in the file, as tobj allows.
fn bad_face(bytes: &[u8]) -> Option<String> {
    let lines = || bytes.split(|&b| b == b'\n');
    let total = lines()
        .filter(|l| words_of(l).first() == Some(&&b"v"[..]))
        .count() as i64;
    let mut vertices: i64 = 0;
    for (i, line) in lines().enumerate() {
        let line_words = words_of(line);
        let mut words = line_words.into_iter();
        match words.next() {
            Some(b"v") => vertices += 1,
            Some(b"f") => {
                let refs: Vec<&[u8]> = words.collect();
                if refs.len() < 3 {
                    return Some(format!(
                        "line {}: a face (`f`) with {} vertices; a face needs at least 3 (is \
                         the file cut off?)",
                        i + 1,
                        refs.len()
                    ));
                }
                for r in refs {
                    let index = r.split(|&b| b == b'/').next().unwrap_or(&[]);
                    let Some(k) = std::str::from_utf8(index)
                        .ok()
                        .and_then(|t| t.parse::<i64>().ok())
                    else {
                        continue; // tobj reports what it cannot parse
                    };
                    if k == 0 || k > total {
                        return Some(format!(
                            "line {}: a face uses vertex {k}, but the file defines {total} \
                             vertices (indices count from 1)",
                            i + 1
                        ));
                    }
                    if k < -vertices {
                        return Some(format!(
                            "line {}: a face uses vertex {k}, but {vertices} vertices are \
                             defined before it (negative indices count back from the last)",
                            i + 1
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// The words of an OBJ line, comments cut off.
fn words_of(line: &[u8]) -> Vec<&[u8]> {
    let line = line.split(|&b| b == b'#').next().unwrap_or(&[]);
    line.split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
        .collect()
}

/// The OBJ text with what a collider does not use taken out before tobj
/// reads it: `vt` and `vn` lines go and the corners `v/vt/vn` of faces
/// (and lines, which tobj reads alike) become `v`.
/// tobj 4.0.5 multiplies texture and normal indices unchecked (`vn * 3`),
/// so one huge index panicked with overflow checks on (found by `fuzz/`'s
/// `obj` target); positions, which tobj does check, are all that is kept.
/// Lines are split as tobj splits them (on `\n`, words on whitespace);
/// other lines, and lines that are not UTF-8 (tobj rejects them), pass
/// through unchanged.
fn positions_only(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len());
    for (k, line) in bytes.split(|&b| b == b'\n').enumerate() {
        if k > 0 {
            out.push(b'\n');
        }
        let Ok(text) = std::str::from_utf8(line) else {
            out.extend_from_slice(line);
            continue;
        };
        let mut words = text.split_whitespace();
        match words.next() {
            Some("vt" | "vn") => {}
            Some(head @ ("f" | "l")) => {
                out.extend_from_slice(head.as_bytes());
                for w in words {
                    out.push(b' ');
                    // A corner without its position stays as written: an error.
                    let v = w.split('/').next().unwrap_or("");
                    out.extend_from_slice(if v.is_empty() { w } else { v }.as_bytes());
                }
            }
            _ => out.extend_from_slice(line),
        }
    }
    out
}

/// Places and validates a mesh made in memory (`path` names it in errors).
pub fn from_mesh(path: &Path, mut mesh: Mesh, placement: &Placement) -> Result<Loaded, MeshError> {
    if let Some((index, p)) = mesh
        .positions
        .iter()
        .enumerate()
        .find(|(_, p)| !p.is_finite())
    {
        return Err(MeshError::NotFinite {
            path: path.to_owned(),
            index,
            value: p.to_array(),
        });
    }
    if mesh.triangles.is_empty() {
        return Err(MeshError::NoFaces {
            path: path.to_owned(),
            vertices: mesh.positions.len(),
        });
    }
    let vertices = mesh.positions.len();
    if let Some((triangle, &index)) = mesh.triangles.iter().enumerate().find_map(|(t, tri)| {
        tri.iter()
            .find(|&&i| i as usize >= vertices)
            .map(|i| (t, i))
    }) {
        return Err(MeshError::BadIndex {
            path: path.to_owned(),
            triangle,
            index,
            vertices,
        });
    }
    if !(placement.scale.is_finite() && placement.scale > 0.0) {
        return Err(MeshError::BadScale {
            path: path.to_owned(),
            scale: placement.scale,
        });
    }
    let m = placement.matrix();
    for (index, p) in mesh.positions.iter_mut().enumerate() {
        let placed = m.transform_point3(*p);
        // Finite vertices can overflow here (found by `fuzz/`'s `obj`
        // target: a coordinate near f32::MAX, scaled by 2.5); an infinite
        // one would make the depth maps and the bake NaN.
        if !placed.is_finite() {
            return Err(MeshError::PlacedTooFar {
                path: path.to_owned(),
                index,
                value: p.to_array(),
            });
        }
        *p = placed;
    }
    let boundary_edges = mesh.boundary_edges();
    let warnings = if boundary_edges > 0 {
        vec![MeshWarning::Open { boundary_edges }]
    } else {
        Vec::new()
    };
    Ok(Loaded { mesh, warnings })
}

impl Mesh {
    /// Edges (between positions equal bit for bit) not shared by exactly two
    /// triangles: 0 for a closed, manifold surface.
    pub fn boundary_edges(&self) -> usize {
        let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
        let ids: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                let key = p.to_array().map(f32::to_bits);
                let n = weld.len() as u32;
                *weld.entry(key).or_insert(n)
            })
            .collect();
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (ids[t[k] as usize], ids[t[(k + 1) % 3] as usize]);
                if a != b {
                    *edges.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
        }
        edges.values().filter(|&&n| n != 2).count()
    }

    /// The axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }

    /// Writes the mesh as OBJ text (`v` and 1-based `f` lines).
    pub fn write_obj(&self, out: &mut impl std::io::Write, comment: &str) -> std::io::Result<()> {
        for line in comment.lines() {
            writeln!(out, "# {line}")?;
        }
        for p in &self.positions {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
        }
        for t in &self.triangles {
            writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    }

    /// The triangles as a flat list of corners, each with its face normal
    /// (what the baking pass rasterises).
    pub fn flat_vertices(&self) -> Vec<[f32; 6]> {
        let mut out = Vec::with_capacity(self.triangles.len() * 3);
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero();
            for p in [a, b, c] {
                out.push([p.x, p.y, p.z, n.x, n.y, n.z]);
            }
        }
        out
    }
}
