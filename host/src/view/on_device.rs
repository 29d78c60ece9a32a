//! The wgpu backend's frames on the presenting device: written into the frame texture
//! with nothing read back, they must be the bytes the read-back path gives (the bytes
//! `strata render` writes, which host/tests/cli_view.rs checks of `--frames 1 --record`).
//! The texture is read back here only, to compare.

use clap::Parser;
use strata::backend::{AnyBackend, BackendKind, Layout, WgpuDevice};
use strata::image_io::Image8;

use super::render::Viewer;
use crate::cli::render::{planned_scene, Layered};
use crate::cli::view::ViewArgs;

#[derive(Parser)]
struct Args {
    #[command(flatten)]
    view: ViewArgs,
}

/// A device opened as the window opens its own (no surface here).
fn device() -> WgpuDevice {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))
        .expect("a wgpu adapter (lavapipe on a machine without a GPU)");
    let descriptor = strata_wgpu::device_descriptor(&adapter, true);
    let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).unwrap();
    WgpuDevice {
        adapter,
        device,
        queue,
    }
}

/// A frame texture as the window makes them, and COPY_SRC to read it back.
fn texture(d: &WgpuDevice, w: u32, h: u32) -> wgpu::Texture {
    d.device
        .create_texture(&super::present::frame_texture_descriptor(
            w,
            h,
            wgpu::TextureUsages::COPY_SRC,
        ))
}

/// The texture's rgb, row-major; its alpha must be 255 throughout.
fn read(d: &WgpuDevice, t: &wgpu::Texture) -> Vec<[u8; 3]> {
    let (w, h) = (t.width(), t.height());
    let row =
        (4 * w).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = d.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback"),
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = d.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        t.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        t.size(),
    );
    d.queue.submit([encoder.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    d.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let bytes = buffer.slice(..).get_mapped_range().unwrap();
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let at = (y * row + 4 * x) as usize;
            assert_eq!(bytes[at + 3], 255, "alpha at ({x}, {y})");
            out.push([bytes[at], bytes[at + 1], bytes[at + 2]]);
        }
    }
    out
}

fn distinct(pixels: &[[u8; 3]]) -> usize {
    pixels
        .iter()
        .collect::<std::collections::HashSet<_>>()
        .len()
}

#[test]
fn the_viewers_wgpu_frame_in_its_texture_is_the_read_back_frame() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/paper51.toml");
    let args = Args::parse_from(["t", root, "--backend", "wgpu", "--size", "64x48"]);
    let mut v = Viewer::open(&args.view).unwrap();
    let d = device();
    v.present_on(d.clone()).unwrap();
    let t = texture(&d, 64, 48);
    let (_, on_device) = v.render_to(&t).unwrap();
    assert!(
        on_device,
        "the wgpu backend on the window's device renders into the texture"
    );
    let shown = read(&d, &t);
    v.render().unwrap();
    assert_eq!(v.image.pixels.len(), shown.len());
    assert!(
        distinct(&shown) > 10,
        "a frame of the scene, not a flat texture"
    );
    assert!(
        v.image.pixels == shown,
        "the texture holds the read-back frame's bytes"
    );
    // A moved camera: the texture follows it, and still equals the read-back frame.
    v.set_camera(super::controls::orbit(v.camera, 0.3, 0.1));
    v.render_to(&t).unwrap();
    let moved = read(&d, &t);
    assert!(moved != shown, "the orbit changed the frame in the texture");
    v.render().unwrap();
    assert!(v.image.pixels == moved);
}

#[test]
fn tiles_land_at_their_place_in_the_texture() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/mirrors.toml");
    let mut scene = strata::scene::load(std::path::Path::new(root)).unwrap();
    (scene.width, scene.height) = (45, 31);
    let gpu = planned_scene(&scene, scene.max_bounces, &Layered::default());
    let d = device();
    let options = strata_wgpu::Options {
        layout: Layout::Naive,
        // Tiles of a few rows each: every tile's place in the texture counts.
        max_tile_pixels: Some(200),
        ..strata_wgpu::Options::default()
    };
    let mut on = AnyBackend::open_wgpu_on_with(&d, &options).unwrap();
    let t = texture(&d, 45, 31);
    assert!(on.set_wgpu_target(Some(&t)).unwrap());
    let mut untouched = Image8::new(45, 31);
    on.render_rgb8_reusing(&gpu, &mut untouched, &|_, _| {})
        .unwrap();
    assert!(
        untouched.pixels.iter().all(|p| *p == [0, 0, 0]),
        "nothing read back into the host's image"
    );
    let shown = read(&d, &t);
    let mut own = AnyBackend::open(BackendKind::Wgpu, Layout::Naive).unwrap();
    let (expected, _) = own.render_rgb8_timed(&gpu).unwrap();
    assert!(distinct(&shown) > 10);
    assert!(
        expected.pixels == shown,
        "the tiled frame in the texture is the render's bytes"
    );
}
