//! A tile's image back to the host: the float texels, or the 8-bit image quantised on
//! the device, mapped in the same wait as the tile's submission.

use strata_kernels::registry::{Buf, Stage};
use strata_kernels::Texel;

use crate::engine::Engine;
use crate::error::WgpuError;
use crate::frame::{Frame, Layer};
use crate::mapping::Mapping;
use crate::pipelines::bind;
use crate::shaders::Module;

impl Engine {
    /// Runs the tile's commands and returns its texels, row-major over the tile.
    /// Submits the tile and hands its texels, while mapped, to `use_texels`.
    pub fn read_with<R>(
        &mut self,
        f: &Frame,
        image: &Layer,
        use_texels: impl FnOnce(&[Texel]) -> R,
    ) -> Result<R, WgpuError> {
        let bytes = f.params.tile_pixels() as u64 * size_of::<Texel>() as u64;
        self.encoder()
            .copy_buffer_to_buffer(&image.texels, 0, &f.staging, 0, bytes);
        self.submit_and_map("rendering a tile", &f.staging, bytes, "image readback")?
            .read(|view| use_texels(bytemuck::cast_slice(view)))
    }

    /// [`Engine::read_with`] of the 8-bit image: quantised on the device and packed r, g,
    /// b (`quantize::rgb8_word`), so 3 bytes a pixel come back.
    pub fn read_rgb8_with<R>(
        &mut self,
        f: &Frame,
        image: &Layer,
        use_bytes: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, WgpuError> {
        let group = image.quantize.get_or_init(|| {
            let module = Module::of(Stage::Quantize, self.layout);
            bind(&self.gpu, &self.pipelines.quantize, module, |b| match b {
                Buf::Image => Some(image.texels.as_entire_binding()),
                Buf::Rgb8 => Some(f.rgb8.as_entire_binding()),
                b => f.sources.get(b),
            })
        });
        let pixels = f.params.tile_pixels();
        self.dispatch(Stage::Quantize, group, pixels)?;
        let bytes = strata_kernels::quantize::rgb8_words(pixels) as u64 * 4;
        self.encoder()
            .copy_buffer_to_buffer(&f.rgb8, 0, &f.staging8, 0, bytes);
        self.submit_and_map(
            "rendering a tile",
            &f.staging8,
            bytes,
            "8-bit image readback",
        )?
        .read(use_bytes)
    }

    /// [`Engine::submit`] of a tile whose last command copies into `buffer`, mapped for
    /// reading in the same wait.
    pub(crate) fn submit_and_map<'b>(
        &mut self,
        during: &'static str,
        buffer: &'b wgpu::Buffer,
        bytes: u64,
        name: &'static str,
    ) -> Result<Mapping<'b>, WgpuError> {
        let encoder = self
            .encoder
            .take()
            .expect("the copy into the buffer was just recorded");
        self.submit_encoder(encoder, during, || Mapping::request(buffer, bytes, name))
    }
}
