//! Names: identifiers, declared attributes and parameters, the node table
//! (emitters, values, operations; duplicates) and the `update` list, and
//! the "unknown name" messages with their suggestions. Must not lower
//! expressions or check types.

use super::*;
use crate::diag::{self, name_help};

impl<'a> Lowerer<'a> {
    pub(super) fn identifier(&mut self, name: &fx::Name, what: &str) -> bool {
        let ok = name
            .value
            .starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            && name
                .value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            self.error(
                Diagnostic::error(
                    name.span,
                    format!("`{}` is not a valid {what} name", name.value),
                )
                .with_label("letters, digits and `_`, not starting with a digit"),
            );
            return false;
        }
        if RESERVED.contains(&name.value.as_str()) {
            self.error(
                Diagnostic::error(name.span, format!("`{}` is a built-in name", name.value))
                    .with_label(format!("choose another {what} name")),
            );
            return false;
        }
        true
    }

    pub(super) fn declare_attributes(&mut self, src: &fx::System) {
        for (role, name, ty) in [
            (AttrRole::Position, "position", Ty::Vec3),
            (AttrRole::Velocity, "velocity", Ty::Vec3),
            (AttrRole::Age, "age", Ty::F32),
            (AttrRole::Lifetime, "lifetime", Ty::F32),
        ] {
            self.attrs.append(Attribute {
                name: name.into(),
                ty,
                role,
                span: Span::default(),
            });
        }
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for (name, ty) in src.attributes.iter() {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("attribute `{}` is declared twice", name.value),
                    )
                    .with_related(*first, "first declared here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if !self.identifier(name, "attribute") {
                continue;
            }
            self.attrs.append(Attribute {
                name: name.value.clone(),
                ty: match ty.value {
                    fx::AttrType::F32 => Ty::F32,
                    fx::AttrType::Vec2 => Ty::Vec2,
                    fx::AttrType::Vec3 => Ty::Vec3,
                    fx::AttrType::Vec4 => Ty::Vec4,
                },
                role: AttrRole::Author,
                span: name.span,
            });
        }
        for (h, a) in self.attrs.iter() {
            self.attr_index.entry(a.name.clone()).or_insert(h);
        }
    }

    pub(super) fn declare_params(&mut self, src: &fx::Shared) {
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for (name, value) in src.params.iter() {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("parameter `{}` is declared twice", name.value),
                    )
                    .with_related(*first, "first declared here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if !self.identifier(name, "parameter") {
                continue;
            }
            let (ty, v, color) = match value.value {
                fx::ParamValue::F32(x) => (Ty::F32, [x, 0.0, 0.0, 0.0], false),
                fx::ParamValue::Vec2(x, y) => (Ty::Vec2, [x, y, 0.0, 0.0], false),
                fx::ParamValue::Vec3(x, y, z) => (Ty::Vec3, [x, y, z, 0.0], false),
                fx::ParamValue::Vec4(x, y, z, w) => (Ty::Vec4, [x, y, z, w], false),
                fx::ParamValue::Color(r, g, b, a) => (Ty::Vec4, [r, g, b, a], true),
            };
            self.params.append(Param {
                name: name.value.clone(),
                ty,
                default: v.map(|x| x as f32),
                color,
                span: name.span,
                default_span: value.span,
                ranges: Vec::new(),
            });
        }
        for (h, p) in self.params.iter() {
            self.param_index.entry(p.name.clone()).or_insert(h);
        }
    }

    /// Splits nodes into emitters, value nodes and operations; reports duplicates.
    #[allow(clippy::type_complexity)] // three plain lists; a struct would only name them
    pub(super) fn classify_nodes(
        &mut self,
        src: &'a fx::System,
    ) -> (
        Vec<(&'a str, Span, &'a fx::Spawn)>,
        Vec<(&'a str, Span, &'a fx::Node)>,
    ) {
        let mut emitters = Vec::new();
        let mut ops = Vec::new();
        for (name, node) in src.nodes.iter() {
            if let Some((_, first)) = self.node_kinds.get(name.value.as_str()) {
                let first = *first;
                self.error(
                    Diagnostic::error(name.span, format!("node `{}` is defined twice", name.value))
                        .with_related(first, "first defined here"),
                );
                continue;
            }
            if name.value.is_empty() {
                self.err(name.span, "a node name must not be empty");
                continue;
            }
            self.node_kinds
                .insert(&name.value, (node.value.kind_name(), name.span));
            match &node.value {
                fx::Node::Spawn(s) => emitters.push((name.value.as_str(), name.span, s)),
                fx::Node::Value(input) => {
                    if self.attr_named(&name.value).is_some()
                        || RESERVED.contains(&name.value.as_str())
                    {
                        self.error(
                            Diagnostic::error(
                                name.span,
                                format!(
                                    "value `{}` has the name of an attribute or built-in",
                                    name.value
                                ),
                            )
                            .with_label("expressions could not tell them apart"),
                        );
                        continue;
                    }
                    self.value_index.insert(&name.value, self.value_defs.len());
                    self.value_defs.push((&name.value, name.span, input));
                    self.value_state.push(ValueState::Pending);
                    self.value_cost.push(0);
                }
                _ => ops.push((name.value.as_str(), name.span, &node.value)),
            }
        }
        (emitters, ops)
    }

    pub(super) fn resolve_update(
        &mut self,
        src: &'a fx::System,
        ops: &[(&'a str, Span, &'a fx::Node)],
    ) -> Vec<(&'a str, Span, &'a fx::Node)> {
        let op_index: HashMap<&str, usize> = ops
            .iter()
            .enumerate()
            .map(|(i, (n, _, _))| (*n, i))
            .collect();
        let mut out = Vec::new();
        let mut seen: HashMap<&str, Span> = HashMap::new();
        for name in &src.update {
            if let Some(first) = seen.get(name.value.as_str()) {
                self.error(
                    Diagnostic::error(
                        name.span,
                        format!("`{}` is listed twice in `update`", name.value),
                    )
                    .with_related(*first, "first listed here"),
                );
                continue;
            }
            seen.insert(&name.value, name.span);
            if let Some((n, span, node)) = op_index.get(name.value.as_str()).map(|&i| &ops[i]) {
                out.push((*n, *span, *node));
                continue;
            }
            match self.node_kinds.get(name.value.as_str()) {
                Some(("Spawn", _)) => self.error(
                    Diagnostic::error(name.span, format!("`{}` is a Spawn node", name.value))
                        .with_label("emitters run every step without being listed")
                        .with_help("remove it from `update`"),
                ),
                Some(("Neighbors", _)) => self.error(
                    Diagnostic::error(name.span, format!("`{}` is a Neighbors node", name.value))
                        .with_label("its sums are computed every step without being listed")
                        .with_help("remove it from `update`; read its sums as `NODE.NAME` in the update's nodes"),
                ),
                Some(("Value", _)) => self.error(
                    Diagnostic::error(name.span, format!("`{}` is a Value node", name.value))
                        .with_label("values are computed where they are read")
                        .with_help("remove it from `update`; use it by name in an expression"),
                ),
                _ => {
                    let names: Vec<&str> = ops.iter().map(|(n, _, _)| *n).collect();
                    self.error(
                        Diagnostic::error(name.span, format!("unknown node `{}`", name.value))
                            .with_label("not a node of this effect")
                            .with_help(name_help(
                                "operation nodes",
                                &name.value,
                                names.iter().copied(),
                            )),
                    );
                }
            }
        }
        out
    }

    pub(super) fn param(&mut self, p: &fx::Name) -> Option<Handle<Param>> {
        self.param_named(&p.value, p.span)
    }

    pub(super) fn param_named(&mut self, name: &str, span: Span) -> Option<Handle<Param>> {
        if let Some(h) = self.param_index.get(name).copied() {
            return Some(h);
        }
        let names: Vec<String> = self.params.iter().map(|(_, p)| p.name.clone()).collect();
        self.error(
            Diagnostic::error(span, format!("unknown parameter `{name}`"))
                .with_label("not a parameter of this effect")
                .with_help(name_help(
                    "parameters",
                    name,
                    names.iter().map(String::as_str),
                )),
        );
        None
    }

    /// The attribute declared (or built in) with this name.
    pub(super) fn attr_named(&self, name: &str) -> Option<Handle<Attribute>> {
        self.attr_index.get(name).copied()
    }

    pub(super) fn attr_ref(&mut self, name: &str, span: Span) -> Option<Handle<Expr>> {
        if let Some(h) = self.attr_named(name) {
            let ty = self.attrs[h].ty;
            return Some(self.add(ExprKind::Attr(h), ty, span));
        }
        self.unknown_attribute(name, span);
        None
    }

    /// "unknown attribute", with a close name or how to declare one.
    pub(super) fn unknown_attribute(&mut self, name: &str, span: Span) {
        let names: Vec<String> = self.attrs.iter().map(|(_, a)| a.name.clone()).collect();
        let mut d = Diagnostic::error(span, format!("unknown attribute `{name}`"))
            .with_label("not an attribute of this effect")
            .with_help(name_help(
                "attributes",
                name,
                names.iter().map(String::as_str),
            ));
        if diag::suggest(name, names.iter().map(String::as_str)).is_empty() {
            d = d.with_help(format!(
                "declare it, e.g. `attributes: {{ \"{name}\": F32 }}`"
            ));
        }
        self.error(d);
    }
}
