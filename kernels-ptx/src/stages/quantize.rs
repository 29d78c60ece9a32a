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

/// Words of `pixels` pixels packed as [`rgb8_word`] gives them.
#[inline(always)]
pub fn rgb8_words(pixels: u32) -> u32 {
    (3 * pixels as u64).div_ceil(4) as u32
}

/// Word `w` of `image` as 8-bit r, g, b, three bytes a pixel with no padding, in
/// little-endian words: the bytes in memory read r, g, b, r, g, b, ..., the layout of the
/// host's 8-bit image, which the read-back is then copied into as it is. Bytes past the
/// last pixel are 0.
#[inline(always)]
pub fn rgb8_word(image: &[Texel], w: u32) -> u32 {
    let mut word = 0;
    for k in 0..4 {
        let byte = 4 * w + k;
        let pixel = (byte / 3) as usize;
        if pixel < image.len() {
            let t = image[pixel];
            // A select, not t[byte % 3]: a dynamic index would put the texel in local memory.
            let c = match byte % 3 {
                0 => t[0],
                1 => t[1],
                _ => t[2],
            };
            word |= (to_u8(c) as u32) << (8 * k);
        }
    }
    word
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// The words hold the pixels' r, g, b bytes in order, then zeros to the word's end.
    #[test]
    fn rgb8_words_pack_the_pixels_bytes_in_order() {
        for n in 0..13u32 {
            let image: Vec<Texel> = (0..n)
                .map(|i| {
                    let x = i as f32 / 13.0;
                    [x, 1.0 - x, 0.5 * x + 0.2, 0.0]
                })
                .collect();
            let want: Vec<u8> = image
                .iter()
                .flat_map(|t| [to_u8(t[0]), to_u8(t[1]), to_u8(t[2])])
                .collect();
            let got: Vec<u8> = (0..rgb8_words(n))
                .flat_map(|w| rgb8_word(&image, w).to_le_bytes())
                .collect();
            assert!(
                got.len() >= want.len() && got.len() - want.len() < 4,
                "{n} pixels"
            );
            assert_eq!(got[..want.len()], want[..], "{n} pixels");
            assert!(got[want.len()..].iter().all(|&b| b == 0), "{n} pixels");
        }
    }
}
