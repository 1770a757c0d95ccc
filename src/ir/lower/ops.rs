//! Operation nodes (forces, `Set`, collisions, death rules), collider and
//! volume shapes (`render` is in `sprites.rs`). Must not decide the order of operations
//! beyond the author's `update` list, nor analyse the effect as a whole.

use super::*;

impl<'a> Lowerer<'a> {
    pub(super) fn op(
        &mut self,
        name: &str,
        span: Span,
        node: &'a fx::Node,
        movable: &mut Vec<String>,
    ) -> Option<Op> {
        let u = Ctx::Update;
        let of = |field: &str| format!("`{field}` of `{name}`");
        let kind = match node {
            fx::Node::Gravity(i) => {
                OpKind::Accelerate(self.input(i, Some(Ty::Vec3), u, &of("Gravity"))?)
            }
            fx::Node::Force(i) => {
                OpKind::Accelerate(self.input(i, Some(Ty::Vec3), u, &of("Force"))?)
            }
            fx::Node::Drag(i) => {
                let k = self.input(i, Some(Ty::F32), u, &of("Drag"))?;
                self.const_non_negative(k, i.span, "drag");
                OpKind::Drag(k)
            }
            fx::Node::Wind(w) => {
                let velocity = self.input(&w.velocity, Some(Ty::Vec3), u, &of("velocity"));
                let coupling = self.input(&w.coupling, Some(Ty::F32), u, &of("coupling"));
                let coupling = coupling?;
                self.const_non_negative(coupling, w.coupling.span, "coupling");
                OpKind::Wind {
                    velocity: velocity?,
                    coupling,
                }
            }
            fx::Node::Attractor(a) => {
                let center = self.input(&a.center, Some(Ty::Vec3), u, &of("center"));
                let strength = self.input(&a.strength, Some(Ty::F32), u, &of("strength"));
                let radius = a.radius.as_ref().map(|r| self.positive(r, "radius"));
                OpKind::Attractor {
                    center: center?,
                    strength: strength?,
                    falloff: a
                        .falloff
                        .as_ref()
                        .map_or(Falloff::InverseSquare, |f| f.value),
                    radius,
                }
            }
            fx::Node::Vortex(v) => {
                let center = self.input(&v.center, Some(Ty::Vec3), u, &of("center"));
                let strength = self.input(&v.strength, Some(Ty::F32), u, &of("strength"));
                let pull = match &v.pull {
                    Some(p) => Some(self.input(p, Some(Ty::F32), u, &of("pull"))?),
                    None => None,
                };
                OpKind::Vortex {
                    center: center?,
                    axis: self.direction(&v.axis, "the vortex axis"),
                    strength: strength?,
                    falloff: v.falloff.as_ref().map_or(Falloff::Constant, |f| f.value),
                    radius: v.radius.as_ref().map(|r| self.positive(r, "radius")),
                    pull,
                }
            }
            fx::Node::Turbulence(t) => {
                let scale = self.positive(&t.scale, "turbulence scale");
                let speed = t.speed.as_ref().map_or(0.0, |s| s.value as f32);
                // The shader samples the noise at position / scale and
                // drifts it at speed / scale: both must be f32 numbers.
                if scale > 0.0 && !(1.0 / scale).is_finite() {
                    self.error(
                        Diagnostic::error(t.scale.span, "the turbulence scale is too small")
                            .with_label("swirls this small cannot be represented"),
                    );
                } else if let Some(s) = &t.speed
                    && scale > 0.0
                    && !(speed / scale).is_finite()
                {
                    self.error(
                        Diagnostic::error(
                            s.span,
                            "the turbulence speed is too large for its scale",
                        )
                        .with_label("speed / scale does not fit in an f32"),
                    );
                }
                OpKind::Turbulence {
                    strength: self.input(&t.strength, Some(Ty::F32), u, &of("strength"))?,
                    scale,
                    noise: t.noise.as_ref().map_or(NoiseKind::Curl, |n| n.value),
                    speed,
                }
            }
            fx::Node::Set(s) => {
                let Some(attr) = self.attr_named(&s.attr.value) else {
                    self.unknown_attribute(&s.attr.value, s.attr.span);
                    return None;
                };
                let ty = self.attrs[attr].ty;
                OpKind::Set {
                    attr,
                    value: self.input(&s.value, Some(ty), u, &of("value"))?,
                }
            }
            fx::Node::Collide(c) => {
                let shape = self.collider(&c.shape);
                let restitution = c
                    .restitution
                    .as_ref()
                    .map_or(0.5, |r| self.unit_range(r, "restitution"));
                let friction = c
                    .friction
                    .as_ref()
                    .map_or(0.0, |f| self.unit_range(f, "friction"));
                let radius = c
                    .radius
                    .as_ref()
                    .map_or(0.0, |r| self.non_negative(r, "radius"));
                let index = if c.movable {
                    movable.push(name.to_string());
                    Some(movable.len() as u32 - 1)
                } else {
                    None
                };
                OpKind::Collide(Collide {
                    shape,
                    restitution,
                    friction,
                    contact: c.on_contact.as_ref().map_or(Contact::Bounce, |k| k.value),
                    radius,
                    movable: index,
                })
            }
            fx::Node::Kill(rule) => OpKind::Kill(match &rule.value {
                fx::KillRule::Age => KillRule::Age,
                fx::KillRule::Outside(v) => KillRule::Volume {
                    shape: self.volume(v),
                    inside: false,
                },
                fx::KillRule::Inside(v) => KillRule::Volume {
                    shape: self.volume(v),
                    inside: true,
                },
                fx::KillRule::SpeedBelow(i) => {
                    KillRule::SpeedBelow(self.input(i, Some(Ty::F32), u, &of("SpeedBelow"))?)
                }
                fx::KillRule::When(i) => {
                    KillRule::When(self.input(i, Some(Ty::Bool), u, &of("When"))?)
                }
            }),
            fx::Node::Flock(f) => self.flock_op(f, span)?,
            fx::Node::Fluid(_) => {
                OpKind::Accelerate(self.generated(neighbors::FLUID_FORCE, span, Ctx::Update)?)
            }
            fx::Node::Spawn(_)
            | fx::Node::Value(_)
            | fx::Node::SubEmitter(_)
            | fx::Node::Neighbors(_) => {
                unreachable!("classified as emitters, values and sub-emitters")
            }
        };
        Some(Op {
            name: name.to_string(),
            kind_name: node.kind_name(),
            span,
            kind,
        })
    }

