//! Sort keys: floats as `u32`s whose unsigned order is the floats' order.
//!
//! A negative float has all its bits flipped, a positive one only its sign
//! bit (the brief, section 3); that orders every float as
//! `f32::total_cmp` does (-NaN < -inf < ... < -0 < +0 < ... < +inf < +NaN).
//! Descending order (back to front: the largest distance first) inverts
//! the key. [`DEAD`] is reserved for slots that hold no particle, so they
//! sort after every live one: a live key is clamped below it (only a NaN
//! can reach it, and a NaN distance then sorts with the dead).

/// The key of a slot without a live particle (and of the padding up to the
/// next power of two): the largest `u32`, after any inversion.
pub const DEAD: u32 = u32::MAX;

/// Which way live keys are ordered. Dead slots are last in both.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Direction {
    /// Smallest first (e.g. `key: "age"`, youngest first).
    Ascending,
    /// Largest first: back to front for distances to the camera.
    #[default]
    Descending,
}

/// The order-preserving bit pattern of `f` (no inversion, no clamping).
pub fn order_key(f: f32) -> u32 {
    let b = f.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// The sort key of a live particle whose key expression is `f`.
pub fn sort_key(f: f32, direction: Direction) -> u32 {
    let k = order_key(f);
    let k = match direction {
        Direction::Ascending => k,
        Direction::Descending => !k,
    };
    k.min(DEAD - 1)
}
