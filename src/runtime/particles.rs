//! Particles read back from the GPU, and their CSV form.

use std::fmt::Write as _;

use crate::codegen::desc::{ParticleLayout, VelocityStorage};
use crate::ir::{AttrRole, Ty};

/// The live particles at one moment, ordered by slot.
#[derive(Clone, Debug, PartialEq)]
pub struct Particles {
    /// Column names: `px,py,pz,vx,vy,vz,age,lifetime`, then the author's
    /// attributes (vectors as `name.x`, `name.y`, ..).
    pub columns: Vec<String>,
    /// Each live particle's slot, ascending; row `i` is `slots[i]`'s.
    pub slots: Vec<u32>,
    /// Row-major values, `columns.len()` per particle.
    pub values: Vec<f32>,
}

impl Particles {
    /// How many live particles.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether no particle is live.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Particle `i`'s values, one per column. Panics when `i >= len()`,
    /// as do the accessors below.
    pub fn row(&self, i: usize) -> &[f32] {
        let n = self.columns.len();
        &self.values[i * n..(i + 1) * n]
    }

    /// The index of column `name` in a row.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// Particle `i`'s position.
    pub fn position(&self, i: usize) -> [f32; 3] {
        let r = self.row(i);
        [r[0], r[1], r[2]]
    }

    /// Particle `i`'s velocity (Verlet: implied by the previous position
    /// and the last step's `dt`).
    pub fn velocity(&self, i: usize) -> [f32; 3] {
        let r = self.row(i);
        [r[3], r[4], r[5]]
    }

    /// Particle `i`'s age in seconds.
    pub fn age(&self, i: usize) -> f32 {
        self.row(i)[6]
    }

    /// Particle `i`'s lifetime in seconds.
    pub fn lifetime(&self, i: usize) -> f32 {
        self.row(i)[7]
    }

    /// The CSV `--dump` writes: a header, then one row per live particle.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("slot");
        for c in &self.columns {
            out.push(',');
            out.push_str(c);
        }
        out.push('\n');
        for (i, slot) in self.slots.iter().enumerate() {
            let _ = write!(out, "{slot}");
            for v in self.row(i) {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        out
    }
}

/// Column order: built-ins, then author attributes in declaration order.
/// Returns (column names, float offsets into a particle).
pub(crate) fn columns(layout: &ParticleLayout, authored: &[String]) -> (Vec<String>, Vec<usize>) {
    let mut names = Vec::new();
    let mut offsets = Vec::new();
    let mut push = |name: String, off: usize| {
        names.push(name);
        offsets.push(off);
    };
    let builtin = |role| layout.field(role).expect("built-ins are always stored");
    for (role, prefix) in [(AttrRole::Position, 'p'), (AttrRole::Velocity, 'v')] {
        let f = builtin(role);
        for (k, c) in ['x', 'y', 'z'].iter().enumerate() {
            push(format!("{prefix}{c}"), layout.float_offset(f) + k);
        }
    }
    push("age".into(), layout.float_offset(builtin(AttrRole::Age)));
    push(
        "lifetime".into(),
        layout.float_offset(builtin(AttrRole::Lifetime)),
    );
    for name in authored {
        let f = layout
            .fields
            .iter()
            .find(|f| f.role == AttrRole::Author && &f.name == name)
            .expect("declared attributes are stored");
        let base = layout.float_offset(f);
        if f.ty == Ty::F32 {
            push(name.clone(), base);
        } else {
            for k in 0..f.ty.width() {
                push(format!("{name}.{}", ['x', 'y', 'z', 'w'][k]), base + k);
            }
        }
    }
    (names, offsets)
}

/// Decodes raw particle storage (`range` slots) into live particles.
pub(crate) fn decode(
    layout: &ParticleLayout,
    authored: &[String],
    raw: &[f32],
    range: usize,
    dt_prev: f32,
) -> Particles {
    let (columns, offsets) = columns(layout, authored);
    let stride = layout.lanes as usize * 4;
    let lifetime = layout.float_offset(layout.field(AttrRole::Lifetime).expect("stored"));
    let pos = layout.float_offset(layout.field(AttrRole::Position).expect("stored"));
    let vel = layout.float_offset(layout.field(AttrRole::Velocity).expect("stored"));
    let mut slots = Vec::new();
    let mut values = Vec::new();
    for slot in 0..range.min(raw.len() / stride) {
        let p = &raw[slot * stride..(slot + 1) * stride];
        // As on the GPU: alive only with a positive lifetime (NaN is dead).
        let alive = p[lifetime] > 0.0;
        if !alive {
            continue;
        }
        slots.push(slot as u32);
        for (c, off) in offsets.iter().enumerate() {
            let mut v = p[*off];
            if layout.velocity_storage == VelocityStorage::PreviousPosition && (3..6).contains(&c) {
                // Verlet keeps the previous position; velocity is implied.
                let k = c - 3;
                v = (p[pos + k] - p[vel + k]) / dt_prev;
            }
            values.push(v);
        }
    }
    Particles {
        columns,
        slots,
        values,
    }
}
