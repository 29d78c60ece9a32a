//! One buffer's read mapping, asked for before the wait that completes it.

use crate::error::WgpuError;

/// A read mapping of the first `bytes` of a MAP_READ buffer, asked for before the wait
/// that completes it: one wait then serves the image and the timestamps. Dropping it
/// unmaps the buffer, read or not: a mapping left behind by a failed wait would otherwise
/// stay pending, and every later frame's map of that buffer would fail.
pub(crate) struct Mapping<'a> {
    pub(crate) buffer: &'a wgpu::Buffer,
    pub(crate) bytes: u64,
    pub(crate) name: &'static str,
    pub(crate) done: std::sync::mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    /// False once the map is known to have failed: the buffer is then not mapped by this
    /// request (it may be by another), so it must not be unmapped.
    pub(crate) held: bool,
}

impl Drop for Mapping<'_> {
    fn drop(&mut self) {
        // A map refused before it was read holds nothing either; unmapping a pending map
        // cancels it.
        let refused = matches!(self.done.try_recv(), Ok(Err(_)));
        if self.held && !refused {
            self.buffer.unmap();
        }
    }
}

impl<'a> Mapping<'a> {
    pub(crate) fn request(buffer: &'a wgpu::Buffer, bytes: u64, name: &'static str) -> Self {
        let (tx, done) = std::sync::mpsc::channel();
        buffer
            .slice(0..bytes)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        Mapping {
            buffer,
            bytes,
            name,
            done,
            held: true,
        }
    }

    /// After a wait: hands the mapped bytes to `use_view` (the drop then unmaps).
    pub(crate) fn read<R>(mut self, use_view: impl FnOnce(&[u8]) -> R) -> Result<R, WgpuError> {
        let name = self.name;
        let readback = |message: String| WgpuError::Readback {
            buffer: name,
            message,
        };
        match self.done.try_recv() {
            Err(_) => return Err(readback("the map callback did not run in the wait".into())),
            Ok(Err(e)) => {
                self.held = false;
                return Err(readback(e.to_string()));
            }
            Ok(Ok(())) => {}
        }
        let view = self
            .buffer
            .slice(0..self.bytes)
            .get_mapped_range()
            .map_err(|e| readback(e.to_string()))?;
        Ok(use_view(&view))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::{AdapterChoice, Gpu};

    fn staging(gpu: &Gpu) -> wgpu::Buffer {
        gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("test staging"),
            size: 256,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// A frame whose wait failed drops its mapping unread; the next frame must still be
    /// able to map the same staging buffer.
    #[test]
    fn an_unread_mapping_frees_its_buffer() {
        let gpu = Gpu::open(&AdapterChoice::default(), false)
            .unwrap_or_else(|e| panic!("this test needs a wgpu adapter (lavapipe on CI): {e}"));
        let buffer = staging(&gpu);
        drop(Mapping::request(&buffer, 256, "abandoned"));
        let next = Mapping::request(&buffer, 256, "next");
        gpu.wait("mapping again").unwrap();
        assert_eq!(next.read(|view| view.len()).unwrap(), 256);
        gpu.check("after the read").unwrap();
    }

    /// A map refused because the buffer is already mapped leaves that mapping alone.
    #[test]
    fn a_refused_mapping_leaves_the_other_mapped() {
        let gpu = Gpu::open(&AdapterChoice::default(), false)
            .unwrap_or_else(|e| panic!("this test needs a wgpu adapter (lavapipe on CI): {e}"));
        let buffer = staging(&gpu);
        let first = Mapping::request(&buffer, 256, "first");
        let refused = Mapping::request(&buffer, 256, "refused");
        gpu.wait("mapping twice").unwrap();
        assert!(matches!(
            refused.read(|_| ()),
            Err(WgpuError::Readback {
                buffer: "refused",
                ..
            })
        ));
        let dropped = Mapping::request(&buffer, 256, "refused, dropped unread");
        gpu.wait("mapping a third time").unwrap();
        drop(dropped);
        assert_eq!(first.read(|view| view.len()).unwrap(), 256);
        gpu.check("after both").unwrap();
    }
}
