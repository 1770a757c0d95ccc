//! Octahedral (L1) unit-vector encoding (Cigolle et al. 2014, JCGT,
//! "A Survey of Efficient Representations for Independent Unit Vectors").
//!
//! A unit vector n is projected onto the octahedron |x|+|y|+|z| = 1, the
//! lower half (z < 0) is folded over the diagonals, and the resulting point
//! (s, t) in [-1,1]^2 is quantised as two signed-normalised integers of
//! `bits` bits each (`snorm`: `q = round(v * (2^(bits-1) - 1))`, stored
//! offset by `2^(bits-1) - 1` so codes are unsigned). [`OctBits`] names the
//! three sizes the paper's formats use: 8+8, 10+10 and 12+12 bits.
//!
//! The WGSL version is `shaders/octahedral.wgsl` ([`WGSL`]); it computes the
//! same operations in the same order, and `tests/depthmap_octahedral.rs`
//! runs it on the GPU and compares the codes with this file bit for bit.
//! Rounding is written out as `floor(|x| + 0.5)` with the sign put back in
//! both languages (Rust's `round` and WGSL's `round` differ on ties).

use glam::{Vec2, Vec3};

/// The WGSL twin of this module: `oct_encode`, `oct_encode_precise`,
/// `oct_decode`, each taking the bits per component.
pub const WGSL: &str = include_str!("../../shaders/octahedral.wgsl");

/// Bits per component of an octahedral code (the total is twice this).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OctBits {
    /// 8 + 8 = 16 bits: the paper's normal index, one texel of RG8.
    B16,
    /// 10 + 10 = 20 bits.
    B20,
    /// 12 + 12 = 24 bits.
    B24,
}

impl OctBits {
    /// Every size, smallest first.
    pub const ALL: [OctBits; 3] = [OctBits::B16, OctBits::B20, OctBits::B24];

    /// Bits per component.
    pub fn per_component(self) -> u32 {
        match self {
            OctBits::B16 => 8,
            OctBits::B20 => 10,
            OctBits::B24 => 12,
        }
    }

    /// Bits of the whole code (both components).
    pub fn total(self) -> u32 {
        2 * self.per_component()
    }

    /// The largest snorm magnitude, `2^(bits-1) - 1`.
    fn max_q(self) -> f32 {
        ((1u32 << (self.per_component() - 1)) - 1) as f32
    }
}

/// Sign with sign(0) = +1, as the fold needs (`sign` in WGSL gives 0 at 0).
fn sign_not_zero(v: f32) -> f32 {
    if v >= 0.0 { 1.0 } else { -1.0 }
}

fn round_half_away(v: f32) -> f32 {
    sign_not_zero(v) * (v.abs() + 0.5).floor()
}

/// Projects a unit vector to the octahedral square [-1,1]^2 (no quantising).
pub fn to_square(n: Vec3) -> Vec2 {
    let l1 = n.x.abs() + n.y.abs() + n.z.abs();
    let p = Vec2::new(n.x / l1, n.y / l1);
    if n.z < 0.0 {
        Vec2::new(
            (1.0 - p.y.abs()) * sign_not_zero(p.x),
            (1.0 - p.x.abs()) * sign_not_zero(p.y),
        )
    } else {
        p
    }
}

/// The unit vector of a point of the octahedral square.
pub fn from_square(e: Vec2) -> Vec3 {
    let z = 1.0 - e.x.abs() - e.y.abs();
    let (x, y) = if z < 0.0 {
        (
            (1.0 - e.y.abs()) * sign_not_zero(e.x),
            (1.0 - e.x.abs()) * sign_not_zero(e.y),
        )
    } else {
        (e.x, e.y)
    };
    Vec3::new(x, y, z).normalize()
}

fn pack(qx: f32, qy: f32, bits: OctBits) -> u32 {
    let m = bits.max_q();
    let b = bits.per_component();
    let ux = (qx + m) as u32;
    let uy = (qy + m) as u32;
    ux | (uy << b)
}

fn unpack(code: u32, bits: OctBits) -> Vec2 {
    let m = bits.max_q();
    let b = bits.per_component();
    let mask = (1u32 << b) - 1;
    let qx = (code & mask) as f32 - m;
    let qy = ((code >> b) & mask) as f32 - m;
    Vec2::new((qx / m).clamp(-1.0, 1.0), (qy / m).clamp(-1.0, 1.0))
}

/// Encodes a unit vector, rounding each component to the nearest level.
/// The code holds x in the low `bits` bits and y above it.
pub fn encode(n: Vec3, bits: OctBits) -> u32 {
    let e = to_square(n);
    let m = bits.max_q();
    pack(
        round_half_away(e.x.clamp(-1.0, 1.0) * m),
        round_half_away(e.y.clamp(-1.0, 1.0) * m),
        bits,
    )
}

/// Encodes a unit vector trying the four quantised points around it (floor
/// and ceiling of each component) and keeping the one whose decoded vector
/// is closest (smallest squared distance, which f32 resolves at 24 bits
/// where a dot product near 1 does not; ties keep the earliest: floor
/// before ceiling, x varying fastest).
pub fn encode_precise(n: Vec3, bits: OctBits) -> u32 {
    let e = to_square(n);
    let m = bits.max_q();
    let fx = (e.x.clamp(-1.0, 1.0) * m).floor();
    let fy = (e.y.clamp(-1.0, 1.0) * m).floor();
    let mut best = pack(fx, fy, bits);
    let mut best_d2 = f32::INFINITY;
    for k in 0..4u32 {
        let qx = (fx + (k & 1) as f32).min(m);
        let qy = (fy + (k >> 1) as f32).min(m);
        let code = pack(qx, qy, bits);
        let r = decode(code, bits) - n;
        let d2 = r.x * r.x + r.y * r.y + r.z * r.z;
        if d2 < best_d2 {
            best_d2 = d2;
            best = code;
        }
    }
    best
}

/// Decodes a code made by [`encode`] or [`encode_precise`] to a unit vector.
pub fn decode(code: u32, bits: OctBits) -> Vec3 {
    from_square(unpack(code, bits))
}

/// The angle between two unit vectors in degrees, accurate near zero.
pub fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let a = a.as_dvec3().normalize();
    let b = b.as_dvec3().normalize();
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_round_trip_exactly() {
        for bits in OctBits::ALL {
            for n in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
                assert!(
                    angle_deg(decode(encode(n, bits), bits), n) < 1e-3,
                    "{n} {bits:?}"
                );
                assert!(angle_deg(decode(encode_precise(n, bits), bits), n) < 1e-3);
            }
        }
    }

    #[test]
    fn codes_fit_their_bits() {
        let n = Vec3::new(-0.3, 0.5, -0.8).normalize();
        for bits in OctBits::ALL {
            assert!(encode(n, bits) < 1 << bits.total());
            assert!(encode_precise(n, bits) < 1 << bits.total());
        }
    }
}
