//! Compaction of the live rays (`--compact on`): after each bounce's reflect, the pixels
//! whose ray lives on are appended to the next bounce's work list, which the later stages
//! and the unwind run over instead of every pixel of the tile.
//!
//! A list is one u32 count followed by the tile pixels it holds. The order of its entries
//! is whatever the appends gave (the GPUs append a block's pixels in order, blocks as they
//! come; CUDA's first list takes the pixels in packet order, `packet::packet_pixel`): each
//! entry owns its pixel and every per-pixel buffer stays indexed by pixel, so the image
//! does not depend on it.

use crate::types::Ray;

/// Whether `ray` takes part in the next bounce: reflect kills a ray that missed or met a
/// matte sphere, and a dead ray would only write an all-zero texel.
#[inline(always)]
pub fn lives(ray: &Ray) -> bool {
    ray.alive != 0
}

/// Words before a list's first entry: the count.
pub const LIST_HEADER: usize = 1;
