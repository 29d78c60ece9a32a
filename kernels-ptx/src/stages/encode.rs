//! The output encoding (`render --encode`, `--exposure`): each channel multiplied by
//! [`Params::exposure`] and, for [`ENCODE_SRGB`], put through the sRGB transfer function
//! (IEC 61966-2-1), in place, before the 8-bit quantisation. SPEC "Output" is linear with
//! exposure 1, the default, where this stage is not run at all ([`changes`]).

use crate::math::pow_nonneg;
use crate::types::{Params, Texel, ENCODE_LINEAR, ENCODE_SRGB};

/// 1 / 2.4 as an f32 literal, the same one encode.wgsl uses (a quotient could round
/// differently in the two languages).
pub const INV_GAMMA: f32 = 0.416_666_66;

/// Whether the encoding of `p` changes any texel: the stage is left out where not.
#[inline(always)]
pub fn changes(p: &Params) -> bool {
    p.encode != ENCODE_LINEAR || p.exposure != 1.0
}

/// The sRGB transfer function of a linear value: 12.92 c up to 0.0031308, then
/// 1.055 c^(1/2.4) - 0.055. A NaN stays NaN (quantised to 0, as a linear NaN is).
#[inline(always)]
pub fn srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * pow_nonneg(c, INV_GAMMA) - 0.055
    }
}

/// `t` as the 8-bit image encodes it: rgb times the exposure, then sRGB where asked;
/// the alpha as it is.
#[inline(always)]
pub fn encode(p: &Params, t: Texel) -> Texel {
    let srgb_on = p.encode == ENCODE_SRGB;
    let f = |c: f32| {
        let c = c * p.exposure;
        if srgb_on {
            srgb(c)
        } else {
            c
        }
    };
    [f(t[0]), f(t[1]), f(t[2]), t[3]]
}