    pub(super) fn collider(&mut self, s: &fx::Spanned<fx::Collider>) -> Shape {
        match &s.value {
            fx::Collider::Plane { normal, offset } => Shape::Plane {
                normal: self.direction(normal, "the plane's normal"),
                offset: offset.value as f32,
            },
            fx::Collider::Sphere {
                center,
                radius,
                inside,
            } => Shape::Sphere {
                center: Self::vec3(center),
                radius: self.positive(radius, "the sphere's radius"),
                inside: *inside,
            },
            fx::Collider::Box {
                center,
                half,
                inside,
            } => Shape::Box {
                center: Self::vec3(center),
                half: self.half_extents(half, "the box's half extents"),
                inside: *inside,
            },
            fx::Collider::Mesh {
                file,
                scale,
                rotate,
                translate,
                maps,
                normals,
            } => {
                let placement = self.placement(scale, rotate, translate);
                let maps: Vec<_> = self
                    .maps(maps.as_ref(), s.span)
                    .into_iter()
                    .map(|(m, at)| {
                        self.count_depth_map(at);
                        m
                    })
                    .collect();
                // A bad scale is reported at the scale; loading would only
                // say it again at the file.
                let mesh = if placement.scale.is_finite() && placement.scale > 0.0 {
                    self.load_mesh(file, &placement)
                } else {
                    crate::mesh::Mesh {
                        positions: Vec::new(),
                        triangles: Vec::new(),
                    }
                };
                let normals = self.normals(normals.as_ref(), &maps);
                Shape::Mesh(Box::new(MeshShape {
                    file: file.value.clone(),
                    placement,
                    mesh,
                    maps,
                    normals,
                }))
            }
        }
    }

    /// A mesh collider's `normals`; `Table` where every map is `Float` (which
    /// stores the normal itself, so nothing reads the table) is a warning.
    fn normals(
        &mut self,
        normals: Option<&fx::Spanned<fx::NormalDecode>>,
        maps: &[crate::depthmap::MapSpec],
    ) -> crate::depthmap::Normals {
        use crate::depthmap::{Format, Normals};
        let Some(n) = normals else {
            return Normals::Alu;
        };
        match n.value {
            fx::NormalDecode::Alu => Normals::Alu,
            fx::NormalDecode::Table => {
                if !maps.is_empty() && maps.iter().all(|m| m.format() == Format::Float) {
                    self.diags.push(
                        Diagnostic::warning(
                            n.span,
                            "`normals: Table` has no effect: every map of this collider is \
                             `Float`, which stores the normal itself",
                        )
                        .with_label("no normal codes to decode")
                        .with_help(
                            "remove `normals`, or use `Fixed8` or `Fixed16` maps (8+8-bit \
                             normal codes) to read them from the table",
                        ),
                    );
                }
                Normals::Table
            }
        }
    }

