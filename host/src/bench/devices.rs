//! The timed renders of a `--devices` row: every device opened once in a
//! [`crate::backend::devices::Pool`], then the warm-up and timed renders through it, as
//! `render --devices` renders one.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::backend::devices::{self, parse_devices};
use crate::backend::{BackendKind, Layout};
use crate::image_io::{Image, Rendered};
use crate::scene::gpu::GpuScene;

use super::Config;

/// What a `--devices` row's renders gave: the wall time of each timed render, the last
/// image (as floats) and the devices' descriptions.
pub struct Timed {
    pub wall: Vec<Duration>,
    pub last: Option<Image>,
    pub describe: Vec<String>,
}

/// Opens the devices of `config` (`config.devices` set) on `kind` with `layout` and
/// renders `gpu` `warmup + renders` times, calling `rendered()` after each.
pub fn time(
    config: &Config,
    kind: BackendKind,
    layout: Layout,
    gpu: &GpuScene,
    warmup: usize,
    renders: usize,
    rendered: &mut dyn FnMut(),
) -> anyhow::Result<Timed> {
    let list = config.devices.as_deref().unwrap_or("all");
    let list = parse_devices(list).map_err(anyhow::Error::msg)?;
    let ordinals = devices::resolve(kind, &list)?;
    let labels: Vec<String> = ordinals.iter().map(|&n| devices::label(kind, n)).collect();
    let height = gpu.params.height;
    let band_rows = config
        .band_rows
        .unwrap_or_else(|| devices::default_band_rows(height, ordinals.len()));
    let pipeline = config.pipeline_kind();
    let compact = config.compact_kind();
    let open = |i: usize| {
        let mut b = devices::open(kind, layout, ordinals[i])?;
        b.set_pipeline(pipeline)?;
        b.set_compact(compact);
        Ok(b)
    };
    let rgb8 = config.output == "rgb8";
    let scene = Arc::new(gpu.clone());
    let mut wall = Vec::with_capacity(renders);
    let mut last = None;
    let describe = devices::with_pool(&labels, open, |pool| -> anyhow::Result<Vec<String>> {
        for i in 0..warmup + renders {
            let t = Instant::now();
            let (image, _) = pool.render(&scene, band_rows, rgb8, &|_, _| {})?;
            let elapsed = t.elapsed();
            if i >= warmup {
                wall.push(elapsed);
            }
            last = Some(match image {
                Rendered::Float(image) => image,
                Rendered::Rgb8(image) => image.to_float(),
            });
            rendered();
        }
        Ok(pool.describe.clone())
    })
    .context("opening the devices")??;
    Ok(Timed {
        wall,
        last,
        describe,
    })
}
