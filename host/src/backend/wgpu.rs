//! The wgpu backend: a thin [`Backend`] impl over strata-wgpu's engine (the device side
//! lives there because strata-wgpu cannot depend on this crate), driven by the same
//! layered loop as every backend.

use std::time::Duration;

use strata_kernels::{Params, Texel};
use strata_wgpu::{Engine, Frame, Layer, Options, WgpuError};

use super::{Backend, BackendKind, Layout, Stage};
use crate::scene::gpu::GpuScene;

/// A device a caller opened (the viewer's, to present on), for the wgpu backend to
/// render on ([`super::AnyBackend::open_wgpu_on`]).
#[derive(Clone, Debug)]
pub struct WgpuDevice {
    pub adapter: strata_wgpu::wgpu::Adapter,
    pub device: strata_wgpu::wgpu::Device,
    pub queue: strata_wgpu::wgpu::Queue,
}

pub struct WgpuBackend {
    // Boxed: the engine is large (device, pipelines, limits) and AnyBackend's other
    // variants are small.
    engine: Box<Engine>,
}

impl WgpuBackend {
    pub fn open(options: &Options) -> Result<Self, WgpuError> {
        Ok(WgpuBackend {
            engine: Box::new(Engine::open(options)?),
        })
    }

    /// The engine on a caller's device (the viewer's: [`strata_wgpu::Engine::on_device`]).
    pub fn on_device(
        adapter: &strata_wgpu::wgpu::Adapter,
        device: strata_wgpu::wgpu::Device,
        queue: strata_wgpu::wgpu::Queue,
        options: &Options,
    ) -> Result<Self, WgpuError> {
        Ok(WgpuBackend {
            engine: Box::new(Engine::on_device(adapter, device, queue, options)?),
        })
    }

    /// From the next render on, the 8-bit image goes into `texture` on the device and
    /// the host's image is left as it was ([`strata_wgpu::Engine::set_target`]).
    pub fn set_target(
        &mut self,
        texture: Option<&strata_wgpu::wgpu::Texture>,
    ) -> Result<(), WgpuError> {
        self.engine.set_target(texture)
    }

    /// The default options for `layout`, with the environment's switches (read here, at
    /// the edge, as the CUDA backend's are in `CudaOptions::from_env`): the adapter by
    /// name (STRATA_WGPU_ADAPTER=substring) and a cap on the tile size
    /// (STRATA_WGPU_MAX_TILE_PIXELS=N, tests of the tile split).
    pub fn options(layout: Layout) -> Options {
        let mut options = Options {
            layout,
            max_tile_pixels: std::env::var("STRATA_WGPU_MAX_TILE_PIXELS")
                .ok()
                .and_then(|v| v.trim().parse().ok()),
            ..Options::default()
        };
        options.adapter.name_contains = std::env::var("STRATA_WGPU_ADAPTER").ok();
        options
    }

    pub fn adapter(&self) -> &strata_wgpu::AdapterSummary {
        self.engine.adapter()
    }

    pub fn engine(&self) -> &Engine {
        &self.engine
    }
}

impl Backend for WgpuBackend {
    type Frame = Frame;
    type Layer = Layer;
    type Error = WgpuError;
    const KIND: BackendKind = BackendKind::Wgpu;

    fn describe(&self) -> String {
        self.engine.describe()
    }

    fn max_tile_pixels(&self, scene: &GpuScene, layers: u32) -> Result<u64, WgpuError> {
        self.engine.max_tile_pixels(
            scene.spheres.len(),
            scene.lights.len(),
            scene.params.mask_words,
            layers,
        )
    }

