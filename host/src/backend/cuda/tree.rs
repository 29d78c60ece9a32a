//! The tree's buffers and its two steps beyond a launch (kernels-ptx/src/stages/tree.rs,
//! host/src/layered/tree.rs): the scan's total read back (it sizes the next depth), and
//! the spawned queue copied into the frame's rays.

use strata_kernels::registry::{Buf, Stage};
use strata_kernels::{tree, Ray};

use super::frame::CudaTree;
use super::memory::DeviceBuffer;
use super::{CudaBackend, CudaError, CudaFrame, CudaLayer};

impl CudaBackend {
    /// The spawned queue and the chunk counts, for queues of the frame's capacity.
    pub(super) fn tree_buffers(&mut self, f: &mut CudaFrame) -> Result<(), CudaError> {
        let n = f.capacity as usize;
        let chunks = tree::chunks(f.capacity as u32) as usize;
        f.tree = Some(CudaTree {
            spawned: DeviceBuffer::zeroed(&self.stream, "tree queue", n)?,
            sums: DeviceBuffer::zeroed(&self.stream, "tree counts", chunks + 1)?,
            entries: 0,
        });
        Ok(())
    }

    /// The scan, then its total (the next queue's length) read back: the one wait of a
    /// depth.
    pub(super) fn scan_and_read(&mut self, f: &mut CudaFrame) -> Result<u32, CudaError> {
        self.run(Stage::TreeScan, f, &[])?;
        let chunks = tree::chunks(f.params_host.tile_pixels()) as usize;
        let t = f.tree.as_mut().expect("open_tree made the tree's buffers");
        let mut total = [0u8; 4];
        let at = 4 * chunks;
        self.stream
            .memcpy_dtoh(&t.sums.bytes.slice(at..at + 4), &mut total)
            .map_err(|source| CudaError::Copy {
                buffer: "tree count",
                bytes: 4,
                source,
            })?;
        self.stream
            .synchronize()
            .map_err(|source| CudaError::Async {
                at: "the tree's scan",
                source,
            })?;
        t.entries = u32::from_le_bytes(total);
        Ok(t.entries)
    }

    /// The spawn, then the next queue (the last scan's total) copied into the rays.
    pub(super) fn spawn_into_rays(
        &mut self,
        f: &mut CudaFrame,
        nodes: &mut CudaLayer,
    ) -> Result<(), CudaError> {
        self.run(Stage::TreeSpawn, f, &[(Buf::Tree, &nodes.texels.bytes)])?;
        let t = f.tree.as_ref().expect("open_tree made the tree's buffers");
        let bytes = t.entries as usize * size_of::<Ray>();
        if bytes > 0 {
            self.stream
                .memcpy_dtod(
                    &t.spawned.bytes.slice(..bytes),
                    &mut f.rays.bytes.slice_mut(..bytes),
                )
                .map_err(|source| CudaError::Copy {
                    buffer: "tree queue",
                    bytes: bytes as u64,
                    source,
                })?;
        }
        Ok(())
    }
}
