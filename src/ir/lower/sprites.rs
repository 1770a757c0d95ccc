//! How particles are drawn: sprites (their size, colour, blend, texture
//! and shape: rotation, orientation, flipbook) and trails. Must not know
//! how a draw path draws them (codegen reads [`Render::round_disc`]).

use super::*;

impl<'a> Lowerer<'a> {
    pub(super) fn render(&mut self, r: &'a fx::Spanned<fx::Render>) -> Option<Render> {
        let fx::Render::Sprites {
            size,
            color,
            blend,
            texture,
            order,
            rotation,
            orient,
            frames,
            frame,
            blend_frames,
            soft,
        } = &r.value
        else {
            return match &r.value {
                fx::Render::Meshes { .. } => self.meshes(r),
                _ => self.trails(r),
            };
        };
        let size = match size {
            Some(s) => self.sprite_size(s)?,
            None => self.add(ExprKind::Const([0.05, 0.0, 0.0, 0.0]), Ty::F32, r.span),
        };
        let color = match color {
            Some(c) => self.input(c, Some(Ty::Vec4), Ctx::Render, "the sprite `color`")?,
            None => self.add(ExprKind::Const([1.0; 4]), Ty::Vec4, r.span),
        };
        let textured = texture.is_some();
        let texture = texture.as_ref().and_then(|t| self.sprite_texture(t));
        let blend = blend.as_ref().map_or(Blend::Alpha, |b| b.value);
        let shape = SpriteShape {
            rotation: match rotation {
                Some(i) => {
                    Some(self.input(i, Some(Ty::F32), Ctx::Render, "the sprite `rotation`")?)
                }
                None => None,
            },
            orient: match orient {
                Some(o) => self.orient(o)?,
                None => Orient::FaceCamera,
            },
            oblong: self.exprs[size].ty == Ty::Vec2,
            flipbook: self.flipbook(
                r.span,
                frames,
                frame,
                blend_frames,
                textured,
                texture.as_ref(),
            ),
        };
        let weighted = match order {
            Some(o) if o.value == fx::AlphaOrder::Weighted => {
                if blend != Blend::Alpha {
                    self.error(
                        Diagnostic::error(o.span, "`order: Weighted` is for `blend: Alpha`")
                            .with_label("other blend modes need no order")
                            .with_help("remove `order:`, or use `blend: Alpha`"),
                    );
                } else if !shape.is_plain() {
                    self.error(
                        Diagnostic::error(o.span, "`order: Weighted` draws round camera-facing sprites only")
                            .with_label("weighted sprites are splatted, as discs")
                            .with_help("remove `order:` to draw turned, stretched or oblong sprites back to front"),
                    );
                } else if let Some(t) = &texture {
                    self.error(
                        Diagnostic::error(
                            o.span,
                            "`order: Weighted` draws the soft round sprite only",
                        )
                        .with_label("weighted sprites are splatted")
                        .with_related(t.span, "the texture")
                        .with_help(
                            "remove `texture:`, or `order:` to draw textured sprites back to front",
                        ),
                    );
                }
                true
            }
            _ => false,
        };
        Some(Render {
            size,
            color,
            blend,
            texture,
            trail: None,
            weighted,
            shape,
            soft: soft.as_ref().map(|d| self.soft(d, blend)),
            mesh: None,
        })
    }

