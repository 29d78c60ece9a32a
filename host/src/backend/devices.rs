//! Several devices in one render (`--devices all|0,2,3`): one backend, and so one render
//! session, per device; the image cut into bands of whole rows, handed out one at a time
//! from a shared counter, so a device that is slower simply comes back for fewer. Each
//! band is rendered with [`crate::layered::Session::render_rows`] straight into its rows
//! of the one output image, so the result is, bit for bit, the image one device of the
//! same backend renders (docs/jobs.md "Several devices in one render").

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::image_io::{Image, Image8, Rendered};
use crate::layered::Pixels;
use crate::scene::gpu::GpuScene;

use super::{AnyBackend, BackendError, BackendKind, Layout};

/// `--devices`: every device of the backend, or these ordinals.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DeviceList {
    All,
    Ordinals(Vec<usize>),
}

/// clap value parser for `--devices all|0,2,3`.
pub fn parse_devices(s: &str) -> Result<DeviceList, String> {
    if s.trim() == "all" {
        return Ok(DeviceList::All);
    }
    let mut out: Vec<usize> = Vec::new();
    for t in s.split(',') {
        let n = t.trim().parse::<usize>().map_err(|e| {
            format!(
                "{s:?}: {t:?} is not a device ordinal ({e}); give `all` or a list such as 0,2,3"
            )
        })?;
        if out.contains(&n) {
            return Err(format!("{s:?}: device {n} is listed twice"));
        }
        out.push(n);
    }
    Ok(DeviceList::Ordinals(out))
}

/// The ordinals `list` names on `kind`, and the devices there are; an error names any
/// ordinal past them. On the CPU backend each ordinal is one more session on the same
/// cores (a stand-in for a device, to test the shared queue), and `all` is one.
pub fn resolve(kind: BackendKind, list: &DeviceList) -> Result<Vec<usize>, BackendError> {
    let count = match kind {
        BackendKind::Cpu => match list {
            DeviceList::All => 1,
            DeviceList::Ordinals(v) => v.iter().max().map_or(0, |m| m + 1),
        },
        BackendKind::Cuda => cuda_count()?,
        BackendKind::Wgpu => wgpu_count()?,
        BackendKind::Auto => {
            return Err(BackendError::Unavailable(
                "auto",
                "--devices needs --backend cuda, wgpu or cpu (which devices it lists depends \
                 on the backend)"
                    .into(),
            ))
        }
    };
    let name = name(kind);
    match list {
        DeviceList::All if count == 0 => Err(BackendError::Unavailable(
            name,
            "--devices all: no device".into(),
        )),
        DeviceList::All => Ok((0..count).collect()),
        DeviceList::Ordinals(v) => {
            if let Some(&bad) = v.iter().find(|&&n| n >= count) {
                return Err(BackendError::Unavailable(
                    name,
                    format!(
                        "--devices: there is no device {bad} (devices 0..{count}; `strata devices` lists them)"
                    ),
                ));
            }
            Ok(v.clone())
        }
    }
}

fn name(kind: BackendKind) -> &'static str {
    match kind {
        BackendKind::Auto => "auto",
        BackendKind::Cpu => "cpu",
        BackendKind::Cuda => "cuda",
        BackendKind::Wgpu => "wgpu",
    }
}

#[cfg(feature = "cuda")]
fn cuda_count() -> Result<usize, BackendError> {
    Ok(super::cuda::list_devices()?.1.len())
}

#[cfg(not(feature = "cuda"))]
fn cuda_count() -> Result<usize, BackendError> {
    Err(BackendError::Unavailable(
        "cuda",
        "strata was built without the `cuda` feature".into(),
    ))
}

/// wgpu devices: the adapters `strata devices` lists, by their index there.
#[cfg(feature = "wgpu")]
fn wgpu_count() -> Result<usize, BackendError> {
    Ok(strata_wgpu::list_adapters().len())
}

#[cfg(not(feature = "wgpu"))]
fn wgpu_count() -> Result<usize, BackendError> {
    Err(BackendError::Unavailable(
        "wgpu",
        "strata was built without the `wgpu` feature".into(),
    ))
}

