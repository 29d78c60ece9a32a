//! The window's wgpu side: the surface, the texture the frame is uploaded to, and the
//! pass that draws it (1:1 where the window is the frame's size, else scaled to fit with
//! nearest texels) under the egui overlay.

use std::sync::{Arc, Mutex};

use anyhow::{anyhow, bail, Context};
use strata::image_io::Image8;
use winit::window::Window;

const BLIT: &str = r#"
struct Fit { origin: vec2<f32>, size: vec2<f32> }
@group(0) @binding(0) var frame: texture_2d<f32>;
@group(0) @binding(1) var<uniform> fit: Fit;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    return vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    // p.xy is a pixel centre of the surface; the texel under it, nearest.
    let dims = vec2<f32>(textureDimensions(frame));
    let t = (p.xy - fit.origin) * dims / fit.size;
    let texel = clamp(vec2<i32>(floor(t)), vec2<i32>(0), vec2<i32>(dims) - 1);
    return vec4<f32>(textureLoad(frame, texel, 0).rgb, 1.0);
}
"#;

pub struct Gpu {
    surface: wgpu::Surface<'static>,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub config: wgpu::SurfaceConfiguration,
    pub adapter: String,
    handle: wgpu::Adapter,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    fit: wgpu::Buffer,
    /// Two frame textures, written in turn: a frame is uploaded into the one the last
    /// draw did not read, so the upload never waits on the draw before it.
    textures: Vec<(wgpu::Texture, wgpu::BindGroup)>,
    /// The texture the next draw shows.
    shown: usize,
    /// RGBA staging of the RGB frame (the texture formats have no 3-byte texel).
    rgba: Vec<u8>,
    lost: Arc<Mutex<Option<String>>>,
}

/// What a frame's surface texture came to.
pub enum Acquired {
    Ready(wgpu::SurfaceTexture),
    /// Not drawable now (occluded, timed out, reconfigured): skip this frame.
    Skip,
}

