//! The bytes a frame holds per tile pixel (or tree queue entry): the one memory plan every
//! backend sizes its tiles by (host only). The driver gives the layers (the stack, the work
//! lists and a tree's nodes and queue, in layers' worth: host/src/layered/); a backend adds
//! only what it holds of its own (an 8-bit image, read-back staging) with
//! [`PixelBytes::with_extra`].

use core::mem::size_of;

use crate::types::{Hit, Ray, Texel};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelBytes {
    pub ray: u64,
    pub hit: u64,
    /// The shadow mask: at least a word (wgpu refuses empty bindings; the others keep the
    /// one plan).
    pub mask: u64,
    pub texel: u64,
    /// The backend's own bytes a pixel.
    pub extra: u64,
}

impl PixelBytes {
    pub fn new(mask_words: u32) -> Self {
        PixelBytes {
            ray: size_of::<Ray>() as u64,
            hit: size_of::<Hit>() as u64,
            mask: 4 * mask_words.max(1) as u64,
            texel: size_of::<Texel>() as u64,
            extra: 0,
        }
    }

    /// `bytes` more a pixel: a backend's own buffers.
    pub fn with_extra(self, bytes: u64) -> Self {
        PixelBytes {
            extra: self.extra + bytes,
            ..self
        }
    }

    /// Every byte a pixel with `layers` layers: the ray, hit and mask, the layers, the
    /// image being unwound and the backend's own.
    pub fn total(&self, layers: u32) -> u64 {
        self.ray + self.hit + self.mask + self.texel * (layers as u64 + 1) + self.extra
    }
}

/// The 8-bit image's bytes a pixel on a GPU: 3 rounded up to whole words fit in 4.
pub const RGB8_BYTES: u64 = 4;