    /// `Trails(..)`: the ring's numbers (its bytes against wgpu's default
    /// binding limit, reported at `length`), then `width` and `color`,
    /// where `u` is the place along the strip.
    fn trails(&mut self, r: &'a fx::Spanned<fx::Render>) -> Option<Render> {
        let fx::Render::Trails {
            length,
            every,
            width,
            color,
            blend,
        } = &r.value
        else {
            return None;
        };
        let n = self.count(length, "the trail's length", 2, Trail::MAX_LENGTH as i64);
        let every = every.as_ref().map_or(1, |e| {
            self.count(e, "the trail's `every`", 1, Trail::MAX_EVERY as i64)
        });
        let trail = Trail { length: n, every };
        if let Some(capacity) = self.capacity
            && trail.bytes(capacity) > Trail::MAX_BYTES
        {
            let fits = Trail::MAX_BYTES / (capacity as u64 * 16);
            self.error(
                Diagnostic::error(
                    length.span,
                    format!(
                        "a trail of {n} positions for capacity {capacity} needs {:.1} MiB, more than the {} MiB one buffer may hold",
                        trail.bytes(capacity) as f64 / 1048576.0,
                        Trail::MAX_BYTES >> 20
                    ),
                )
                .with_label("capacity x length x 16 bytes")
                .with_help(format!(
                    "lower `length` to at most {fits}, or lower `capacity`"
                )),
            );
        }
        self.trail_inputs = true;
        let size = match width {
            Some(s) => self
                .input(s, Some(Ty::F32), Ctx::Render, "the trail's `width`")
                .inspect(|&h| self.const_non_negative(h, s.span, "trail width")),
            None => Some(self.add(ExprKind::Const([0.05, 0.0, 0.0, 0.0]), Ty::F32, r.span)),
        };
        let color = match color {
            Some(c) => self.input(c, Some(Ty::Vec4), Ctx::Render, "the trail's `color`"),
            None => Some(self.add(ExprKind::Const([1.0; 4]), Ty::Vec4, r.span)),
        };
        self.trail_inputs = false;
        Some(Render {
            size: size?,
            color: color?,
            blend: blend.as_ref().map_or(Blend::Alpha, |b| b.value),
            texture: None,
            trail: Some(trail),
            weighted: false,
            shape: SpriteShape::default(),
            soft: None,
            mesh: None,
        })
    }

    /// `soft: d`: more than 0, on a blended sprite (an opaque one has no
    /// alpha to fade).
    fn soft(&mut self, d: &fx::Num, blend: Blend) -> f32 {
        if blend == Blend::Opaque {
            self.error(
                Diagnostic::error(d.span, "`soft` fades blended sprites; these are opaque")
                    .with_label("an opaque sprite has no alpha to fade")
                    .with_help("use `blend: Alpha` or `blend: Additive`, or remove `soft`"),
            );
        }
        self.positive(d, "`soft`")
    }

    /// `size`: an f32 radius or a vec2 of half extents, not negative.
    fn sprite_size(&mut self, s: &'a fx::Input) -> Option<Handle<Expr>> {
        let h = self.input(s, None, Ctx::Render, "the sprite `size`")?;
        let ty = self.exprs[h].ty;
        if ty != Ty::F32 && ty != Ty::Vec2 {
            self.error(
                Diagnostic::error(
                    s.span,
                    format!("the sprite `size` must be f32 or vec2, found {}", ty.name()),
                )
                .with_label(format!("this is {}", ty.name()))
                .with_help("give one radius, or (half width, half height)"),
            );
            return None;
        }
        if let ExprKind::Const(c) = self.exprs[h].kind
            && let Some(bad) = c[..ty.width()].iter().find(|&&x| x < 0.0)
        {
            self.error(
                Diagnostic::error(
                    s.span,
                    format!("sprite size must not be negative, found {bad}"),
                )
                .with_label("negative"),
            );
        }
        Some(h)
    }

    fn orient(&mut self, o: &'a fx::Spanned<fx::Orient>) -> Option<Orient> {
        Some(match &o.value {
            fx::Orient::FaceCamera => Orient::FaceCamera,
            fx::Orient::AlongVelocity { stretch } => Orient::AlongVelocity {
                stretch: self.input(
                    stretch,
                    Some(Ty::F32),
                    Ctx::Render,
                    "the sprite's `stretch`",
                )?,
            },
            fx::Orient::Fixed(n) => Orient::Fixed {
                normal: self.direction(n, "the sprite's normal"),
            },
        })
    }

