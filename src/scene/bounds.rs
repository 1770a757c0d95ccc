//! The box around an effect's scene, from the IR: its emitters' spawn
//! shapes and closed colliders, pulled down onto any ground plane.

use glam::Vec3;

use crate::ir::{self, OpKind, Shape, SpawnShape};

/// An axis-aligned box; `empty()` until a point is added.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The smallest corner (+inf on every axis while empty).
    pub min: Vec3,
    /// The largest corner (-inf on every axis while empty).
    pub max: Vec3,
}

impl Aabb {
    /// The box holding nothing; adding a point makes it that point.
    pub fn empty() -> Aabb {
        Aabb {
            min: Vec3::splat(f32::INFINITY),
            max: Vec3::splat(f32::NEG_INFINITY),
        }
    }

    /// Whether the box holds no point (`min > max` on some axis, or NaN).
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Adds a point; non-finite points are ignored.
    pub fn add(&mut self, p: Vec3) {
        if p.is_finite() {
            self.min = self.min.min(p);
            self.max = self.max.max(p);
        }
    }

    /// Adds the box of half-extents `half` (signs ignored) around `center`.
    pub fn add_box(&mut self, center: Vec3, half: Vec3) {
        self.add(center - half.abs());
        self.add(center + half.abs());
    }

    /// Grows this box to hold `other` too (an empty `other` changes
    /// nothing).
    pub fn union(&mut self, other: &Aabb) {
        if !other.is_empty() {
            self.add(other.min);
            self.add(other.max);
        }
    }

    /// The box's centre; the origin when empty.
    pub fn center(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            (self.min + self.max) * 0.5
        }
    }

    /// The box's extent on each axis; zero when empty.
    pub fn size(&self) -> Vec3 {
        if self.is_empty() {
            Vec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// The box holding all but the outermost `1 - keep` of `points` on each
    /// axis (a few strays do not shrink the picture to a dot).
    pub fn robust(points: &[Vec3], keep: f32) -> Aabb {
        let mut out = Aabb::empty();
        let finite: Vec<Vec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
        if finite.is_empty() {
            return out;
        }
        let cut = ((1.0 - keep.clamp(0.0, 1.0)) * 0.5 * finite.len() as f32) as usize;
        let axis = |f: fn(&Vec3) -> f32| {
            let mut v: Vec<f32> = finite.iter().map(f).collect();
            v.sort_by(f32::total_cmp);
            (
                v[cut.min(v.len() - 1)],
                v[v.len() - 1 - cut.min(v.len() - 1)],
            )
        };
        let (x0, x1) = axis(|p| p.x);
        let (y0, y1) = axis(|p| p.y);
        let (z0, z1) = axis(|p| p.z);
        out.add(Vec3::new(x0, y0, z0));
        out.add(Vec3::new(x1, y1, z1));
        out
    }
}

/// The emitters' spawn shapes and the closed colliders (planes are
/// unbounded: they only pull the box down onto themselves, see
/// [`drop_onto_planes`]). Emitter transforms are the identity (an app that
/// moves an emitter passes its own camera). Every system's together.
pub fn scene_bounds<'a>(systems: impl IntoIterator<Item = &'a ir::System>) -> Aabb {
    let mut b = Aabb::empty();
    for fx in systems {
        system_bounds(fx, &mut b);
    }
    b
}

fn system_bounds(fx: &ir::System, b: &mut Aabb) {
    for e in &fx.emitters {
        match &e.shape {
            SpawnShape::Point { at } => b.add(Vec3::from_array(*at)),
            SpawnShape::Sphere { center, radius, .. } => {
                b.add_box(Vec3::from_array(*center), Vec3::splat(*radius))
            }
            SpawnShape::Box { center, half } => {
                b.add_box(Vec3::from_array(*center), Vec3::from_array(*half))
            }
            SpawnShape::Disc { center, radius, .. } => {
                b.add_box(Vec3::from_array(*center), Vec3::splat(*radius))
            }
            SpawnShape::Cone { apex, radius, .. } => {
                b.add_box(Vec3::from_array(*apex), Vec3::splat(*radius))
            }
            SpawnShape::Mesh { lo, hi, .. } => {
                b.add(Vec3::from_array(*lo));
                b.add(Vec3::from_array(*hi));
            }
        }
    }
    for shape in collider_shapes(fx) {
        match shape {
            Shape::Sphere {
                center,
                radius,
                inside: false,
            } => b.add_box(Vec3::from_array(*center), Vec3::splat(*radius)),
            Shape::Box {
                center,
                half,
                inside: false,
            } => b.add_box(Vec3::from_array(*center), Vec3::from_array(*half)),
            _ => {}
        }
    }
}

/// Extends `b` so that it reaches each plane collider under it, of every
/// system: a fountain above its ground is framed with the ground in view.
pub fn drop_onto_planes<'a>(systems: impl IntoIterator<Item = &'a ir::System>, b: &mut Aabb) {
    if b.is_empty() {
        return;
    }
    let c = b.center();
    for shape in systems.into_iter().flat_map(collider_shapes) {
        if let Shape::Plane { normal, offset } = shape {
            let n = Vec3::from_array(*normal).normalize_or_zero();
            if n == Vec3::ZERO {
                continue;
            }
            let d = c.dot(n) - offset;
            b.add(c - n * d);
        }
    }
}

fn collider_shapes(fx: &ir::System) -> impl Iterator<Item = &Shape> {
    colliders(fx).map(|c| &c.shape)
}

/// A system's colliders, in the order of its operations.
pub fn colliders(fx: &ir::System) -> impl Iterator<Item = &ir::Collide> {
    fx.ops.iter().filter_map(|op| match &op.kind {
        OpKind::Collide(c) => Some(c),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_bounds_drop_strays() {
        let mut pts: Vec<Vec3> = (0..1000).map(|i| Vec3::splat(i as f32 / 1000.0)).collect();
        pts.push(Vec3::splat(1e6));
        pts.push(Vec3::splat(f32::NAN));
        let b = Aabb::robust(&pts, 0.99);
        assert!(b.max.x < 1.0 && b.min.x >= 0.0, "{b:?}");
        assert!(Aabb::robust(&[], 0.99).is_empty());
    }
}
