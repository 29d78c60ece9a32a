//! Device buffers of the shared Pod structs, and the memory plan: how many pixels of a
//! tile fit the device with the whole layer stack on it.

use std::marker::PhantomData;
use std::sync::Arc;

use bytemuck::Pod;
use cudarc::driver::{CudaSlice, CudaStream};
use strata_kernels::{Light, Params, Sphere};

use super::error::CudaError;
use crate::scene::gpu::GpuScene;

/// `len` elements of `T` in device memory. The storage is bytes because cudarc's
/// `DeviceRepr` cannot be implemented here for the kernels crate's structs (orphan rule);
/// the element type is kept in the type so launches pass the buffer the kernel expects.
pub struct DeviceBuffer<T> {
    pub(super) bytes: CudaSlice<u8>,
    len: usize,
    name: &'static str,
    _t: PhantomData<T>,
}

impl<T: Pod> DeviceBuffer<T> {
    /// Zeroed buffer of `len` elements (at least one: the driver refuses empty
    /// allocations, and a kernel never reads past `len` of the scene it was given).
    pub fn zeroed(
        stream: &Arc<CudaStream>,
        name: &'static str,
        len: usize,
    ) -> Result<Self, CudaError> {
        let len = len.max(1);
        let n = len * size_of::<T>();
        let bytes = stream
            .alloc_zeros::<u8>(n)
            .map_err(|source| CudaError::Alloc {
                buffer: name,
                bytes: n as u64,
                source,
            })?;
        Ok(DeviceBuffer {
            bytes,
            len,
            name,
            _t: PhantomData,
        })
    }

    /// A buffer holding `data` (a one-element zeroed buffer when `data` is empty).
    pub fn from_slice(
        stream: &Arc<CudaStream>,
        name: &'static str,
        data: &[T],
    ) -> Result<Self, CudaError> {
        let mut buf = Self::zeroed(stream, name, data.len())?;
        buf.upload(stream, data)?;
        Ok(buf)
    }

    pub fn len(&self) -> usize {
        self.len
    }

    /// Copies `data` to the start of the buffer.
    pub fn upload(&mut self, stream: &Arc<CudaStream>, data: &[T]) -> Result<(), CudaError> {
        let src: &[u8] = bytemuck::cast_slice(data);
        let bytes = src.len() as u64;
        let mut dst = self.bytes.slice_mut(..src.len());
        stream
            .memcpy_htod(src, &mut dst)
            .map_err(|source| CudaError::Copy {
                buffer: self.name,
                bytes,
                source,
            })
    }

    /// Zeroes the first `n` elements on the device (a work list's count).
    pub fn clear_first(&mut self, stream: &Arc<CudaStream>, n: usize) -> Result<(), CudaError> {
        let bytes = (n * size_of::<T>()).min(self.bytes.len());
        let mut head = self.bytes.slice_mut(..bytes);
        stream
            .memset_zeros(&mut head)
            .map_err(|source| CudaError::Copy {
                buffer: self.name,
                bytes: bytes as u64,
                source,
            })
    }

    /// Zeroes the buffer on the device.
    pub fn clear(&mut self, stream: &Arc<CudaStream>) -> Result<(), CudaError> {
        let bytes = self.bytes.len() as u64;
        stream
            .memset_zeros(&mut self.bytes)
            .map_err(|source| CudaError::Copy {
                buffer: self.name,
                bytes,
                source,
            })
    }
}

/// What one render keeps on the device: per pixel of the tile a ray, a hit, the shadow
/// mask and one texel per layer plus the image being unwound; once per render the scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryPlan {
    pub per_pixel: u64,
    pub fixed: u64,
}

impl MemoryPlan {
    pub fn new(scene: &GpuScene, layers: u32) -> Self {
        use strata_kernels::frame_bytes::{PixelBytes, RGB8_BYTES};
        let per_pixel = PixelBytes::new(scene.params.mask_words)
            .with_extra(RGB8_BYTES)
            .total(layers);
        let fixed = size_of::<Params>() as u64
            + (size_of::<Sphere>() * scene.spheres.len().max(1)) as u64
            + (size_of::<Light>() * scene.lights.len().max(1)) as u64;
        MemoryPlan { per_pixel, fixed }
    }

    pub fn bytes(&self, pixels: u64) -> u64 {
        self.fixed + self.per_pixel * pixels
    }

    /// Pixels that fit in `available` bytes.
    pub fn pixels_in(&self, available: u64) -> u64 {
        available.saturating_sub(self.fixed) / self.per_pixel
    }
}
