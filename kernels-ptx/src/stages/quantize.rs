//! The 8-bit image (SPEC "Output"): round(clamp(c, 0, 1) * 255) per channel, no gamma.
//! Written once so that the image a GPU quantises is the one the host would have written
//! from its floats, byte for byte.

use crate::types::Texel;

/// round(clamp(c, 0, 1) * 255), halves away from zero (as `f32::round`); NaN gives 0.
#[inline(always)]
pub fn to_u8(c: f32) -> u8 {
    // Comparisons rather than clamp, so a NaN falls to 0 as `NaN as u8` does.
    let x = if c > 0.0 {
        if c < 1.0 {
            c * 255.0
        } else {
            255.0
        }
    } else {
        0.0
    };
    let whole = x as u32;
    // Exact: x and its integer part lie within one binade of each other below 256.
    let up = (x - whole as f32 >= 0.5) as u32;
    (whole + up) as u8
}

/// A texel as 8-bit r, g, b and an opaque alpha, packed little-endian into one word (one
/// 4-byte store per pixel, and the bytes in memory read r, g, b, a).
#[inline(always)]
pub fn rgba8(t: Texel) -> u32 {
    to_u8(t[0]) as u32 | (to_u8(t[1]) as u32) << 8 | (to_u8(t[2]) as u32) << 16 | 0xff << 24
}
