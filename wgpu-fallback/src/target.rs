//! The engine on a caller's device (the viewer's, which presents on it), and a frame's
//! 8-bit image written into a texture there instead of read back: each tile's quantised
//! words (the same `quantize` stage and buffer the read-back path uses, so the texels are
//! the PNG's bytes) are unpacked by one compute pass into the texture at the tile's
//! place.

use strata_kernels::registry::{Buf, Stage};

use crate::device::Gpu;
use crate::engine::{Engine, Options};
use crate::error::WgpuError;
use crate::frame::{Frame, Layer};
use crate::pipelines::bind;
use crate::shaders::Module;

/// The format of a texture [`Engine::set_target`] writes (a storage texture; the bytes
/// go in unconverted, alpha 255).
pub const TARGET_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

const GROUP: u32 = 64;

/// Each thread one pixel of the tile: its three bytes out of the packed words
/// (`quantize::rgb8_word`, little-endian, three bytes a pixel), stored at the tile's
/// place. An 8-bit value v stored as v / 255 in an rgba8unorm texel is v again (the
/// conversion rounds to nearest, and v / 255 * 255 is within an ulp of v).
const SHADER: &str = r#"
struct Tile { x: u32, y: u32, width: u32, height: u32 }
@group(0) @binding(0) var<uniform> tile: Tile;
@group(0) @binding(1) var<storage, read> rgb8: array<u32>;
@group(0) @binding(2) var frame: texture_storage_2d<rgba8unorm, write>;

fn byte(i: u32) -> u32 {
    return (rgb8[i / 4u] >> (8u * (i % 4u))) & 255u;
}

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = (wg.y * groups.x + wg.x) * 64u + lid;
    if i >= tile.width * tile.height {
        return;
    }
    let c = vec3<f32>(vec3<u32>(byte(3u * i), byte(3u * i + 1u), byte(3u * i + 2u)));
    let at = vec2<u32>(tile.x + i % tile.width, tile.y + i / tile.width);
    textureStore(frame, at, vec4<f32>(c / 255.0, 1.0));
}
"#;

/// The pass and the texture it writes.
pub(crate) struct Target {
    pipeline: wgpu::ComputePipeline,
    tile: wgpu::Buffer,
    texture: Option<(wgpu::Texture, wgpu::TextureView)>,
}

impl Target {
    fn new(gpu: &Gpu) -> Result<Target, WgpuError> {
        let device = &gpu.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("rgb8 to texture"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("rgb8 to texture"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(WgpuError::Pipeline {
                stage: "rgb8 to texture",
                message: e.to_string(),
            });
        }
        let tile = gpu.buffer(
            "texture tile",
            16,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        Ok(Target {
            pipeline,
            tile,
            texture: None,
        })
    }
}

impl Engine {
    /// The engine on `device` and `queue`, opened by the caller on `adapter` with
    /// [`crate::device_descriptor`] (what it lacks of that is not used), so frames can
    /// stay on the device the caller presents with. `options.adapter` is not consulted.
    /// The engine takes over the device's lost and uncaptured-error callbacks: its
    /// renders report them.
    pub fn on_device(
        adapter: &wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        options: &Options,
    ) -> Result<Engine, WgpuError> {
        Self::with_gpu(Gpu::on_device(adapter, device, queue), options)
    }

    /// From the next tile on, writes each tile's 8-bit image into `texture` (of
    /// [`TARGET_FORMAT`], the frame's size, with STORAGE_BINDING, on this engine's device)
    /// in place of reading it back ([`Engine::write_rgb8_to_target`]); None: read back
    /// again.
    pub fn set_target(&mut self, texture: Option<&wgpu::Texture>) -> Result<(), WgpuError> {
        let Some(texture) = texture else {
            if let Some(t) = &mut self.target {
                t.texture = None;
            }
            return Ok(());
        };
        if self.target.is_none() {
            self.target = Some(Target::new(&self.gpu)?);
        }
        let view = texture.create_view(&Default::default());
        if let Some(t) = &mut self.target {
            t.texture = Some((texture.clone(), view));
        }
        Ok(())
    }

    /// Whether tiles go into a texture ([`Engine::set_target`]).
    pub fn has_target(&self) -> bool {
        self.target.as_ref().is_some_and(|t| t.texture.is_some())
    }

    /// The tile's image quantised on the device (as [`Engine::read_rgb8_with`] does) and
    /// written into the target texture at the tile's place; submitted and waited for,
    /// nothing read back.
    pub fn write_rgb8_to_target(&mut self, f: &Frame, image: &Layer) -> Result<(), WgpuError> {
        let p = f.params;
        let outside = |why: String| WgpuError::Device {
            during: "writing the frame into its texture",
            message: why,
        };
        let Some((texture, view)) = self.target.as_ref().and_then(|t| t.texture.clone()) else {
            return Err(outside("no texture was set".into()));
        };
        if (texture.width(), texture.height()) != (p.width, p.height)
            || texture.format() != TARGET_FORMAT
        {
            return Err(outside(format!(
                "the texture is {}x{} {:?}, the frame {}x{} {TARGET_FORMAT:?}",
                texture.width(),
                texture.height(),
                texture.format(),
                p.width,
                p.height
            )));
        }
        let group = image.quantize.get_or_init(|| {
            let module = Module::of(Stage::Quantize, self.layout);
            bind(&self.gpu, &self.pipelines.quantize, module, |b| match b {
                Buf::Image => Some(image.texels.as_entire_binding()),
                Buf::Rgb8 => Some(f.rgb8.as_entire_binding()),
                b => f.sources.get(b),
            })
        });
        let pixels = p.tile_pixels();
        self.dispatch(Stage::Quantize, group, pixels)?;
        let Some(target) = &self.target else {
            unreachable!("the texture was just read from it");
        };
        let tile = [p.tile_x, p.tile_y, p.tile_width, p.tile_height];
        self.gpu
            .queue
            .write_buffer(&target.tile, 0, bytemuck::cast_slice(&tile));
        let group = self
            .gpu
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("rgb8 to texture"),
                layout: &target.pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: target.tile.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: f.rgb8.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                ],
            });
        let pipeline = target.pipeline.clone();
        let groups = pixels.div_ceil(GROUP).max(1);
        let x = groups.min(self.gpu.limits.max_compute_workgroups_per_dimension.max(1));
        {
            let mut pass = self
                .encoder()
                .begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("rgb8 to texture"),
                    timestamp_writes: None,
                });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
        }
        self.submit("writing the frame into its texture")
    }
}
