//! Inputs in every form, the nodes of every kind, and whole effect files,
//! with the one out-of-range value marked.

use std::fmt::Write as _;

use super::{BAD_CLOSE, BAD_OPEN, Case, Ctx, Gen, NUMERIC, Ty, f};

impl Gen {
    // ----- inputs -------------------------------------------------------------

    /// An input of type `ty` in one of its forms. `nonneg`: the value must
    /// not be negative (drag, coupling, sprite size).
    pub(crate) fn input(&mut self, ty: Ty, ctx: Ctx, nonneg: bool) -> String {
        let (lo, hi) = if nonneg { (0.0, 3.0) } else { (-10.0, 10.0) };
        loop {
            match self.rng.below(11) {
                0 | 1 => {
                    return if ty.width() == 1 {
                        self.num(lo, hi)
                    } else {
                        self.vec_lit(ty.width(), lo, hi)
                    };
                }
                2 => {
                    let inner = self.input(ty, ctx, nonneg);
                    if !inner.starts_with("Const(") {
                        return format!("Const({inner})");
                    }
                }
                3 => {
                    let ps: Vec<String> = self
                        .params
                        .iter()
                        .filter(|p| p.1 == ty && (p.2 || !nonneg))
                        .map(|p| p.0.clone())
                        .collect();
                    if !ps.is_empty() {
                        return format!("Param(\"{}\")", self.rng.pick(&ps));
                    }
                }
                4 if !nonneg => {
                    let vs = self.values_for(ty, ctx);
                    if !vs.is_empty() {
                        let v = self.rng.pick(&vs).clone();
                        self.read_value(&v);
                        return format!("Node(\"{v}\")");
                    }
                }
                5 if !nonneg => {
                    let mut a: Vec<String> = self
                        .attrs
                        .iter()
                        .filter(|a| a.1 == ty)
                        .map(|a| a.0.clone())
                        .collect();
                    if ty == Ty::V3 && ctx != Ctx::Frame {
                        a.push("velocity".into());
                    }
                    a.retain(|n| self.can_read(ctx, n));
                    if !a.is_empty() {
                        let n = self.rng.pick(&a).clone();
                        self.reads.push(n.clone());
                        return format!("Attr(\"{n}\")");
                    }
                }
                6 | 7 => {
                    let mut e = self.expr_string(ty, ctx);
                    if nonneg {
                        e = format!("abs({e})");
                    }
                    return if self.rng.chance(50) {
                        format!("\"{e}\"")
                    } else {
                        format!("Expr(\"{e}\")")
                    };
                }
                8 if ctx != Ctx::Frame => {
                    let n = ty.width();
                    let a = self.rng.range(lo, hi);
                    let b = a + self.rng.range(0.1, 3.0);
                    let (sa, sb) = if n == 1 {
                        (f(a), f(b))
                    } else {
                        let t = |x: f64| format!("({})", vec![f(x); n].join(", "));
                        (t(a), t(b))
                    };
                    let good = format!("Uniform({sa}, {sb})");
                    return self.site(
                        good,
                        |_| format!("Uniform({sb}, {sa})"),
                        "Uniform with low above high",
                    );
                }
                9 | 10 if self.can_read(ctx, "lifetime") => {
                    self.reads.push("lifetime".into());
                    let keys = 1 + self.rng.below(3);
                    let mut life: Vec<f64> = (0..keys).map(|_| self.rng.range(0.0, 1.0)).collect();
                    life.sort_by(f64::total_cmp);
                    // Keys closer than the compiler allows are an error of
                    // their own; keep them apart.
                    for i in 1..life.len() {
                        if life[i] - life[i - 1] < 0.05 {
                            life[i] = life[i - 1] + 0.05;
                        }
                    }
                    let mut items = Vec::new();
                    for (i, t) in life.iter().enumerate() {
                        let v = if ty.width() == 1 {
                            self.num(lo, hi)
                        } else {
                            self.vec_lit(ty.width(), lo, hi)
                        };
                        let key = if i > 0 && i + 1 == life.len() {
                            // Out of order: the last key before the one
                            // ahead of it (which is at least 0.05).
                            self.site(f(*t), |_| "0.000".into(), "gradient key out of order")
                        } else {
                            f(*t)
                        };
                        items.push(format!("({key}, {v})"));
                    }
                    return format!("Gradient([{}])", items.join(", "));
                }
                _ => {}
            }
        }
    }

