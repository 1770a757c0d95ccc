//! Which depth maps a mesh collider has, and which combinations are allowed.

use glam::Vec3;

/// The layers of an orthographic map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layers {
    /// The nearest surface seen along the direction.
    Front,
    /// The farthest surface.
    Back,
    /// Both: bounds a solid from both sides.
    FrontBack,
}

/// How a texel is stored (the paper's formats).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Format {
    /// RGBA32F: normal xyz, depth.
    Float,
    /// RGBA8: 8+8-bit octahedral normal (the paper's normal index), 16-bit depth.
    Fixed8,
    /// RGBA16: front depth, front normal, back depth, back normal (16 bits
    /// each; the normals as 8+8 octahedral codes): front and back in one texel.
    Fixed16,
}

/// One depth map of a collider.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MapSpec {
    /// An orthographic map looking along `direction` (object coordinates).
    Ortho {
        /// Where the map looks (need not be unit length; not zero).
        direction: Vec3,
        /// r: texels per side.
        resolution: u32,
        /// Which surfaces it keeps.
        layers: Layers,
        /// How its texels are stored.
        format: Format,
    },
    /// A depth cube: six perspective faces from the mesh's centre.
    Cube {
        /// r: texels per side of each face.
        resolution: u32,
        /// How its texels are stored (not `Fixed16`).
        format: Format,
    },
}

/// The smallest resolution allowed: below it a map cannot tell anything.
pub const MIN_RESOLUTION: u32 = 8;
/// The resolution of the [`auto`] maps.
pub const AUTO_RESOLUTION: u32 = 128;

/// What is wrong with a [`MapSpec`], said so an author can fix it.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// An orthographic `direction` that is zero (or nearly) or not finite.
    #[error("`direction` must be a non-zero finite vector, got {0:?}")]
    BadDirection([f32; 3]),
    /// A resolution below [`MIN_RESOLUTION`] or above the device's largest
    /// 2D texture.
    #[error(
        "`resolution` {resolution} is out of range: use {MIN_RESOLUTION} to {max} (the device's \
         largest 2D texture)"
    )]
    Resolution {
        /// The resolution asked for.
        resolution: u32,
        /// The device's largest 2D texture dimension.
        max: u32,
    },
    /// `Fixed16` on an orthographic map with one layer.
    #[error(
        "`format: Fixed16` stores front and back in one texel: use it with `layers: FrontBack`, \
         or use `Fixed8` or `Float` for a single layer"
    )]
    Fixed16NeedsFrontBack,
    /// `Fixed16` on a cube.
    #[error("a `Cube` map keeps one layer: use `format: Fixed8` or `Float`, not `Fixed16`")]
    Fixed16Cube,
}

impl MapSpec {
    /// r: texels per side of each texture.
    pub fn resolution(&self) -> u32 {
        match *self {
            MapSpec::Ortho { resolution, .. } | MapSpec::Cube { resolution, .. } => resolution,
        }
    }

    /// How its texels are stored.
    pub fn format(&self) -> Format {
        match *self {
            MapSpec::Ortho { format, .. } | MapSpec::Cube { format, .. } => format,
        }
    }

    /// Whether this combination is allowed on a device whose largest 2D
    /// texture is `max_dimension` texels wide.
    pub fn check(&self, max_dimension: u32) -> Result<(), SpecError> {
        let r = self.resolution();
        if !(MIN_RESOLUTION..=max_dimension).contains(&r) {
            return Err(SpecError::Resolution {
                resolution: r,
                max: max_dimension,
            });
        }
        match *self {
            MapSpec::Ortho {
                direction,
                layers,
                format,
                ..
            } => {
                if !direction.is_finite() || direction.length_squared() < 1e-12 {
                    return Err(SpecError::BadDirection(direction.to_array()));
                }
                if format == Format::Fixed16 && layers != Layers::FrontBack {
                    return Err(SpecError::Fixed16NeedsFrontBack);
                }
            }
            MapSpec::Cube { format, .. } => {
                if format == Format::Fixed16 {
                    return Err(SpecError::Fixed16Cube);
                }
            }
        }
        Ok(())
    }