/// Opens device `ordinal` of `kind` with `layout` (not auto: resolve it against the scene
/// first, [`Layout::choose`]).
pub fn open(kind: BackendKind, layout: Layout, ordinal: usize) -> Result<AnyBackend, BackendError> {
    match kind {
        BackendKind::Cpu => AnyBackend::open(BackendKind::Cpu, layout),
        BackendKind::Cuda => open_cuda(layout, ordinal),
        BackendKind::Wgpu => open_wgpu(layout, ordinal),
        BackendKind::Auto => resolve(kind, &DeviceList::All).map(|_| unreachable!()),
    }
}

/// `cuda[1]`: the backend and the ordinal as `strata devices` names them.
pub fn label(kind: BackendKind, ordinal: usize) -> String {
    format!("{}[{ordinal}]", name(kind))
}

#[cfg(feature = "cuda")]
fn open_cuda(layout: Layout, ordinal: usize) -> Result<AnyBackend, BackendError> {
    let opts = super::cuda::CudaOptions {
        device: ordinal,
        ..super::cuda::CudaOptions::from_env()
    };
    let backend = super::cuda::CudaBackend::open(layout, opts)?;
    Ok(AnyBackend::Cuda(Box::new(super::Served::new(backend))))
}

#[cfg(not(feature = "cuda"))]
fn open_cuda(layout: Layout, _ordinal: usize) -> Result<AnyBackend, BackendError> {
    AnyBackend::open_cuda(layout)
}

#[cfg(feature = "wgpu")]
fn open_wgpu(layout: Layout, index: usize) -> Result<AnyBackend, BackendError> {
    let mut options = super::wgpu::WgpuBackend::options(layout);
    options.adapter.index = Some(index);
    Ok(AnyBackend::Wgpu(super::Served::new(
        super::wgpu::WgpuBackend::open(&options)?,
    )))
}

#[cfg(not(feature = "wgpu"))]
fn open_wgpu(layout: Layout, _index: usize) -> Result<AnyBackend, BackendError> {
    AnyBackend::open_wgpu(layout, false)
}

/// What one device did in a render.
#[derive(Clone, Debug)]
pub struct Share {
    pub label: String,
    /// The opened backend's own description.
    pub describe: String,
    pub bands: u32,
    pub rows: u32,
    /// Wall time spent rendering its bands.
    pub busy: Duration,
}

/// A device failed: which one, and why.
#[derive(Debug, thiserror::Error)]
#[error("{label}: {source}")]
pub struct DeviceError {
    pub label: String,
    #[source]
    pub source: Box<BackendError>,
}

/// Bands of `band_rows` rows (the last one shorter) of an image `height` rows high.
pub fn bands(height: u32, band_rows: u32) -> u32 {
    height.div_ceil(band_rows.max(1))
}

/// The default band height for `devices` devices: the image in about 8 bands per device,
/// enough for a slower device to hand the rest to the others; one device renders the
/// image whole (a GPU backend then replays its recorded frame).
pub fn default_band_rows(height: u32, devices: usize) -> u32 {
    if devices <= 1 {
        height
    } else {
        height.div_ceil(8 * devices as u32).max(1)
    }
}

/// Anything that renders rows of a scene: an [`AnyBackend`] (what `--devices` opens), or a
/// test's stand-in.
pub trait RenderRows {
    fn describe(&self) -> String;
    fn render_rows(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        out: Pixels<'_>,
    ) -> Result<(), BackendError>;
}

impl RenderRows for AnyBackend {
    fn describe(&self) -> String {
        AnyBackend::describe(self)
    }

    fn render_rows(
        &mut self,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        out: Pixels<'_>,
    ) -> Result<(), BackendError> {
        self.render_into(scene, rows, out, &|_, _| {}).map(|_| ())
    }
}

/// Renders `scene` on the devices `labels` names, each opened by `open(i)` (i its index in
/// `labels`) on a thread of its own, which it never leaves (a CUDA context's graphs are not
/// `Send`), with a session of its own: bands of `band_rows` rows taken from one shared
/// queue in image order; the 8-bit image when `rgb8`. `progress(done, total)` counts
/// bands. The first error, opening or rendering, stops the others (each finishes the band
/// it is on) and is returned, naming the device.
pub fn render<R, F>(
    labels: &[String],
    open: F,
    scene: &GpuScene,
    band_rows: u32,
    rgb8: bool,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Rendered, Vec<Share>), DeviceError>
