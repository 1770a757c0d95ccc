//! Analyses of the whole lowered effect: CPU-computable lifetimes, GPU
//! deaths, the stateless closed form, and hidden attributes. Must not
//! report diagnostics: they run after every check passed.

use super::*;

/// Death bookkeeping and the stateless test.
pub(super) fn analyze(effect: &mut System) {
    let age = effect.builtin_attr(AttrRole::Age);
    let lifetime = effect.builtin_attr(AttrRole::Lifetime);
    let writes_life = effect
        .ops
        .iter()
        .any(|o| matches!(o.kind, OpKind::Set { attr, .. } if attr == age || attr == lifetime));
    let kill_age = effect.has_kill_age();
    let cpu_evaluable = |e: &System, h: Handle<Expr>| e.reads(&[h]).cpu_evaluable();
    effect.cpu_lifetimes = kill_age
        && !writes_life
        && effect.allocator == Allocator::CpuHeap
        && effect.emitters.iter().all(|em| {
            em.init
                .iter()
                .find(|(a, _)| *a == lifetime)
                .is_some_and(|(_, h)| cpu_evaluable(effect, *h))
        });
    effect.gpu_deaths = effect.ops.iter().any(|o| match &o.kind {
        OpKind::Kill(KillRule::Age) => !effect.cpu_lifetimes,
        OpKind::Kill(_) => true,
        OpKind::Collide(c) => c.contact == Contact::Kill,
        _ => false,
    });
    effect.statefulness = stateless(effect);
}

pub(super) fn stateless(effect: &System) -> Statefulness {
    let stateful = |reason: String| Statefulness::Stateful { reason };
    if let Some(s) = effect.sub_emitters.first() {
        return stateful(format!(
            "node `{}` (SubEmitter) needs each particle's events found step by step",
            s.name
        ));
    }
    if let Some(b) = effect.event_births.first() {
        return stateful(format!(
            "node `{}` (SubEmitter) gives it births from events, made on the GPU",
            b.name
        ));
    }
    if effect.allocator != Allocator::CpuHeap {
        return stateful("the GPU free list frees slots on the GPU, which takes a pass".into());
    }
    if effect.render.as_ref().is_some_and(|r| r.trail.is_some()) {
        return stateful("its trails keep past positions, which the update pass writes".into());
    }
    if effect.has_kill_age() && !effect.cpu_lifetimes {
        return stateful("lifetimes are only known on the GPU".into());
    }
    let konst = |h: Handle<Expr>| match effect.exprs[h].kind {
        ExprKind::Const(c) => Some(c),
        _ => None,
    };
    let mut form = ClosedForm {
        accel: [0.0; 3],
        damping: 0.0,
        wind_term: [0.0; 3],
    };
    for op in &effect.ops {
        let why = |what: &str| format!("node `{}` ({}) {what}", op.name, op.kind_name);
        match &op.kind {
            OpKind::Accelerate(a) => match konst(*a) {
                Some(c) => (0..3).for_each(|i| form.accel[i] += c[i]),
                None => return stateful(why("is not a constant acceleration")),
            },
            OpKind::Drag(k) => match konst(*k) {
                Some(c) => form.damping += c[0],
                None => return stateful(why("is not a constant drag")),
            },
            OpKind::Wind { velocity, coupling } => match (konst(*velocity), konst(*coupling)) {
                (Some(w), Some(c)) => {
                    form.damping += c[0];
                    (0..3).for_each(|i| form.wind_term[i] += c[0] * w[i]);
                }
                _ => return stateful(why("is not a constant wind")),
            },
            OpKind::Kill(KillRule::Age) => {}
            OpKind::Collide(_) => return stateful(why("reacts to where the particle is")),
            OpKind::Kill(_) => return stateful(why("decides deaths from the particle's state")),
            OpKind::Set { .. } => return stateful(why("writes an attribute every step")),
            _ => return stateful(why("depends on the particle's state")),
        }
    }
    if !closed_form_is_finite(&form) {
        return stateful(
            "its closed form would overflow f32 (extreme acceleration or drag)".into(),
        );
    }
    Statefulness::Stateless(form)
}

/// Whether the closed form's constants, as the shader computes them from
/// literals, stay finite: naga folds constant expressions and rejects an
/// infinite result, so such an effect is simulated step by step instead.
pub(super) fn closed_form_is_finite(form: &ClosedForm) -> bool {
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    if !finite(&form.accel) || !finite(&form.wind_term) || !form.damping.is_finite() {
        return false;
    }
    form.damping == 0.0
        || (0..3).all(|i| ((form.accel[i] + form.wind_term[i]) / form.damping).is_finite())
}

/// Adds storage the back end needs but the author never sees.
pub(super) fn add_hidden_attributes(effect: &mut System) {
    // A per-particle stream id, when a step draws random numbers (render
    // expressions cannot: lowering refuses random numbers there).
    let roots = effect.step_roots();
    if !effect.is_stateless() && effect.reads(&roots).random {
        effect.attributes.append(Attribute {
            name: "random_id".into(),
            ty: Ty::F32,
            role: AttrRole::RandomId,
            span: Span::default(),
        });
    }
    let sticks = effect
        .ops
        .iter()
        .any(|o| matches!(&o.kind, OpKind::Collide(c) if c.contact == Contact::Stick));
    if sticks {
        effect.attributes.append(Attribute {
            name: "stuck".into(),
            ty: Ty::F32,
            role: AttrRole::Stuck,
            span: Span::default(),
        });
    }
    if effect
        .sub_emitters
        .iter()
        .any(|s| matches!(s.on, Trigger::Contact { .. }))
    {
        effect.attributes.append(Attribute {
            name: "contacts".into(),
            ty: Ty::F32,
            role: AttrRole::Contacts,
            span: Span::default(),
        });
    }
}