    /// Bytes per texel of one texture of this map.
    pub fn texel_bytes(&self) -> u64 {
        match self.format() {
            Format::Float => 16,
            Format::Fixed8 => 4,
            Format::Fixed16 => 8,
        }
    }

    /// The number of r x r textures (layers) the map needs.
    pub fn textures(&self) -> u32 {
        match *self {
            MapSpec::Ortho {
                layers: Layers::FrontBack,
                format: Format::Float | Format::Fixed8,
                ..
            } => 2,
            MapSpec::Ortho { .. } => 1,
            MapSpec::Cube { .. } => 6,
        }
    }

    /// GPU memory of the map in bytes (the module's table).
    pub fn bytes(&self) -> u64 {
        let r = self.resolution() as u64;
        self.texel_bytes() * r * r * self.textures() as u64
    }
}

/// The maps `Auto` stands for: three `FrontBack` `Fixed16` orthographic maps
/// along x, y and z at [`AUTO_RESOLUTION`].
///
/// Why: with the combination rule a point is inside only if it lies between
/// the front and back surface of every map, so the set is exact for convex
/// meshes and for every point seen from at least one of the six axis
/// directions; only pockets hidden from all six (the inside of a closed
/// cup) count as solid. Front and back together bound the mesh from both
/// sides along each axis, which a cube from the centre does not do for
/// meshes that are not star-shaped (the statue's neck, a torus). `Fixed16`
/// keeps both layers in one 8-byte texel: 384 KiB for the three maps.
pub fn auto() -> Vec<MapSpec> {
    [Vec3::X, Vec3::Y, Vec3::Z]
        .into_iter()
        .map(|direction| MapSpec::Ortho {
            direction,
            resolution: AUTO_RESOLUTION,
            layers: Layers::FrontBack,
            format: Format::Fixed16,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ortho(layers: Layers, format: Format, resolution: u32) -> MapSpec {
        MapSpec::Ortho {
            direction: Vec3::Y,
            resolution,
            layers,
            format,
        }
    }

    #[test]
    fn allowed_combinations_and_their_cost() {
        let r = 256;
        let cases = [
            (ortho(Layers::Front, Format::Float, r), Ok(16 * 65536)),
            (ortho(Layers::Back, Format::Fixed8, r), Ok(4 * 65536)),
            (ortho(Layers::FrontBack, Format::Float, r), Ok(32 * 65536)),
            (ortho(Layers::FrontBack, Format::Fixed8, r), Ok(8 * 65536)),
            (ortho(Layers::FrontBack, Format::Fixed16, r), Ok(8 * 65536)),
            (
                ortho(Layers::Front, Format::Fixed16, r),
                Err(SpecError::Fixed16NeedsFrontBack),
            ),
            (
                MapSpec::Cube {
                    resolution: r,
                    format: Format::Fixed8,
                },
                Ok(24 * 65536),
            ),
            (
                MapSpec::Cube {
                    resolution: r,
                    format: Format::Float,
                },
                Ok(96 * 65536),
            ),
            (
                MapSpec::Cube {
                    resolution: r,
                    format: Format::Fixed16,
                },
                Err(SpecError::Fixed16Cube),
            ),
        ];
        for (spec, want) in cases {
            assert_eq!(spec.check(8192).map(|_| spec.bytes()), want, "{spec:?}");
        }
    }

    #[test]
    fn bad_resolution_and_direction() {
        let e = ortho(Layers::Front, Format::Float, 4)
            .check(8192)
            .unwrap_err();
        assert!(e.to_string().contains("use 8 to 8192"), "{e}");
        assert!(
            ortho(Layers::Front, Format::Float, 16384)
                .check(8192)
                .is_err()
        );
        let spec = MapSpec::Ortho {
            direction: Vec3::ZERO,
            resolution: 64,
            layers: Layers::Front,
            format: Format::Float,
        };
        assert_eq!(spec.check(8192), Err(SpecError::BadDirection([0.0; 3])));
    }

    #[test]
    fn auto_is_three_front_back_maps() {
        let maps = auto();
        assert_eq!(maps.len(), 3);
        assert!(maps.iter().all(|m| m.check(8192).is_ok()));
        assert_eq!(maps.iter().map(MapSpec::bytes).sum::<u64>(), 384 * 1024);
    }
}
