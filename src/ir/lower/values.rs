//! Value nodes: references by name, lowering on first use, cycles (with
//! their path), how deeply they nest (with the values they read), and
//! which values are used. Must not walk expressions
//! itself: what a value reads comes from `ir::walk`.

use super::inputs::no_random_in_render;
use super::*;
use crate::diag::name_help;

impl<'a> Lowerer<'a> {
    /// A reference to a `Value` node, lowering it first if need be.
    pub(super) fn value_ref(&mut self, name: &str, span: Span, ctx: Ctx) -> Option<Handle<Expr>> {
        let Some(&index) = self.value_index.get(name) else {
            let mut d = match self.node_kinds.get(name) {
                Some((kind, _)) => {
                    Diagnostic::error(span, format!("`{name}` is a {kind} node, not a Value node"))
                        .with_label("only Value nodes can be read")
                }
                None => Diagnostic::error(span, format!("unknown node `{name}`"))
                    .with_label("no Value node has this name"),
            };
            let names: Vec<&str> = self.value_defs.iter().map(|(n, _, _)| *n).collect();
            d = d.with_help(name_help("Value nodes", name, names.iter().copied()));
            self.error(d);
            return None;
        };
        let h = match self.value_state[index] {
            ValueState::Done(h) => h,
            ValueState::Failed => return None,
            ValueState::InProgress => {
                let start = self
                    .value_stack
                    .iter()
                    .position(|&i| i == index)
                    .unwrap_or(0);
                let mut path: Vec<&str> = self.value_stack[start..]
                    .iter()
                    .map(|&i| self.value_defs[i].0)
                    .collect();
                path.push(name);
                let (_, def_span, _) = self.value_defs[index];
                self.error(
                    Diagnostic::error(span, format!("value `{name}` depends on itself"))
                        .with_label(format!("cycle: {}", path.join(" -> ")))
                        .with_related(def_span, "defined here"),
                );
                // Mark the cycle's members failed so each is reported once.
                for &i in &self.value_stack[start..] {
                    self.value_state[i] = ValueState::Failed;
                }
                return None;
            }
            ValueState::Pending => self.lower_value(index)?,
        };
        // What reading it here costs the value being lowered, if any.
        let cost = self.value_cost[index];
        if let Some((base, deepest)) = self.value_frames.last_mut() {
            *deepest = (*deepest).max(self.nesting - *base + cost);
        }
        self.mark_used(h);
        let expr = self.values[h].expr;
        let ty = self.exprs[expr].ty;
        if self.summaries.direction(h) && ctx != Ctx::Birth {
            self.error(
                Diagnostic::error(
                    span,
                    format!("value `{name}` reads `direction`, which exists only at birth"),
                )
                .with_label("used outside a Spawn's `init`"),
            );
            return None;
        }
        if self.summaries.random(h) && ctx.per_frame() {
            self.error(no_random_in_render(ctx, span));
            return None;
        }
        Some(self.add(ExprKind::Value(h), ty, span))
    }

    /// Marks `h` used, and every value it reads (each once).
    fn mark_used(&mut self, h: Handle<ValueNode>) {
        let mut stack = vec![h];
        while let Some(v) = stack.pop() {
            if self.used_values.insert(v) {
                stack.extend_from_slice(self.summaries.direct(v));
            }
        }
    }

    /// Enters one level of input or expression nesting (or a gradient key).
    /// An input outside value nodes may nest `MAX_NESTING` levels; inside a
    /// chain of values being lowered, past what an accepted file can reach
    /// (a node's input, then a value's), the chain is reported here, once,
    /// and fails: the recursion stops.
    pub(super) fn enter(&mut self, span: Span) -> bool {
        self.nesting += 1;
        if let Some((base, deepest)) = self.value_frames.last_mut() {
            *deepest = (*deepest).max(self.nesting - *base);
        }
        if self.value_stack.is_empty() {
            // An input of a node (not of a value node) nests only itself.
            if self.nesting <= MAX_NESTING {
                return true;
            }
            self.nesting -= 1;
            if !self.deep_input_reported {
                self.deep_input_reported = true;
                self.error(
                    Diagnostic::error(
                        span,
                        format!("this input nests more than {MAX_NESTING} levels deep"),
                    )
                    .with_label("counting inputs, operators and gradient keys")
                    .with_help("compute it in fewer steps"),
                );
            }
            return false;
        }
        if self.nesting <= 2 * MAX_NESTING {
            return true;
        }
        self.nesting -= 1;
        let first = self.value_stack[0];
        if self.value_state[first] != ValueState::Failed {
            let (first_name, first_span, _) = self.value_defs[first];
            let last_name = self.value_defs[self.value_stack[self.value_stack.len() - 1]].0;
            self.error(
                Diagnostic::error(
                    span,
                    format!("value `{first_name}` nests more than {MAX_NESTING} levels deep"),
                )
                .with_label(format!(
                    "here, in `{last_name}`, {} Value nodes down",
                    self.value_stack.len()
                ))
                .with_related(first_span, "the chain starts here")
                .with_help(too_deep_help()),
            );
        }
        for &i in &self.value_stack {
            self.value_state[i] = ValueState::Failed;
        }
        false
    }

    pub(super) fn lower_value(&mut self, index: usize) -> Option<Handle<ValueNode>> {
        self.value_state[index] = ValueState::InProgress;
        self.value_stack.push(index);
        self.value_frames.push((self.nesting, 0));
        let (name, span, input) = self.value_defs[index];
        // A value is typed once; its context restrictions are checked where it is used.
        let result = self.input_any(input, Ctx::Birth);
        self.value_stack.pop();
        let (_, cost) = self.value_frames.pop().unwrap_or_default();
        self.value_cost[index] = cost;
        if self.value_state[index] == ValueState::Failed {
            return None;
        }
        let Some(expr) = result else {
            self.value_state[index] = ValueState::Failed;
            return None;
        };
        if cost > MAX_NESTING {
            // Lowered from the bottom of a chain up (nothing read it
            // first): the first value past the limit is the one reported.
            self.error(
                Diagnostic::error(
                    span,
                    format!("value `{name}` nests more than {MAX_NESTING} levels deep"),
                )
                .with_label(format!("{cost} levels, with the Value nodes it reads"))
                .with_help(too_deep_help()),
            );
            self.value_state[index] = ValueState::Failed;
            return None;
        }
        let h = self.values.append(ValueNode {
            name: name.to_string(),
            expr,
            span,
        });
        self.summaries.push(&self.exprs, h, expr);
        self.value_state[index] = ValueState::Done(h);
        Some(h)
    }
}

fn too_deep_help() -> String {
    format!(
        "a value may nest at most {MAX_NESTING} levels of inputs and expressions, \
         counting those of the Value nodes it reads (and theirs); compute it in fewer steps"
    )
}
