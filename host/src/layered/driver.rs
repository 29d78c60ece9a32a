//! The host loop of Algorithm 3: per bounce intersect, shadows, lighting (a layer pushed on
//! the host-side stack) and reflect; then the stack unwound with lerp, last bounce first.
//! Images larger than the device allows are rendered tile by tile.

use std::time::{Duration, Instant};

use strata_kernels::Params;

use crate::backend::Backend;
use crate::image_io::Image;
use crate::scene::gpu::GpuScene;

/// The tiles (x, y, width, height) of a width x height image with at most `max_pixels`
/// pixels each: whole rows when one row fits, else pieces of a row.
pub fn tiles(width: u32, height: u32, max_pixels: u64) -> Vec<(u32, u32, u32, u32)> {
    let max_pixels = max_pixels.max(1);
    let mut out = Vec::new();
    if max_pixels >= width as u64 {
        let rows = (max_pixels / width as u64).min(height as u64) as u32;
        let mut y = 0;
        while y < height {
            let h = rows.min(height - y);
            out.push((0, y, width, h));
            y += h;
        }
    } else {
        let w = max_pixels as u32;
        for y in 0..height {
            let mut x = 0;
            while x < width {
                let tw = w.min(width - x);
                out.push((x, y, tw, 1));
                x += tw;
            }
        }
    }
    out
}

/// Host wall-clock time of a render's phases: where the time between the backend's own
/// device figure and the whole call goes (`strata bench` prints it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HostTimes {
    /// Planning, the scene upload and allocating the frame and the layer stack.
    pub setup: Duration,
    /// Issuing every stage of every tile (all the work, on the CPU backend).
    pub launch: Duration,
    /// Reading each tile's image back into the output image, waiting for the device.
    pub read: Duration,
    /// Freeing the frame and the stack.
    pub teardown: Duration,
}

impl HostTimes {
    pub fn phases(&self) -> [(&'static str, Duration); 4] {
        [
            ("setup", self.setup),
            ("launch", self.launch),
            ("read", self.read),
            ("teardown", self.teardown),
        ]
    }
}

/// Renders `scene` with Algorithm 3 on `backend`.
pub fn render<B: Backend>(backend: &mut B, scene: &GpuScene) -> Result<Image, B::Error> {
    render_timed(backend, scene).map(|(image, _)| image)
}

/// [`render`], with the host time of each phase.
pub fn render_timed<B: Backend>(
    backend: &mut B,
    scene: &GpuScene,
) -> Result<(Image, HostTimes), B::Error> {
    render_progress(backend, scene, &|_, _| {})
}

/// [`render_timed`], calling `progress(done, total)` after each bounce of each tile and
/// after each tile's unwind and read-back (`total` steps in all). A GPU backend's bounces
/// are counted when issued; its read-back waits for them.
pub fn render_progress<B: Backend>(
    backend: &mut B,
    scene: &GpuScene,
    progress: &dyn Fn(u64, u64),
) -> Result<(Image, HostTimes), B::Error> {
    let mut times = HostTimes::default();
    let mut clock = Instant::now();
    let mut lap = |slot: &mut Duration| {
        let now = Instant::now();
        *slot += now - clock;
        clock = now;
    };
    let p = scene.params;
    let layers = scene.traced_layers();
    let total = p.width as u64 * p.height as u64;
    let tile_pixels = backend.max_tile_pixels(scene, layers)?.min(total);

    let mut frame = backend.begin(scene, tile_pixels)?;
    // The stack: one layer per bounce, allocated once and reused by every tile.
    let mut stack = Vec::with_capacity(layers as usize);
    for _ in 0..layers {
        stack.push(backend.new_layer(&frame)?);
    }
    let mut image = backend.new_layer(&frame)?;
    let mut out = Image::new(p.width, p.height);
    lap(&mut times.setup);

    let plan = tiles(p.width, p.height, tile_pixels);
    let steps = plan.len() as u64 * (layers as u64 + 1);
    let mut done = 0;
    for (x, y, w, h) in plan {
        let params = Params {
            tile_x: x,
            tile_y: y,
            tile_width: w,
            tile_height: h,
            ..p
        };
        backend.set_tile(&mut frame, &params)?;
        backend.camera(&mut frame)?;
        for (bounce, layer) in stack.iter_mut().enumerate() {
            backend.intersect(&mut frame)?;
            // A scene without lights has nothing to shadow: lighting then sees no lights.
            if p.num_lights > 0 {
                backend.shadows(&mut frame)?;
            }
            backend.lighting(&mut frame, layer)?;
            if bounce + 1 < layers as usize {
                backend.reflect(&mut frame)?;
            }
            done += 1;
            progress(done, steps);
        }
        backend.clear(&mut frame, &mut image)?;
        for layer in stack.iter().rev() {
            backend.lerp(&mut frame, &mut image, layer)?;
        }
        lap(&mut times.launch);
        // A tile is whole rows or a piece of one row, so it is one run of the image.
        let start = (y * p.width + x) as usize;
        let n = (w * h) as usize;
        backend.read(&mut frame, &image, &mut out.pixels[start..start + n])?;
        lap(&mut times.read);
        done += 1;
        progress(done, steps);
    }
    drop((stack, image, frame));
    lap(&mut times.teardown);
    Ok((out, times))
}

#[cfg(test)]
mod tests {
    use super::tiles;

    /// Every pixel in exactly one tile, tiles in image order (each one run of the image,
    /// which the read-back relies on), none over the limit.
    fn check(width: u32, height: u32, max: u64) {
        let mut next = 0u64;
        for (x, y, w, h) in tiles(width, height, max) {
            assert!(w as u64 * h as u64 <= max.max(1), "{w}x{h} over {max}");
            assert!(
                (x == 0 && w == width) || h == 1,
                "tile ({x},{y},{w},{h}) is not one run"
            );
            assert_eq!(
                y as u64 * width as u64 + x as u64,
                next,
                "gap or overlap at ({x},{y})"
            );
            next += w as u64 * h as u64;
        }
        assert_eq!(next, width as u64 * height as u64);
    }

    #[test]
    fn tiles_cover_the_image_once() {
        for (w, h, max) in [
            (512, 512, 512 * 512),
            (512, 512, 1000),
            (37, 23, 37),
            (37, 23, 36),
            (37, 23, 5),
            (1, 1, 1),
            (100, 3, 0),
            (7, 5, 1 << 40),
        ] {
            check(w, h, max);
        }
    }
}
