//! Forward accumulation (`--accumulate forward`): each bounce's layer texel is composited
//! into the image as it is made, front to back, so no layer outlives its bounce and the
//! memory of a frame does not grow with the bounces.
//!
//! The unwind of the stack computes c0 (1 - a0) + a0 (c1 (1 - a1) + a1 (...)). Front to
//! back that is pixel += w (1 - a) c; w *= a with w = a0 a1 ... of the bounces before.
//! The image's alpha holds the coverage 1 - w rather than w (the "under" operator of
//! front-to-back compositing), so a forward image starts from all zeros, as the stack's
//! image does, and every backend clears both the same way.

use crate::types::Texel;

/// The image texel after compositing `layer` under it: rgb += (1 - cover) (1 - a) rgb,
/// cover += (1 - cover) (1 - a). Equal to the stack's unwind in exact arithmetic.
#[inline(always)]
pub fn accumulate(image: Texel, layer: Texel) -> Texel {
    let w = (1.0 - image[3]) * (1.0 - layer[3]);
    [
        image[0] + w * layer[0],
        image[1] + w * layer[1],
        image[2] + w * layer[2],
        image[3] + w,
    ]
}
