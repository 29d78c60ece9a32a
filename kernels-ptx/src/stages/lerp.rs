//! Unwinding the layer stack (SPEC "Algorithm 3"): image = (1 - a) layer.rgb + a image,
//! applied from the last bounce's layer down to the primary one.

use crate::types::Texel;

#[inline(always)]
pub fn lerp(image: Texel, layer: Texel) -> Texel {
    let a = layer[3];
    let b = 1.0 - a;
    [
        b * layer[0] + a * image[0],
        b * layer[1] + a * image[1],
        b * layer[2] + a * image[2],
        1.0,
    ]
}