    fn begin(&mut self, scene: &GpuScene, tile_pixels: u64) -> Result<Frame, WgpuError> {
        let lights = scene.kernel_lights();
        let mut frame = if self.engine.layout() == Layout::Bvh {
            let b = scene.bvh();
            let arrays = strata_wgpu::BvhArrays {
                nodes: &b.nodes,
                spheres: &b.spheres,
                ids: &b.ids,
            };
            self.engine
                .begin_bvh(&scene.spheres, &lights, arrays, &scene.params, tile_pixels)?
        } else {
            self.engine
                .begin(&scene.spheres, &lights, &scene.params, tile_pixels)?
        };
        // The session's kernels: those of the scene's plan (before any layer is made).
        self.engine
            .specialise(&mut frame, scene.features().specular);
        Ok(frame)
    }
    fn update(&mut self, frame: &mut Frame, scene: &GpuScene) -> Result<bool, WgpuError> {
        // A scene of another precision is another session's shape (layered::Session), so
        // the frame's bind groups always belong to the pipelines of its precision.
        if self.engine.layout() == Layout::Bvh {
            return Ok(false);
        }
        self.engine
            .update(frame, &scene.spheres, &scene.kernel_lights())?;
        Ok(true)
    }
    fn start_frame(&mut self, _frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.start_frame();
        Ok(())
    }
    fn new_layer(&mut self, frame: &Frame) -> Result<Layer, WgpuError> {
        self.engine.new_layer(frame)
    }
    fn set_tile(&mut self, frame: &mut Frame, params: &Params) -> Result<(), WgpuError> {
        self.engine.set_tile(frame, params)
    }
    fn camera(&mut self, frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.camera(frame)
    }
    fn intersect(&mut self, frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.intersect(frame)
    }
    fn shadows(&mut self, frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.shadows(frame)
    }
    fn lighting(&mut self, frame: &mut Frame, layer: &mut Layer) -> Result<(), WgpuError> {
        self.engine.lighting(frame, layer)
    }
    fn reflect(&mut self, frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.reflect(frame)
    }
    fn fused_bounce(&mut self, frame: &mut Frame, layer: &mut Layer) -> Result<(), WgpuError> {
        self.engine.fused_bounce(frame, layer)
    }
    fn lerp(
        &mut self,
        frame: &mut Frame,
        image: &mut Layer,
        layer: &Layer,
    ) -> Result<(), WgpuError> {
        self.engine.lerp(frame, image, layer)
    }
    fn texel_stage(
        &mut self,
        frame: &mut Frame,
        stage: Stage,
        image: &mut Layer,
    ) -> Result<(), WgpuError> {
        self.engine.texel_stage(frame, stage, image)
    }
    fn accumulate(
        &mut self,
        frame: &mut Frame,
        image: &mut Layer,
        layer: &Layer,
    ) -> Result<(), WgpuError> {
        self.engine.accumulate(frame, image, layer)
    }
    fn mega(
        &mut self,
        frame: &mut Frame,
        image: &mut Layer,
        bounces: u32,
    ) -> Result<(), WgpuError> {
        self.engine.mega(frame, image, bounces)
    }
    fn clear(&mut self, frame: &mut Frame, image: &mut Layer) -> Result<(), WgpuError> {
        self.engine.clear(frame, image)
    }
    fn read(
        &mut self,
        frame: &mut Frame,
        image: &Layer,
        out: &mut [[f32; 3]],
    ) -> Result<(), WgpuError> {
        self.engine
            .read_with(frame, image, |texels| super::copy_rgb(texels, out))
    }
    fn read_rgb8(
        &mut self,
        frame: &mut Frame,
        image: &Layer,
        out: &mut [[u8; 3]],
    ) -> Result<(), WgpuError> {
        if self.engine.has_target() {
            return self.engine.write_rgb8_to_target(frame, image);
        }
        self.engine
            .read_rgb8_with(frame, image, |bytes| super::copy_rgb8(bytes, out))
    }

    fn write_layer(
        &mut self,
        _frame: &mut Frame,
        layer: &mut Layer,
        texels: &[Texel],
    ) -> Result<(), WgpuError> {
        self.engine.write_layer(layer, texels)
    }

    fn open_lists(&mut self, frame: &mut Frame, lists: usize) -> Result<(), WgpuError> {
        self.engine.open_lists(frame, lists)
    }
    fn use_list(&mut self, frame: &mut Frame, list: Option<usize>) -> Result<(), WgpuError> {
        self.engine.use_list(frame, list)
    }
    fn compact(&mut self, frame: &mut Frame, list: usize) -> Result<(), WgpuError> {
        self.engine.compact(frame, list)
    }

    /// Device time per stage of the last render (timestamp queries; empty without them).
    fn stage_times(&self) -> Vec<(&'static str, Duration)> {
        self.engine.stage_times()
    }

    fn device_time(&self) -> Option<Duration> {
        self.engine.device_time()
    }

    fn open_tree(&mut self, frame: &mut Frame) -> Result<(), WgpuError> {
        self.engine.open_tree(frame)
    }

    fn queue_full(entries: u64, capacity: u64) -> WgpuError {
        WgpuError::TreeTooWide { entries, capacity }
    }

    fn tree_split(&mut self, frame: &mut Frame, tree: &mut Layer) -> Result<(), WgpuError> {
        self.engine.tree_split(frame, tree)
    }

    fn tree_scan(&mut self, frame: &mut Frame) -> Result<u32, WgpuError> {
        self.engine.tree_scan(frame)
    }

    fn tree_spawn(&mut self, frame: &mut Frame, tree: &mut Layer) -> Result<(), WgpuError> {
        self.engine.tree_spawn(frame, tree)
    }

    fn tree_unwind(
        &mut self,
        frame: &mut Frame,
        tree: &Layer,
        layer: &mut Layer,
        deeper: &Layer,
    ) -> Result<(), WgpuError> {
        self.engine.tree_unwind(frame, tree, layer, deeper)
    }
}