    /// The bytes of a file named in the effect (relative to the effect
    /// file's folder: [`crate::assets::resolve`]) from the asset source,
    /// with the name it was asked for by.
    pub(super) fn read_asset(&mut self, written: &str) -> (String, Result<Vec<u8>, String>) {
        let name = crate::assets::resolve(self.file.name(), written);
        let bytes = self.assets.read(&name);
        (name, bytes)
    }

    /// Loads a collider's mesh, relative to the effect file; errors and the
    /// open-mesh warning point at the `file` string.
    /// A mesh's `scale` (more than 0, default 1), `rotate` and `translate`
    /// (default 0), as a collider's or an emitter's mesh is placed.
    pub(super) fn placement(
        &mut self,
        scale: &Option<fx::Num>,
        rotate: &Option<fx::V3>,
        translate: &Option<fx::V3>,
    ) -> crate::mesh::Placement {
        crate::mesh::Placement {
            scale: scale
                .as_ref()
                .map_or(1.0, |s| self.positive(s, "the mesh's scale")),
            rotate_deg: rotate
                .as_ref()
                .map_or(glam::Vec3::ZERO, |r| Self::vec3(r).into()),
            translate: translate
                .as_ref()
                .map_or(glam::Vec3::ZERO, |t| Self::vec3(t).into()),
        }
    }

    fn load_mesh(
        &mut self,
        file: &fx::Spanned<String>,
        placement: &crate::mesh::Placement,
    ) -> crate::mesh::Mesh {
        let (mesh, warnings) = self.load_mesh_quietly(file, placement);
        for w in &warnings {
            self.diags
                .push(Diagnostic::warning(file.span, w.to_string()).with_label("open mesh"));
        }
        mesh
    }

    /// [`Self::load_mesh`] leaving the warnings to the caller (an emitter's
    /// surface need not be closed); an error is reported at `file` and
    /// gives an empty mesh.
    pub(super) fn load_mesh_quietly(
        &mut self,
        file: &fx::Spanned<String>,
        placement: &crate::mesh::Placement,
    ) -> (crate::mesh::Mesh, Vec<crate::mesh::MeshWarning>) {
        let (name, bytes) = self.read_asset(&file.value);
        let path = std::path::Path::new(&name);
        let loaded = bytes
            .map_err(|message| crate::mesh::MeshError::Unreadable {
                path: path.to_owned(),
                message,
            })
            .and_then(|bytes| crate::mesh::parse_obj(path, &bytes, placement));
        match loaded {
            Ok(loaded) => (loaded.mesh, loaded.warnings),
            Err(e) => {
                self.error(Diagnostic::error(file.span, e.to_string()).with_label("this mesh"));
                let empty = crate::mesh::Mesh {
                    positions: Vec::new(),
                    triangles: Vec::new(),
                };
                (empty, Vec::new())
            }
        }
    }