    // ----- nodes ---------------------------------------------------------------

    pub(crate) fn shape(&mut self) -> String {
        match self.rng.below(6) {
            0 => format!("Point({})", self.vec_lit(3, -1.0, 1.0)),
            1 => format!(
                "Sphere(center: {}, radius: {}, surface: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.positive(0.05, 1.5, "spawn sphere radius"),
                self.rng.chance(50)
            ),
            2 => {
                let half = self.rng.range(0.0, 1.0);
                let good = if self.rng.chance(15) {
                    // A flat box: zero extents are allowed.
                    format!("(0.0, {}, 0.0)", f(half))
                } else {
                    self.vec_lit(3, 0.0, 1.0)
                };
                let half = self.site(good, |_| "(0.5, -0.5, 0.5)".into(), "spawn box half");
                format!("Box(center: {}, half: {half})", self.vec_lit(3, -1.0, 1.0))
            }
            4 => {
                // The shipped meshes, small ones (inside a mesh, the birth
                // pass tests every triangle for each try).
                let (file, on) = *self.rng.pick(&[
                    ("meshes/box.obj", "Volume"),
                    ("meshes/box.obj", "Surface"),
                    ("meshes/sphere.obj", "Surface"),
                ]);
                format!(
                    "Mesh(file: \"{file}\", scale: {}, translate: {}, on: {on})",
                    self.positive(0.2, 2.0, "spawn mesh scale"),
                    self.vec_lit(3, -1.0, 1.0)
                )
            }
            3 => format!(
                "Disc(center: {}, normal: {}, radius: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.direction("disc normal"),
                self.positive(0.05, 1.5, "disc radius")
            ),
            _ => {
                let angle = *self.rng.pick(&[0.0, 5.0, 30.0, 90.0, 135.0, 180.0]);
                let angle = self.site(
                    f(angle),
                    |r| f(*r.pick(&[-10.0, 180.5, 270.0])),
                    "cone angle",
                );
                let radius = if self.rng.chance(50) {
                    format!(", radius: {}", self.non_negative(0.0, 0.5, "cone radius"))
                } else {
                    String::new()
                };
                format!(
                    "Cone(apex: {}, axis: {}, angle: {angle}{radius})",
                    self.vec_lit(3, -1.0, 1.0),
                    self.direction("cone axis")
                )
            }
        }
    }

