//! The tree's stages on the engine (kernels-ptx/src/stages/tree.rs; the host's loop is
//! host/src/layered/tree.rs): split, scan (whose total is read back), spawn (then the
//! spawned queue copied into the frame's rays) and the unwind, each pipeline made on its
//! first dispatch and each bind group made per dispatch (a tree renders depth by depth,
//! submitting at every depth, so the groups cost nothing beside it).

use strata_kernels::registry::{Buf, Stage};
use strata_kernels::{tree, Ray};

use crate::engine::Engine;
use crate::error::WgpuError;
use crate::frame::{Frame, Layer, TreeBuffers};
use crate::pipelines::bind;

impl Engine {
    /// The tree's buffers for queues of up to the frame's tile size.
    pub fn open_tree(&mut self, f: &mut Frame) -> Result<(), WgpuError> {
        use wgpu::BufferUsages as U;
        let n = f.capacity;
        let chunks = n.div_ceil(tree::TREE_CHUNK as u64);
        let ray = size_of::<Ray>() as u64;
        f.tree = Some(TreeBuffers {
            spawned: self
                .gpu
                .buffer("tree queue", n * ray, U::STORAGE | U::COPY_SRC)?,
            sums: self
                .gpu
                .buffer("tree counts", (chunks + 1) * 4, U::STORAGE | U::COPY_SRC)?,
            total: self
                .gpu
                .buffer("tree count readback", 4, U::MAP_READ | U::COPY_DST)?,
            entries: 0,
        });
        Ok(())
    }

    /// Dispatches the tree stage `stage` over the frame's queue (the tile's entries),
    /// with `own` binding the layers it takes and the tree's buffers.
    fn tree_dispatch<'a>(
        &mut self,
        f: &'a Frame,
        stage: Stage,
        own: impl Fn(Buf) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<(), WgpuError> {
        let module = self.pipeline_on_use(stage)?;
        let t = f.tree.as_ref().expect("open_tree made the tree's buffers");
        let group = bind(&self.gpu, self.pipelines.get(stage), module, |b| match b {
            Buf::Sums => Some(t.sums.as_entire_binding()),
            Buf::Spawned => Some(t.spawned.as_entire_binding()),
            b => own(b).or_else(|| f.sources.get(b)),
        });
        let threads = stage.launch().threads.count(f.params.tile_pixels());
        self.dispatch(stage, &group, threads)
    }

    pub fn tree_split(&mut self, f: &Frame, nodes: &Layer) -> Result<(), WgpuError> {
        self.tree_dispatch(f, Stage::TreeSplit, |b| {
            (b == Buf::Tree).then(|| nodes.texels.as_entire_binding())
        })
    }

    /// The scan, and its total read back (it sizes the next depth).
    pub fn tree_scan(&mut self, f: &mut Frame) -> Result<u32, WgpuError> {
        self.tree_dispatch(f, Stage::TreeScan, |_| None)?;
        let chunks = tree::chunks(f.params.tile_pixels()) as u64;
        let t = f.tree.as_ref().expect("open_tree made the tree's buffers");
        self.encoder()
            .copy_buffer_to_buffer(&t.sums, chunks * 4, &t.total, 0, 4);
        let total = self
            .submit_and_map("the tree's scan", &t.total, 4, "tree count readback")?
            .read(|view| u32::from_le_bytes([view[0], view[1], view[2], view[3]]))?;
        f.tree.as_mut().expect("made above").entries = total;
        Ok(total)
    }

    /// The spawn, then the next queue (the last scan's total) copied into the rays.
    pub fn tree_spawn(&mut self, f: &Frame, nodes: &Layer) -> Result<(), WgpuError> {
        self.tree_dispatch(f, Stage::TreeSpawn, |b| {
            (b == Buf::Tree).then(|| nodes.texels.as_entire_binding())
        })?;
        let t = f.tree.as_ref().expect("open_tree made the tree's buffers");
        let bytes = t.entries as u64 * size_of::<Ray>() as u64;
        if bytes > 0 {
            self.encoder()
                .copy_buffer_to_buffer(&t.spawned, 0, &f.sources.rays, 0, bytes);
        }
        Ok(())
    }

    pub fn tree_unwind(
        &mut self,
        f: &Frame,
        nodes: &Layer,
        layer: &Layer,
        deeper: &Layer,
    ) -> Result<(), WgpuError> {
        self.tree_dispatch(f, Stage::TreeUnwind, |b| match b {
            Buf::Tree => Some(nodes.texels.as_entire_binding()),
            Buf::Layer => Some(layer.texels.as_entire_binding()),
            Buf::Deeper => Some(deeper.texels.as_entire_binding()),
            _ => None,
        })
    }
}
