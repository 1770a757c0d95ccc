//! The nodes of the neighbour grid: `Neighbors` (the author's sums),
//! `Flock` and `Fluid` (sums and an operation snowdrift writes).

use serde::Deserialize;

use super::{Entries, Input, Name, Num, Spanned, V3};

/// `Flock(radius, bounds, separation, alignment, cohesion, max_speed)`:
/// the README gives the `Neighbors` sums and the `Set` it stands for.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Flock {
    /// How far a bird sees its flockmates, > 0.
    pub radius: Num,
    /// The grid's extent, as `Neighbors`' `bounds`.
    pub bounds: Spanned<(V3, V3)>,
    /// 1/s², ≥ 0: how hard a bird keeps off the others (each pushes as
    /// 1 / distance).
    pub separation: Num,
    /// 1/s, ≥ 0: how fast it turns to its flockmates' mean velocity.
    pub alignment: Num,
    /// 1/s², ≥ 0: how hard it steers to their centre.
    pub cohesion: Num,
    /// Units/s, > 0: the most speed a bird keeps.
    pub max_speed: Num,
}

/// `Neighbors(radius: r, bounds: ((..), (..)), sums: {"NAME": "<expr>"})`:
/// per particle, each sum of its expression over every other particle
/// closer than `radius`. Inside a sum, `other.NAME` reads the other
/// particle's attribute, `offset` is its position minus this one's,
/// `distance` their distance, and `poly6`, `spiky_grad` and `visc_lap`
/// are the SPH kernels.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Neighbors {
    /// The interaction radius, > 0: the grid's cell size.
    pub radius: Num,
    /// The grid's extent, `(min, max)` corners: cells inside it are
    /// stored densely, cells outside it hashed into the same table.
    pub bounds: Spanned<(V3, V3)>,
    /// The sums, by name: each an expression of f32 or a vector.
    pub sums: Entries<Name, Input>,
    /// Sums over the same neighbours in a second pass, after `sums`: they
    /// may read this particle's `sums` (`NODE.NAME`) and the other's
    /// (`other.NODE.NAME`), as an SPH force reads both densities.
    #[serde(default)]
    pub then: Entries<Name, Input>,
}

/// `Fluid(radius, bounds, rest_density, stiffness, viscosity)`: the README
/// gives the `Neighbors` sums (a density pass, then a pressure and
/// viscosity pass) and the `Force` it stands for. Its particles are meant
/// to be born `radius / 2` apart, where their density is `rest_density`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// The smoothing radius, > 0: the grid's cell size.
    pub radius: Num,
    /// The grid's extent, as `Neighbors`' `bounds`.
    pub bounds: Spanned<(V3, V3)>,
    /// The density at rest, > 0 (kg/m³: water is 1000).
    pub rest_density: Num,
    /// m²/s², > 0: pressure per unit of density over the rest density
    /// (the square of the fluid's speed of sound).
    pub stiffness: Num,
    /// m²/s, ≥ 0: the kinematic viscosity that evens out the velocities of
    /// neighbours.
    pub viscosity: Num,
}
