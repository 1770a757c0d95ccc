//! The two forms of an effect file, read into one [`Effect`].
//!
//! `Effect(..)`'s fields are sorted on the tree, before serde sees them:
//! the ones [`Shared`] declares, `systems`, and the ones [`System`]
//! declares (each list read from the derived type itself, so no field is
//! named twice). With `systems`, a system's field at the top level is an
//! error at that field; without, the system's fields are read as one
//! `System(..)` named after the effect. Either way the result holds
//! [`NamedSystem`]s and nothing else per system.

use super::de::{self, struct_fields};
use super::tree::{Body, Field, Kind, Value};
use super::{Effect, Entries, Form, Name, NamedSystem, Shared, Spanned, System};
use crate::diag::{Diagnostic, Span};

/// The field that lists the systems.
const SYSTEMS: &str = "systems";

/// The effect of a parsed tree.
pub(super) fn effect(tree: &Value) -> Result<Effect, Diagnostic> {
    let shared_fields = struct_fields::<Shared>();
    let system_fields = struct_fields::<System>();
    let all = || -> Vec<&str> {
        shared_fields
            .iter()
            .chain(system_fields)
            .copied()
            .chain([SYSTEMS])
            .collect()
    };
    let (fields, name_span) = match &tree.kind {
        Kind::Named {
            name,
            name_span,
            body: Body::Struct(fields),
        } if name == "Effect" => (fields, *name_span),
        // RON's struct without its name.
        Kind::Struct(fields) => (fields, tree.head()),
        Kind::Named {
            name,
            name_span,
            body: Body::Tuple(items),
        } if name == "Effect" && !items.is_empty() => {
            let list: Vec<String> = all().iter().map(|f| format!("`{f}: ..`")).collect();
            return Err(Diagnostic::error(
                *name_span,
                format!("`Effect` takes named fields: {}", list.join(", ")),
            ));
        }
        // Not `Effect(a: .., ..)`: serde says what is wrong with it.
        _ => return Err(read::<Shared>(tree).expect_err("not an effect struct")),
    };
    let mut shared = Vec::new();
    let mut own = Vec::new();
    let mut systems = None;
    for f in fields {
        if f.name == SYSTEMS {
            systems = Some(f);
        } else if shared_fields.contains(&f.name.as_str()) {
            shared.push(f.clone());
        } else if system_fields.contains(&f.name.as_str()) {
            own.push(f.clone());
        } else {
            let mut e = de::unknown_field(&f.name, &all());
            e.span = Some(f.name_span);
            return Err(e.into_diagnostic());
        }
    }
    let shared: Result<Shared, _> = read(&named("Effect", name_span, tree.span, shared));
    match systems {
        Some(list) => {
            let shared = shared?;
            if let Some(f) = own.first() {
                let field = &f.name;
                return Err(Diagnostic::error(
                    f.value.span,
                    format!("`{field}` belongs in each system when the effect has `systems`"),
                )
                .with_label("at the effect's top level")
                .with_help(format!("move `{field}` into the `System(..)` it is for")));
            }
            let list: Spanned<Entries<Name, Spanned<System>>> = read(&list.value)?;
            listed(shared, list)
        }
        None => {
            // A missing `capacity` is reported once the rest has parsed
            // (a placeholder stands in meanwhile), as the lowering of a
            // checked file would.
            let missing = !own.iter().any(|f| f.name == "capacity");
            if missing {
                own.push(Field {
                    name: "capacity".into(),
                    name_span,
                    value: Value {
                        kind: Kind::Int(1),
                        span: name_span,
                    },
                });
            }
            let system: Result<System, _> = read(&named("System", name_span, tree.span, own));
            // Either may be wrong: the first problem in the file is the one
            // reported, as if it were one struct.
            let (shared, system) = match (shared, system) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(a), Err(b)) => return Err(if b.span.start < a.span.start { b } else { a }),
                (Err(e), _) | (_, Err(e)) => return Err(e),
            };
            if missing {
                return Err(
                    Diagnostic::error(shared.name.span, "the effect has no `capacity`")
                        .with_label("most particles alive at once")
                        .with_help("add one: `capacity: 10000`"),
                );
            }
            Ok(Effect {
                systems: vec![NamedSystem {
                    name: shared.name.clone(),
                    system,
                }],
                shared,
                form: Form::OneSystem,
            })
        }
    }
}