    /// The maps of a mesh collider, each checked against the largest
    /// texture every device has (wgpu's default limit, 8192), each error at
    /// the value that is wrong; with the span each map is reported at.
    fn maps(
        &mut self,
        maps: Option<&fx::Spanned<fx::Maps>>,
        shape: Span,
    ) -> Vec<(crate::depthmap::MapSpec, Span)> {
        use crate::depthmap::{Format, Layers, MapSpec, SpecError, spec};
        let auto = |at: Span| spec::auto().into_iter().map(|m| (m, at)).collect();
        let Some(maps) = maps else {
            return auto(shape);
        };
        let list = match &maps.value {
            fx::Maps::Auto => return auto(maps.span),
            fx::Maps::List(list) => list,
        };
        if list.is_empty() {
            self.error(
                Diagnostic::error(maps.span, "a mesh collider needs at least one depth map")
                    .with_label("no maps")
                    .with_help("write `maps: Auto` (or leave `maps` out) for three two-sided maps"),
            );
        }
        let format = |f: &Option<fx::Spanned<fx::MapFormat>>, default: Format| {
            f.as_ref().map_or(default, |f| match f.value {
                fx::MapFormat::Float => Format::Float,
                fx::MapFormat::Fixed8 => Format::Fixed8,
                fx::MapFormat::Fixed16 => Format::Fixed16,
            })
        };
        let mut out = Vec::new();
        for m in list {
            let resolution = |l: &mut Self, r: &Option<fx::Num>| {
                r.as_ref().map_or(Some(spec::AUTO_RESOLUTION), |r| {
                    if r.value.fract() != 0.0 || r.value < 0.0 || r.value > u32::MAX as f64 {
                        l.error(
                            Diagnostic::error(
                                r.span,
                                "a map's `resolution` is a whole number of texels",
                            )
                            .with_label("not a whole number"),
                        );
                        None
                    } else {
                        Some(r.value as u32)
                    }
                })
            };
            // Where each kind of mistake is shown: at the value written,
            // else at the map.
            let (s, res_span, dir_span, format_span) = match &m.value {
                fx::MapDecl::Ortho {
                    direction,
                    resolution: r,
                    layers,
                    format: f,
                } => {
                    let layers = layers
                        .as_ref()
                        .map_or(Layers::FrontBack, |l| match l.value {
                            fx::MapLayers::Front => Layers::Front,
                            fx::MapLayers::Back => Layers::Back,
                            fx::MapLayers::FrontBack => Layers::FrontBack,
                        });
                    let default = if layers == Layers::FrontBack {
                        Format::Fixed16
                    } else {
                        Format::Fixed8
                    };
                    let Some(resolution) = resolution(self, r) else {
                        continue;
                    };
                    (
                        MapSpec::Ortho {
                            direction: Self::vec3(direction).into(),
                            resolution,
                            layers,
                            format: format(f, default),
                        },
                        r.as_ref().map(|r| r.span),
                        Some(direction.span),
                        f.as_ref().map(|f| f.span),
                    )
                }
                fx::MapDecl::Cube {
                    resolution: r,
                    format: f,
                } => {
                    let Some(resolution) = resolution(self, r) else {
                        continue;
                    };
                    (
                        MapSpec::Cube {
                            resolution,
                            format: format(f, Format::Fixed8),
                        },
                        r.as_ref().map(|r| r.span),
                        None,
                        f.as_ref().map(|f| f.span),
                    )
                }
            };
            if let Err(e) = s.check(MAX_MAP_DIMENSION) {
                let (at, label) = match e {
                    SpecError::Resolution { .. } => (res_span, "out of range"),
                    SpecError::BadDirection(_) => (dir_span, "no direction"),
                    SpecError::Fixed16NeedsFrontBack => (format_span, "needs `layers: FrontBack`"),
                    SpecError::Fixed16Cube => (format_span, "not for a cube"),
                };
                self.error(
                    Diagnostic::error(at.unwrap_or(m.span), e.to_string()).with_label(label),
                );
            }
            out.push((s, m.span));
        }
        out
    }

    /// Counts a mesh collider's map against [`crate::depthmap::MAX_MAPS`]
    /// (all colliders share one pass's bindings); the first map past the
    /// limit is an error.
    fn count_depth_map(&mut self, at: Span) {
        use crate::depthmap::MAX_MAPS;
        self.depth_maps += 1;
        if self.depth_maps == MAX_MAPS + 1 {
            self.error(
                Diagnostic::error(
                    at,
                    format!(
                        "too many depth maps: this is map {} of the effect, and one update pass \
                         binds at most {MAX_MAPS} (the maps of every mesh collider together)",
                        self.depth_maps
                    ),
                )
                .with_label(format!("map {}", self.depth_maps))
                .with_help(
                    "use fewer maps (`maps: Auto` is three), or merge colliders into one mesh",
                ),
            );
        }
    }

    pub(super) fn volume(&mut self, v: &fx::Spanned<fx::Volume>) -> Shape {
        match &v.value {
            fx::Volume::Box { center, half } => Shape::Box {
                center: Self::vec3(center),
                half: self.half_extents(half, "the box's half extents"),
                inside: false,
            },
            fx::Volume::Sphere { center, radius } => Shape::Sphere {
                center: Self::vec3(center),
                radius: self.positive(radius, "the sphere's radius"),
                inside: false,
            },
        }
    }
}

/// The largest 2D texture wgpu guarantees (its default limits): a map
/// larger than this is a compile error; the runtime checks the device again.
pub const MAX_MAP_DIMENSION: u32 = 8192;