where
    R: RenderRows,
    F: Fn(usize) -> Result<R, BackendError> + Sync,
{
    let (width, height) = (scene.params.width, scene.params.height);
    let band_rows = band_rows.clamp(1, height.max(1));
    let total = bands(height, band_rows);
    let run = (band_rows * width) as usize;
    let mut float = (!rgb8).then(|| Image::new(width, height));
    let mut bytes = rgb8.then(|| Image8::new(width, height));
    // Each band's rows of the output, taken by whichever device takes the band.
    let slots: Vec<Mutex<Option<Pixels<'_>>>> = match (&mut float, &mut bytes) {
        (Some(img), _) => img
            .pixels
            .chunks_mut(run)
            .map(|c| Mutex::new(Some(Pixels::Float(c))))
            .collect(),
        (_, Some(img)) => img
            .pixels
            .chunks_mut(run)
            .map(|c| Mutex::new(Some(Pixels::Rgb8(c))))
            .collect(),
        _ => unreachable!(),
    };
    let next = AtomicU32::new(0);
    let done = AtomicU32::new(0);
    let failed = AtomicBool::new(false);
    let results: Vec<Result<Share, DeviceError>> = std::thread::scope(|s| {
        let handles: Vec<_> = labels
            .iter()
            .enumerate()
            .map(|(i, label)| {
                let (slots, next, done, failed, open) = (&slots, &next, &done, &failed, &open);
                s.spawn(move || {
                    let fail = |source| {
                        failed.store(true, Ordering::Relaxed);
                        DeviceError {
                            label: label.clone(),
                            source: Box::new(source),
                        }
                    };
                    let mut device = open(i).map_err(fail)?;
                    let mut share = Share {
                        label: label.clone(),
                        describe: device.describe(),
                        bands: 0,
                        rows: 0,
                        busy: Duration::ZERO,
                    };
                    while !failed.load(Ordering::Relaxed) {
                        let band = next.fetch_add(1, Ordering::Relaxed);
                        if band >= total {
                            break;
                        }
                        let rows = band * band_rows..((band + 1) * band_rows).min(height);
                        let out = slots[band as usize]
                            .lock()
                            .expect("a band's slot")
                            .take()
                            .expect("each band is taken once");
                        let start = Instant::now();
                        device.render_rows(scene, rows.clone(), out).map_err(fail)?;
                        share.busy += start.elapsed();
                        share.bands += 1;
                        share.rows += rows.end - rows.start;
                        let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                        progress(d as u64, total as u64);
                    }
                    Ok(share)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a device thread panicked"))
            .collect()
    });
    drop(slots);
    let shares = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let image = match (float, bytes) {
        (Some(img), _) => Rendered::Float(img),
        (_, Some(img)) => Rendered::Rgb8(img),
        _ => unreachable!(),
    };
    Ok((image, shares))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn device_lists() {
        assert_eq!(parse_devices("all"), Ok(DeviceList::All));
        assert_eq!(
            parse_devices("0,2,3"),
            Ok(DeviceList::Ordinals(vec![0, 2, 3]))
        );
        assert_eq!(parse_devices("1"), Ok(DeviceList::Ordinals(vec![1])));
        for bad in ["", "0,,1", "-1", "a", "0,0", "gpu0"] {
            assert!(parse_devices(bad).is_err(), "{bad}");
        }
        let cpu = |l| resolve(BackendKind::Cpu, &l).map_err(|e| e.to_string());
        assert_eq!(cpu(DeviceList::All), Ok(vec![0]));
        assert_eq!(cpu(DeviceList::Ordinals(vec![0, 2])), Ok(vec![0, 2]));
        assert!(resolve(BackendKind::Auto, &DeviceList::All)
            .unwrap_err()
            .to_string()
            .contains("--devices needs --backend"));
    }

    #[test]
    fn bands_cover_the_image() {
        assert_eq!(bands(120, 7), 18);
        assert_eq!(bands(120, 120), 1);
        assert_eq!(bands(1, 5), 1);
        assert_eq!(default_band_rows(120, 1), 120);
        assert_eq!(default_band_rows(120, 2), 8);
        assert_eq!(default_band_rows(3, 4), 1);
    }
}
