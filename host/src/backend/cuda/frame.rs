//! A CUDA frame's device buffers (the scene's, the tile's, the hierarchy's, the work
//! lists) and a layer of the stack, and how a launch's arguments are found among them.

use cudarc::driver::{CudaGraph, CudaSlice};
use strata_kernels::registry::{Buf, Kernel};
use strata_kernels::{BvhNode, BvhSphere, Hit, Light, Params, Ray, Sphere, Texel};

use super::kernels::Module;
use super::memory::DeviceBuffer;
use super::CudaError;
use crate::plan::Features;

pub struct CudaFrame {
    pub(super) params_host: Params,
    pub(super) params: DeviceBuffer<Params>,
    pub(super) spheres: DeviceBuffer<Sphere>,
    pub(super) lights: DeviceBuffer<Light>,
    pub(super) rays: DeviceBuffer<Ray>,
    pub(super) hits: DeviceBuffer<Hit>,
    pub(super) mask: DeviceBuffer<u32>,
    /// The 8-bit image of the tile, made on the first 8-bit read-back.
    pub(super) rgb8: Option<DeviceBuffer<u32>>,
    /// Pixels the per-pixel buffers hold.
    pub(super) capacity: u64,
    /// `Params::shared_spheres` for this scene and layout.
    pub(super) shared_spheres: u32,
    /// The tile's stages recorded once (one-tile frames), replayed every frame.
    pub(super) graph: Option<CudaGraph>,
    /// The hierarchy, for the bvh layout only.
    pub(super) bvh: Option<CudaBvh>,
    /// The megakernel's bounce count (one u32; `bounces_host` on the host), uploaded in
    /// `begin` so that a recorded frame never copies from the host mid-capture.
    pub(super) bounces: DeviceBuffer<u32>,
    pub(super) bounces_host: u32,
    /// What the scene's plan needs: the kernels specialised for it are chosen by these
    /// (a scene needing more opens a new session, layered::Session).
    pub(super) features: Features,
    /// The module of the scene's sphere test (likewise fixed for the session).
    pub(super) module: Module,
    /// `--compact on`: one work list per bounce after the first (count, then up to
    /// `capacity` tile pixels), and the one the stages run over now.
    pub(super) lists: Vec<DeviceBuffer<u32>>,
    pub(super) active: Option<usize>,
    /// A scene with glass: the tree's spawned queue and chunk counts (`open_tree`), and
    /// the total the last scan read back (the next queue's length).
    pub(super) tree: Option<CudaTree>,
}

/// The tree's buffers (kernels-ptx/src/stages/tree.rs).
pub struct CudaTree {
    pub(super) spawned: DeviceBuffer<Ray>,
    pub(super) sums: DeviceBuffer<u32>,
    pub(super) entries: u32,
}

impl CudaFrame {
    /// The frame's own buffer `b` (the scene's, the tile's, the hierarchy's), if it holds
    /// one; a layer, the image, the 8-bit image and compact's list are a launch's.
    pub(super) fn buffer(&self, b: Buf) -> Option<&CudaSlice<u8>> {
        let bvh = self.bvh.as_ref();
        Some(match b {
            Buf::Params => &self.params.bytes,
            Buf::Rays => &self.rays.bytes,
            Buf::Hits => &self.hits.bytes,
            Buf::Spheres => &self.spheres.bytes,
            Buf::Lights => &self.lights.bytes,
            Buf::Mask => &self.mask.bytes,
            Buf::Bounces => &self.bounces.bytes,
            Buf::Nodes => &bvh?.nodes.bytes,
            Buf::NodeCount => &bvh?.node_count.bytes,
            Buf::Escape => &bvh?.escape.as_ref()?.bytes,
            Buf::LeafSpheres => &bvh?.spheres.bytes,
            Buf::Ids => &bvh?.ids.bytes,
            Buf::Sums => &self.tree.as_ref()?.sums.bytes,
            Buf::Spawned => &self.tree.as_ref()?.spawned.bytes,
            Buf::Layer | Buf::Image | Buf::Rgb8 | Buf::Next => return None,
            Buf::Tree | Buf::Deeper => return None,
            Buf::Range | Buf::List | Buf::DispatchArgs => return None,
        })
    }

    /// `kernel`'s arguments in its parameters' order (the registry's [`Stage::args`]):
    /// each the launch's own buffer of that name in `own`, else the frame's; a work-list
    /// kernel gets the active list after the params.
    pub(super) fn args<'a>(
        &'a self,
        kernel: &'static Kernel,
        own: &[(Buf, &'a CudaSlice<u8>)],
    ) -> Result<Vec<&'a CudaSlice<u8>>, CudaError> {
        let mut out = Vec::with_capacity(kernel.params());
        for a in kernel.args() {
            let found = own.iter().find(|(b, _)| *b == a.buf).map(|(_, s)| *s);
            out.push(
                found
                    .or_else(|| self.buffer(a.buf))
                    .ok_or(CudaError::Arity {
                        kernel: kernel.name,
                        passed: out.len(),
                        expected: Some(kernel.params()),
                    })?,
            );
        }
        if let (true, Some(k)) = (kernel.listed, self.active) {
            out.insert(1, &self.lists[k].bytes);
        }
        Ok(out)
    }
}

/// The bvh layout's buffers (host/src/bvh.rs), uploaded once per render.
pub struct CudaBvh {
    pub(super) nodes: DeviceBuffer<BvhNode>,
    /// One u32: the node count.
    pub(super) node_count: DeviceBuffer<u32>,
    pub(super) spheres: DeviceBuffer<BvhSphere>,
    pub(super) ids: DeviceBuffer<u32>,
    /// Each node's escape index, for the stackless walk only.
    pub(super) escape: Option<DeviceBuffer<u32>>,
}

/// One layer of the stack (or the image being unwound), in device memory.
pub struct CudaLayer {
    pub(super) texels: DeviceBuffer<Texel>,
}