    pub(crate) fn spawn(&mut self, needs_lifetime: bool) -> String {
        let mut fields = Vec::new();
        if self.rng.chance(80) {
            let ps: Vec<String> = self
                .params
                .iter()
                .filter(|p| p.1 == Ty::F32 && p.2)
                .map(|p| p.0.clone())
                .collect();
            let rate = if !ps.is_empty() && self.rng.chance(30) {
                format!("Param(\"{}\")", self.rng.pick(&ps))
            } else {
                let good = self.num(0.0, 3000.0);
                self.site(good, |r| f(-r.range(1.0, 100.0)), "negative rate")
            };
            fields.push(format!("rate: {rate}"));
        }
        if fields.is_empty() || self.rng.chance(40) {
            let mut bursts = Vec::new();
            for _ in 0..1 + self.rng.below(2) {
                let at = f(self.rng.range(0.0, 0.05));
                let at = self.site(at, |r| f(-r.range(0.1, 1.0)), "burst at");
                let count = (1 + self.rng.below(200)).to_string();
                let count = self.site(
                    count,
                    |r| r.pick(&["0", "-5", "67108865"]).to_string(),
                    "burst count",
                );
                let mut b = format!("Burst(at: {at}, count: {count}");
                if self.rng.chance(50) {
                    let every = self.positive(0.02, 0.1, "burst every");
                    write!(b, ", every: {every}").unwrap();
                    if self.rng.chance(50) {
                        let times = (1 + self.rng.below(5)).to_string();
                        let times = self.site(times, |_| "0".into(), "burst times");
                        write!(b, ", times: {times}").unwrap();
                    }
                }
                b.push(')');
                bursts.push(b);
            }
            fields.push(format!("bursts: [{}]", bursts.join(", ")));
        }
        fields.push(format!("shape: {}", self.shape()));
        // Which attributes this emitter initialises, in file order; each
        // init may read only those before it (or itself: its default).
        let mut names: Vec<(String, Ty)> = Vec::new();
        if self.rng.chance(85) {
            names.push(("velocity".into(), Ty::V3));
        }
        if needs_lifetime || self.rng.chance(60) {
            names.push(("lifetime".into(), Ty::F32));
        }
        if self.rng.chance(15) {
            names.push(("position".into(), Ty::V3));
        }
        for (name, ty) in self.attrs.clone() {
            if self.rng.chance(70) {
                names.push((name, ty));
            }
        }
        let mut init = Vec::new();
        for (i, (name, ty)) in names.iter().enumerate() {
            self.forbidden = names[i + 1..].iter().map(|n| n.0.clone()).collect();
            let v = if name == "lifetime" {
                match self.rng.below(3) {
                    0 => {
                        let good = self.num(0.05, 2.0);
                        self.site(good, |r| f(-r.range(0.0, 1.0)), "lifetime")
                    }
                    1 => {
                        let lo = self.num(0.05, 1.0);
                        let lo = self.site(lo, |_| "0.000".into(), "lifetime Uniform low end");
                        format!("Uniform({lo}, {})", self.num(1.0, 2.0))
                    }
                    _ => format!("\"0.05 + abs({})\"", self.expr_string(Ty::F32, Ctx::Birth)),
                }
            } else {
                self.input(*ty, Ctx::Birth, false)
            };
            init.push(format!("\"{name}\": {v}"));
        }
        self.forbidden.clear();
        fields.push(format!("init: {{ {} }}", init.join(", ")));
        format!(
            "Spawn(\n            {},\n        )",
            fields.join(",\n            ")
        )
    }