impl Gpu {
    pub fn open(window: Arc<Window>, vsync: bool) -> anyhow::Result<Gpu> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance
            .create_surface(window.clone())
            .context("cannot make a wgpu surface for the window")?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .map_err(|e| {
            anyhow!(
                "no Vulkan, Metal or DX12 adapter can present to this window ({e}); on a \
                 machine without a GPU, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers"
            )
        })?;
        let adapter_name = adapter.get_info().name;
        // The device the wgpu backend asks for, so that it renders on this one.
        let descriptor = strata_wgpu::device_descriptor(&adapter, true);
        let (device, queue) = pollster::block_on(adapter.request_device(&descriptor))
            .with_context(|| format!("cannot open {adapter_name} to present"))?;
        let lost = Arc::new(Mutex::new(None));
        let l = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = l.lock() {
                l.get_or_insert(format!("{reason:?}: {message}"));
            }
        });
        let caps = surface.get_capabilities(&adapter);
        // A linear format shows the PNG's bytes as they are (the image has no gamma).
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .with_context(|| {
                format!("{adapter_name} offers no format for this window's surface")
            })?;
        let present_mode = if vsync {
            wgpu::PresentMode::Fifo
        } else {
            [wgpu::PresentMode::Immediate, wgpu::PresentMode::Mailbox]
                .into_iter()
                .find(|m| caps.present_modes.contains(m))
                .unwrap_or_else(|| {
                    eprintln!("strata: --no-vsync: the surface has neither immediate nor mailbox presentation; presenting at the display's rate");
                    wgpu::PresentMode::Fifo
                })
        };
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps
                .alpha_modes
                .first()
                .copied()
                .unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: Vec::new(),
        };
        surface.configure(&device, &config);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit"),
            source: wgpu::ShaderSource::Wgsl(BLIT.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let fit = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("fit"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Gpu {
            surface,
            device,
            queue,
            config,
            adapter: adapter_name,
            handle: adapter,
            pipeline,
            layout,
            fit,
            textures: Vec::new(),
            shown: 0,
            rgba: Vec::new(),
            lost,
        })
    }

    /// Follows the window's new size.
    pub fn resize(&mut self, width: u32, height: u32) {
        self.config.width = width.max(1);
        self.config.height = height.max(1);
        self.surface.configure(&self.device, &self.config);
    }

    fn frame_texture(&self, w: u32, h: u32) -> (wgpu::Texture, wgpu::BindGroup) {
        let texture = self.device.create_texture(&frame_texture_descriptor(
            w,
            h,
            wgpu::TextureUsages::COPY_DST,
        ));
        let view = texture.create_view(&Default::default());
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("blit"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.fit.as_entire_binding(),
                },
            ],
        });
        (texture, group)
    }

    /// The device, for the wgpu backend to render on.
    pub fn shared(&self) -> strata::backend::WgpuDevice {
        strata::backend::WgpuDevice {
            adapter: self.handle.clone(),
            device: self.device.clone(),
            queue: self.queue.clone(),
        }
    }

    /// The texture the last draw did not show, of `w` x `h` (both made anew on a new
    /// size): the one the next frame goes into.
    pub fn next_texture(&mut self, w: u32, h: u32) -> wgpu::Texture {
        let fits = self
            .textures
            .first()
            .is_some_and(|(t, _)| (t.width(), t.height()) == (w, h));
        if !fits {
            self.textures = (0..2).map(|_| self.frame_texture(w, h)).collect();
            self.shown = 0;
        }
        self.textures[(self.shown + 1) % 2].0.clone()
    }

    /// The next draw shows [`Gpu::next_texture`]'s texture.
    pub fn show_next(&mut self) {
        self.shown = (self.shown + 1) % self.textures.len().max(1);
    }

    /// Uploads `image` into the texture the last draw did not show, which the next draw
    /// shows.
    pub fn upload(&mut self, image: &Image8) {
        let (w, h) = (image.width, image.height);
        let texture = self.next_texture(w, h);
        self.show_next();
        self.rgba.clear();
        self.rgba
            .extend(image.pixels.iter().flat_map(|&[r, g, b]| [r, g, b, 255]));
        self.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &self.rgba,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * w),
                rows_per_image: Some(h),
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
    }

    /// The surface's next texture; a lost surface or device is an error.
    pub fn acquire(&mut self) -> anyhow::Result<Acquired> {
        if let Some(why) = self.lost.lock().ok().and_then(|l| l.clone()) {
            bail!("the presenting device {} was lost ({why})", self.adapter);
        }
        Ok(match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Acquired::Ready(t),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                // Drawn this once; the next frame gets a configured surface.
                self.surface.configure(&self.device, &self.config);
                Acquired::Ready(t)
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                Acquired::Skip
            }
            wgpu::CurrentSurfaceTexture::Outdated => {
                self.surface.configure(&self.device, &self.config);
                Acquired::Skip
            }
            wgpu::CurrentSurfaceTexture::Lost => {
                bail!("the window's surface was lost ({})", self.adapter)
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                bail!(
                    "the window's surface refused its texture (a validation error, {})",
                    self.adapter
                )
            }
        })
    }

    /// Draws the uploaded frame into `target`, fitted to the surface and centred,
    /// recording into `encoder`; `then` draws into the same pass (the overlay).
    pub fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        then: impl FnOnce(&mut wgpu::RenderPass<'static>),
    ) {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.1,
                            g: 0.1,
                            b: 0.1,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            })
            .forget_lifetime();
        if let Some((texture, group)) = self.textures.get(self.shown) {
            let fit = fit(
                (texture.width(), texture.height()),
                (self.config.width, self.config.height),
            );
            self.queue
                .write_buffer(&self.fit, 0, bytemuck::cast_slice(&fit));
            pass.set_viewport(fit[0], fit[1], fit[2], fit[3], 0.0, 1.0);
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
            pass.set_viewport(
                0.0,
                0.0,
                self.config.width as f32,
                self.config.height as f32,
                0.0,
                1.0,
            );
        }
        then(&mut pass);
    }
}

/// A frame texture of `w` x `h`: sampled by the blit, written by the wgpu backend on the
/// device (STORAGE_BINDING), and `extra` (COPY_DST for uploaded frames).
pub fn frame_texture_descriptor(
    w: u32,
    h: u32,
    extra: wgpu::TextureUsages,
) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: Some("frame"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: strata_wgpu::TARGET_FORMAT,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING | extra,
        view_formats: &[],
    }
}

/// The rectangle (x, y, width, height) of `surface` that shows an `image` of that size:
/// 1:1 where it fits, else the largest of the image's aspect, centred on whole pixels.
pub fn fit(image: (u32, u32), surface: (u32, u32)) -> [f32; 4] {
    let (iw, ih) = (image.0 as f64, image.1 as f64);
    let (sw, sh) = (surface.0 as f64, surface.1 as f64);
    let scale = (sw / iw).min(sh / ih).min(1.0);
    let (w, h) = ((iw * scale).round(), (ih * scale).round());
    let (x, y) = (((sw - w) / 2.0).floor(), ((sh - h) / 2.0).floor());
    [x as f32, y as f32, w as f32, h as f32]
}

#[cfg(test)]
mod tests {
    use super::fit;

    #[test]
    fn fits_one_to_one_or_scaled_down() {
        assert_eq!(fit((512, 512), (512, 512)), [0.0, 0.0, 512.0, 512.0]);
        assert_eq!(fit((512, 512), (800, 600)), [144.0, 44.0, 512.0, 512.0]);
        assert_eq!(fit((1920, 1080), (960, 1080)), [0.0, 270.0, 960.0, 540.0]);
    }
}