    /// `frames`, `frame` and `blend_frames`: a flipbook needs a texture
    /// whose size the cells divide (read from the PNG's header).
    fn flipbook(
        &mut self,
        at: Span,
        frames: &'a Option<fx::Spanned<(fx::Spanned<i64>, fx::Spanned<i64>)>>,
        frame: &'a Option<fx::Input>,
        blend_frames: &Option<fx::Spanned<bool>>,
        textured: bool,
        texture: Option<&SpriteTexture>,
    ) -> Option<Flipbook> {
        let Some(frames) = frames else {
            if let Some(f) = frame {
                self.error(
                    Diagnostic::error(f.span, "`frame` needs `frames`")
                        .with_label("no flipbook")
                        .with_help("say how the texture is cut: `frames: (columns, rows)`"),
                );
            }
            if let Some(b) = blend_frames {
                self.error(
                    Diagnostic::error(b.span, "`blend_frames` needs `frames`")
                        .with_label("no flipbook")
                        .with_help("say how the texture is cut: `frames: (columns, rows)`"),
                );
            }
            return None;
        };
        let (c, r) = &frames.value;
        let columns = self.count(c, "a flipbook's columns", 1, 256);
        let rows = self.count(r, "a flipbook's rows", 1, 256);
        let Some(texture) = texture else {
            if textured {
                // The texture's own error says what is wrong with it.
                return None;
            }
            self.error(
                Diagnostic::error(frames.span, "a flipbook needs a `texture`")
                    .with_label("cells of which texture?")
                    .with_help("add `texture: \"atlas.png\"`, the frames laid out in a grid"),
            );
            return None;
        };
        if let Some((w, h)) = png_size(&texture.bytes.0) {
            for (n, side, what, span) in
                [(columns, w, "width", c.span), (rows, h, "height", r.span)]
            {
                if n > 0 && side % n != 0 {
                    self.error(
                        Diagnostic::error(
                            span,
                            format!(
                                "{n} cells do not divide the texture's {what} of {side} pixels"
                            ),
                        )
                        .with_label(format!("{side} / {n} is not whole"))
                        .with_related(texture.span, "the texture"),
                    );
                }
            }
        }
        let frame = match frame {
            Some(f) => self.input(f, Some(Ty::F32), Ctx::Render, "the flipbook's `frame`")?,
            None => {
                // The whole book over a lifetime.
                let life = self.life(at);
                let n = self.add(
                    ExprKind::Const([(columns * rows) as f32, 0.0, 0.0, 0.0]),
                    Ty::F32,
                    at,
                );
                self.add(ExprKind::Binary(BinOp::Mul, life, n), Ty::F32, at)
            }
        };
        Some(Flipbook {
            columns,
            rows,
            frame,
            blend: blend_frames.as_ref().is_some_and(|b| b.value),
        })
    }

    /// `texture: "file.png"`: resolved against the effect file's folder and
    /// checked here (exists, readable, starts with the PNG signature), so a
    /// wrong path is an error at the string; the renderer decodes it.
    fn sprite_texture(&mut self, t: &fx::Spanned<String>) -> Option<SpriteTexture> {
        const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        let (name, bytes) = self.read_asset(&t.value);
        let problem = match &bytes {
            Ok(b) if b.starts_with(&PNG_SIGNATURE) => None,
            Ok(b) if b.len() < PNG_SIGNATURE.len() => {
                Some(format!("`{name}` is too short to be a PNG file"))
            }
            Ok(_) => Some(format!("`{name}` is not a PNG file")),
            Err(e) => Some(format!("cannot read the sprite texture `{name}`: {e}")),
        };
        if let Some(message) = problem {
            self.diags.push(
                Diagnostic::error(t.span, message)
                    .with_label("the sprite texture")
                    .with_help("the path is relative to the effect file; give a PNG image, or remove `texture:` for the soft round sprite"),
            );
            return None;
        }
        Some(SpriteTexture {
            written: t.value.clone(),
            name,
            bytes: crate::assets::AssetBytes(bytes.ok()?.into()),
            span: t.span,
        })
    }
}

/// A PNG's width and height, from its header (the IHDR chunk that must
/// come first); `None` if the bytes are too short to hold it.
fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let word = |at: usize| Some(u32::from_be_bytes(bytes.get(at..at + 4)?.try_into().ok()?));
    Some((word(16)?, word(20)?))
}