/// The effect of a file with `systems`: each entry's name checked.
fn listed(
    shared: Shared,
    list: Spanned<Entries<Name, Spanned<System>>>,
) -> Result<Effect, Diagnostic> {
    if list.value.0.is_empty() {
        return Err(Diagnostic::error(list.span, "`systems` is empty")
            .with_label("no particle system")
            .with_help("add one: `systems: { \"sparks\": System(capacity: 1000, nodes: {..}) }`"));
    }
    let mut out: Vec<NamedSystem> = Vec::new();
    for (name, sys) in list.value.0 {
        if let Some(first) = out.iter().find(|s| s.name.value == name.value) {
            return Err(Diagnostic::error(
                name.span,
                format!("system `{}` is defined twice", name.value),
            )
            .with_related(first.name.span, "first defined here"));
        }
        for (node, _) in sys.value.nodes.iter() {
            let twin = out
                .iter()
                .find(|s| s.system.nodes.iter().any(|(n, _)| n.value == node.value));
            if let Some(other) = twin {
                return Err(Diagnostic::error(
                    node.span,
                    format!(
                        "node `{}` is also defined in system `{}`",
                        node.value, other.name.value
                    ),
                )
                .with_label("node names are unique in the whole effect")
                .with_help("an app moves emitters and colliders by name: rename one of them"));
            }
        }
        out.push(NamedSystem {
            name,
            system: sys.value,
        });
    }
    Ok(Effect {
        shared,
        systems: out,
        form: Form::Systems,
    })
}

/// `name(fields)` as a tree value spanning `span`, its name at `name_span`.
fn named(name: &str, name_span: Span, span: Span, fields: Vec<Field>) -> Value {
    Value {
        kind: Kind::Named {
            name: name.into(),
            name_span,
            body: Body::Struct(fields),
        },
        span,
    }
}

fn read<T: serde::de::DeserializeOwned>(v: &Value) -> Result<T, Diagnostic> {
    de::from_value(v).map_err(de::DeError::into_diagnostic)
}

#[cfg(test)]
mod tests {
    use super::super::parse;
    use super::*;
    use crate::diag::SourceFile;

    fn parsed(text: &str) -> Result<Effect, Diagnostic> {
        parse(&SourceFile::new("t.ron", text))
    }

    #[test]
    fn the_one_system_form_is_one_system_named_after_the_effect() {
        let e = parsed(
            r#"Effect(name: "drip", capacity: 8, seed: 3, params: {"k": F32(1.0)},
                       nodes: {"emit": Spawn(rate: 1.0, shape: Point((0, 0, 0)))})"#,
        )
        .expect("parses");
        assert_eq!(e.form, Form::OneSystem);
        assert_eq!(e.systems.len(), 1);
        assert_eq!(e.systems[0].name.value, "drip");
        assert_eq!(e.systems[0].system.capacity.value, 8);
        assert_eq!(e.systems[0].system.nodes.0.len(), 1);
        assert_eq!(e.shared.seed.as_ref().map(|s| s.value), Some(3));
        assert_eq!(e.shared.params.0.len(), 1);
    }

    #[test]
    fn both_forms_of_the_same_system_parse_alike() {
        let system = r#"capacity: 8, nodes: {"emit": Spawn(rate: 1.0, shape: Point((0, 0, 0)))},
                        update: [], sort: Full"#;
        let one = parsed(&format!(r#"Effect(name: "a", seed: 2, {system})"#)).expect("one");
        let many = parsed(&format!(
            r#"Effect(name: "a", seed: 2, systems: {{"a": System({system})}})"#
        ))
        .expect("many");
        assert_eq!(many.form, Form::Systems);
        let (a, b) = (&one.systems[0], &many.systems[0]);
        assert_eq!(a.name.value, b.name.value);
        assert_eq!(a.system.capacity.value, b.system.capacity.value);
        assert_eq!(
            format!("{:?}", a.system.sort.as_ref().map(|s| &s.value)),
            format!("{:?}", b.system.sort.as_ref().map(|s| &s.value))
        );
    }

    #[test]
    fn an_unknown_top_level_field_names_every_field_of_both_kinds() {
        let d = parsed(r#"Effect(name: "a", capacty: 8)"#).expect_err("unknown");
        assert_eq!(d.message, "unknown field `capacty`");
        let help = d.notes.join("\n");
        assert!(help.contains("did you mean `capacity`?"), "{help}");
        for f in ["seed", "bloom", "nodes", "render", "systems"] {
            assert!(help.contains(&format!("`{f}`")), "{f} in {help}");
        }
    }

    #[test]
    fn the_field_lists_come_from_the_types() {
        assert!(struct_fields::<Shared>().contains(&"time_step"));
        assert!(struct_fields::<System>().contains(&"update"));
        assert!(!struct_fields::<Shared>().contains(&"capacity"));
    }
}