    pub(crate) fn falloff(&mut self) -> &'static str {
        ["Constant", "Linear", "InverseSquare"][self.rng.below(3)]
    }

    pub(crate) fn collider(&mut self) -> String {
        match self.rng.below(if self.uses_mesh { 3 } else { 4 }) {
            0 => format!(
                "Plane(normal: {}, offset: {})",
                self.direction("plane normal"),
                self.num(-2.0, 1.0)
            ),
            1 => format!(
                "Sphere(center: {}, radius: {}, inside: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.positive(0.1, 3.0, "collider sphere radius"),
                self.rng.chance(40)
            ),
            2 => format!(
                "Box(center: {}, half: {}, inside: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.half_extents("collider box half"),
                self.rng.chance(40)
            ),
            _ => {
                self.uses_mesh = true;
                let mesh = concat!(env!("CARGO_MANIFEST_DIR"), "/meshes/box.obj");
                format!(
                    "Mesh(file: \"{mesh}\", scale: {}, translate: {})",
                    self.positive(0.5, 2.0, "mesh scale"),
                    self.vec_lit(3, -0.5, 0.5)
                )
            }
        }
    }

    pub(crate) fn volume(&mut self) -> String {
        if self.rng.chance(50) {
            format!(
                "Box(center: {}, half: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.half_extents("kill box half")
            )
        } else {
            format!(
                "Sphere(center: {}, radius: {})",
                self.vec_lit(3, -1.0, 1.0),
                self.positive(0.5, 5.0, "kill sphere radius")
            )
        }
    }

    /// An operation node of kind `k` (0..=11).
    pub(crate) fn op(&mut self, k: usize) -> String {
        let u = Ctx::Update;
        match k {
            0 => format!("Gravity({})", self.input(Ty::V3, u, false)),
            1 => format!("Force({})", self.input(Ty::V3, u, false)),
            2 => {
                let k = if self.rng.chance(40) {
                    self.non_negative(0.0, 3.0, "drag")
                } else {
                    self.input(Ty::F32, u, true)
                };
                format!("Drag({k})")
            }
            3 => {
                let c = if self.rng.chance(40) {
                    self.non_negative(0.0, 3.0, "coupling")
                } else {
                    self.input(Ty::F32, u, true)
                };
                format!(
                    "Wind(velocity: {}, coupling: {c})",
                    self.input(Ty::V3, u, false)
                )
            }
            4 => {
                let mut s = format!(
                    "Attractor(center: {}, strength: {}",
                    self.input(Ty::V3, u, false),
                    self.input(Ty::F32, u, false)
                );
                if self.rng.chance(70) {
                    write!(s, ", falloff: {}", self.falloff()).unwrap();
                }
                if self.rng.chance(50) {
                    write!(
                        s,
                        ", radius: {}",
                        self.positive(0.5, 5.0, "attractor radius")
                    )
                    .unwrap();
                }
                s + ")"
            }
            5 => {
                let mut s = format!(
                    "Vortex(center: {}, axis: {}, strength: {}",
                    self.input(Ty::V3, u, false),
                    self.direction("vortex axis"),
                    self.input(Ty::F32, u, false)
                );
                if self.rng.chance(50) {
                    write!(s, ", falloff: {}", self.falloff()).unwrap();
                }
                if self.rng.chance(50) {
                    write!(s, ", radius: {}", self.positive(0.5, 5.0, "vortex radius")).unwrap();
                }
                if self.rng.chance(50) {
                    write!(s, ", pull: {}", self.input(Ty::F32, u, false)).unwrap();
                }
                s + ")"
            }
            6 => {
                let mut s = format!(
                    "Turbulence(strength: {}, scale: {}",
                    self.input(Ty::F32, u, false),
                    self.positive(0.1, 3.0, "turbulence scale")
                );
                if self.rng.chance(60) {
                    write!(s, ", noise: {}", self.rng.pick(&["Curl", "Value"])).unwrap();
                }
                if self.rng.chance(50) {
                    write!(s, ", speed: {}", self.num(-1.0, 1.0)).unwrap();
                }
                s + ")"
            }
            7 => {
                let mut targets: Vec<(String, Ty)> = self.attrs.clone();
                targets.push(("velocity".into(), Ty::V3));
                targets.push(("position".into(), Ty::V3));
                targets.push(("lifetime".into(), Ty::F32));
                let (attr, ty) = self.rng.pick(&targets).clone();
                let value = if attr == "lifetime" {
                    self.sets_lifetime = true;
                    format!("\"0.05 + abs({})\"", self.expr_string(Ty::F32, u))
                } else {
                    self.input(ty, u, false)
                };
                format!("Set(attr: \"{attr}\", value: {value})")
            }
            8 => {
                let mut s = format!("Collide(shape: {}", self.collider());
                if self.rng.chance(60) {
                    write!(s, ", restitution: {}", self.unit("restitution")).unwrap();
                }
                if self.rng.chance(60) {
                    write!(s, ", friction: {}", self.unit("friction")).unwrap();
                }
                if self.rng.chance(60) {
                    write!(
                        s,
                        ", on_contact: {}",
                        self.rng.pick(&["Bounce", "Stick", "Kill"])
                    )
                    .unwrap();
                }
                if self.rng.chance(40) {
                    write!(
                        s,
                        ", radius: {}",
                        self.non_negative(0.0, 0.1, "particle radius")
                    )
                    .unwrap();
                }
                if self.rng.chance(30) {
                    s.push_str(", movable: true");
                }
                s + ")"
            }
            9 => format!(
                "Kill({}({}))",
                self.rng.pick(&["Outside", "Inside"]),
                self.volume()
            ),
            10 => format!("Kill(SpeedBelow({}))", self.input(Ty::F32, u, false)),
            _ => {
                let c = self.cond(u, 2);
                format!("Kill(When(\"{c}\"))")
            }
        }
    }

    pub(crate) fn case(&mut self, id: u64) -> Case {
        let mut t = String::new();
        writeln!(t, "// random graph {id}").unwrap();
        writeln!(t, "Effect(").unwrap();
        writeln!(t, "    name: \"random {id}\",").unwrap();
        let cap = *self.rng.pick(&[1u32, 64, 256, 1000, 2048]);
        let cap = self.site(
            cap.to_string(),
            |r| r.pick(&["0", "67108865", "-1"]).to_string(),
            "capacity",
        );
        writeln!(t, "    capacity: {cap},").unwrap();
        if self.rng.chance(60) {
            let seed = self.rng.below(1 << 20).to_string();
            let seed = self.site(seed, |r| r.pick(&["-1", "4294967296"]).to_string(), "seed");
            writeln!(t, "    seed: {seed},").unwrap();
        }
        if self.rng.chance(40) {
            let ts = *self.rng.pick(&[0.001, 0.01, 0.016667, 0.05, 0.1, 1.0]);
            let ts = self.site(
                f(ts),
                |r| r.pick(&["0.0", "-0.01", "1.5"]).to_string(),
                "time_step",
            );
            writeln!(t, "    time_step: {ts},").unwrap();
        }
        if self.rng.chance(60) {
            let a = self.rng.pick(&["CpuHeap", "GpuFreeList"]);
            writeln!(t, "    allocator: {a},").unwrap();
        }
        if self.rng.chance(40) {
            let p = self.rng.pick(&["Fused", "Split"]);
            writeln!(t, "    passes: {p},").unwrap();
        }
        if self.rng.chance(40) {
            let i = self.rng.pick(&["SemiImplicitEuler", "Verlet"]);
            writeln!(t, "    integrate: {i},").unwrap();
        }
        // Attributes and parameters of every type.
        for i in 0..self.rng.below(4) {
            let ty = *self.rng.pick(&NUMERIC);
            self.attrs.push((format!("a{i}"), ty));
        }
        let attrs: Vec<String> = self
            .attrs
            .iter()
            .map(|(n, ty)| format!("\"{n}\": {}", ty.file_name()))
            .collect();
        writeln!(t, "    attributes: {{ {} }},", attrs.join(", ")).unwrap();
        let mut params = Vec::new();
        for i in 0..self.rng.below(5) {
            let ty = *self.rng.pick(&NUMERIC);
            let nonneg = self.rng.chance(50);
            let (lo, hi) = if nonneg { (0.0, 10.0) } else { (-10.0, 10.0) };
            let comps: Vec<String> = (0..ty.width()).map(|_| self.num(lo, hi)).collect();
            let kind = if ty == Ty::V4 && self.rng.chance(50) {
                "Color"
            } else {
                ty.file_name()
            };
            params.push(format!("\"p{i}\": {kind}({})", comps.join(", ")));
            self.params.push((format!("p{i}"), ty, nonneg));
        }
        writeln!(t, "    params: {{ {} }},", params.join(", ")).unwrap();

        // Operations first (to know whether Kill(Age) needs lifetimes), but
        // written after the emitters and values.
        let mut values = Vec::new();
        for i in 0..self.rng.below(4) {
            let ty = *self.rng.pick(&NUMERIC);
            self.reads.clear();
            let e = self.expr_string(ty, Ctx::Update);
            let uses_rand = e.contains("rand") || e.contains("uniform");
            let reads = std::mem::take(&mut self.reads);
            values.push(format!(
                "        \"v{i}\": Value(\"clamp({e}, -100.0, 100.0)\"),"
            ));
            self.values.push((format!("v{i}"), ty, uses_rand, reads));
        }
        let n_ops = self.rng.below(7);
        let mut ops = Vec::new();
        for i in 0..n_ops {
            let k = self.rng.below(13);
            let text = if k == 12 {
                "Kill(Age)".into()
            } else {
                self.op(k)
            };
            ops.push((format!("o{i}"), text));
        }
        let kill_age = ops.iter().any(|(_, o)| o == "Kill(Age)");
        let emitters: Vec<String> = (0..1 + self.rng.below(2))
            .map(|i| format!("        \"e{i}\": {},", self.spawn(kill_age)))
            .collect();
        writeln!(t, "    nodes: {{").unwrap();
        for e in &emitters {
            writeln!(t, "{e}").unwrap();
        }
        for v in &values {
            writeln!(t, "{v}").unwrap();
        }
        for (name, o) in &ops {
            writeln!(t, "        \"{name}\": {o},").unwrap();
        }
        if self.bad_left && self.rng.chance(20) {
            // A reference to a node that does not exist.
            self.bad_left = false;
            self.bad_what = Some("unknown node".into());
            writeln!(
                t,
                "        \"late\": Force(Node({BAD_OPEN}\"nowhere\"{BAD_CLOSE})),"
            )
            .unwrap();
            ops.push(("late".into(), String::new()));
        }
        writeln!(t, "    }},").unwrap();
        let update: Vec<String> = ops.iter().map(|(n, _)| format!("\"{n}\"")).collect();
        writeln!(t, "    update: [{}],", update.join(", ")).unwrap();
        let blend = *self.rng.pick(&["Alpha", "Additive", "Opaque"]);
        if self.rng.chance(40) || blend == "Alpha" {
            let ppf = (1 + self.rng.below(8)).to_string();
            let ppf = self.site(
                ppf,
                |r| r.pick(&["0", "1025"]).to_string(),
                "passes_per_frame",
            );
            let key = if self.rng.chance(40) {
                format!(", key: {}", self.input(Ty::F32, Ctx::Frame, false))
            } else {
                String::new()
            };
            if self.rng.chance(30) {
                writeln!(t, "    sort: Full,").unwrap();
            } else {
                writeln!(t, "    sort: OddEvenMerge(passes_per_frame: {ppf}{key}),").unwrap();
            }
        }
        if self.rng.chance(12) {
            // Mesh particles: a shipped mesh, closed or open.
            let file = *self.rng.pick(&["meshes/box.obj", "meshes/leaf.obj"]);
            let mut r = vec![format!("file: \"{file}\"")];
            if self.rng.chance(60) {
                r.push(format!("scale: {}", self.input(Ty::F32, Ctx::Frame, true)));
            }
            match self.rng.below(4) {
                0 => r.push("orient: Random".into()),
                1 => r.push("orient: AlongVelocity".into()),
                2 => r.push(format!(
                    "orient: Rotation({})",
                    self.input(Ty::V3, Ctx::Frame, false)
                )),
                _ => {}
            }
            if self.rng.chance(60) {
                r.push(format!("color: {}", self.input(Ty::V4, Ctx::Frame, false)));
            }
            writeln!(t, "    render: Meshes({}),", r.join(", ")).unwrap();
        } else if self.rng.chance(80) {
            let mut r = Vec::new();
            if self.rng.chance(70) {
                let size = if self.rng.chance(30) {
                    self.non_negative(0.0, 0.1, "sprite size")
                } else {
                    self.input(Ty::F32, Ctx::Frame, true)
                };
                r.push(format!("size: {size}"));
            }
            if self.rng.chance(70) {
                r.push(format!("color: {}", self.input(Ty::V4, Ctx::Frame, false)));
            }
            r.push(format!("blend: {blend}"));
            if self.rng.chance(20) {
                r.push(format!(
                    "rotation: {}",
                    self.input(Ty::F32, Ctx::Frame, false)
                ));
            }
            match self.rng.below(10) {
                0 => r.push(format!(
                    "orient: AlongVelocity(stretch: {})",
                    self.input(Ty::F32, Ctx::Frame, false)
                )),
                1 => r.push(format!(
                    "orient: Fixed({})",
                    self.direction("sprite normal")
                )),
                _ => {}
            }
            if blend != "Opaque" && self.rng.chance(15) {
                r.push(format!(
                    "soft: {}",
                    self.positive(0.05, 0.5, "soft distance")
                ));
            }
            writeln!(t, "    render: Sprites({}),", r.join(", ")).unwrap();
        }
        if self.rng.chance(30) {
            let eye = self.vec_lit(3, -5.0, 5.0);
            let target = self.site(eye.clone(), |_| String::new(), "view target at the eye");
            let target = if target.ends_with(BAD_CLOSE) {
                format!("{BAD_OPEN}{eye}{BAD_CLOSE}")
            } else {
                self.vec_lit(3, -1.0, 1.0)
            };
            let fov = self.num(10.0, 120.0);
            let fov = self.site(
                fov,
                |r| r.pick(&["0.0", "180.0", "-5.0"]).to_string(),
                "fov",
            );
            writeln!(
                t,
                "    view: View(eye: {eye}, target: {target}, fov: {fov}),"
            )
            .unwrap();
        }
        writeln!(t, ")").unwrap();

        let bad = t
            .find(BAD_OPEN)
            .map(|at| (at, self.bad_what.clone().unwrap_or_default()));
        let text = t.replace([BAD_OPEN, BAD_CLOSE], "");
        Case {
            text,
            bad,
            kill_age,
            sets_lifetime: self.sets_lifetime,
        }
    }
}
