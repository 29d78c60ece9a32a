//! Several devices in one render (`--devices all|0,2,3`): one backend, and so one render
//! session, per device; the image cut into bands of whole rows, handed out one at a time
//! from a shared counter, so a device that is slower simply comes back for fewer. Each
//! band is rendered with [`crate::layered::Session::render_rows`] on one device and copied
//! into its rows of the one output image, so the result is, bit for bit, the image one
//! device of the same backend renders (docs/jobs.md "Several devices in one render").
//! A [`Pool`] keeps each device on its own thread, with its session, across renders.

use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{mpsc, Arc};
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
/// ordinal past them. The CPU is one device, 0, as `strata devices` lists it, and `all`
/// is that one; a list of several opens one more session on the same cores per ordinal
/// (a stand-in for devices, to test the shared queue), numbered from 0 as devices are,
/// so `0,1` is two sessions and an ordinal past the list's length names none.
pub fn resolve(kind: BackendKind, list: &DeviceList) -> Result<Vec<usize>, BackendError> {
    let count = match kind {
        BackendKind::Cpu => match list {
            DeviceList::All => 1,
            DeviceList::Ordinals(v) => v.len().max(1),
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
                let why = match kind {
                    BackendKind::Cpu => "the cpu backend is device 0; a list of several \
                                         opens one session of its cores per ordinal, \
                                         numbered from 0"
                        .to_string(),
                    _ => format!("devices 0..{count}; `strata devices` lists them"),
                };
                return Err(BackendError::Unavailable(
                    name,
                    format!("--devices: there is no device {bad} ({why})"),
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
/// first, [`super::choose_layout`]).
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

/// Renders `scene` once on the devices `labels` names ([`with_pool`] around one
/// [`Pool::render`]).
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
    let scene = Arc::new(scene.clone());
    with_pool(labels, open, |pool| {
        pool.render(&scene, band_rows, rgb8, progress)
    })?
}

/// A band's pixels, as a device renders them.
enum Band {
    Float(Vec<[f32; 3]>),
    Rgb8(Vec<[u8; 3]>),
}

/// One render handed to every worker.
struct Job {
    scene: Arc<GpuScene>,
    band_rows: u32,
    rgb8: bool,
    next: Arc<AtomicU32>,
    failed: Arc<AtomicBool>,
    results: mpsc::Sender<Message>,
}

enum Message {
    /// Band `band`, rendered by worker `worker` (who gets the buffer back to reuse).
    Band {
        worker: usize,
        band: u32,
        pixels: Band,
    },
    /// A worker is through with the job: what it did, or why it stopped.
    Done(Result<Share, DeviceError>),
}

/// The devices of [`with_pool`], each opened once on a thread of its own and kept for
/// every render: a session per device, reused from render to render as by one backend.
pub struct Pool {
    jobs: Vec<mpsc::Sender<Job>>,
    /// Each worker's spare band buffers, sent back after their rows are copied.
    spares: Vec<mpsc::Sender<Band>>,
    /// `describe()` of each opened device.
    pub describe: Vec<String>,
    labels: Vec<String>,
}

/// Opens every device of `labels` with `open(i)` (i its index in `labels`) on a thread of
/// its own, which it never leaves (a CUDA context's graphs are not `Send`), and runs
/// `body` with them; the devices are closed when it returns. An error opening any device
/// is returned, naming it, before `body` runs.
pub fn with_pool<R, F, T>(
    labels: &[String],
    open: F,
    body: impl FnOnce(&mut Pool) -> T,
) -> Result<T, DeviceError>
where
    R: RenderRows,
    F: Fn(usize) -> Result<R, BackendError> + Sync,
{
    std::thread::scope(|s| {
        let (opened_tx, opened_rx) = mpsc::channel::<(usize, Result<String, DeviceError>)>();
        let mut pool = Pool {
            jobs: Vec::new(),
            spares: Vec::new(),
            describe: vec![String::new(); labels.len()],
            labels: labels.to_vec(),
        };
        for (i, label) in labels.iter().enumerate() {
            let (job_tx, job_rx) = mpsc::channel::<Job>();
            let (spare_tx, spare_rx) = mpsc::channel::<Band>();
            pool.jobs.push(job_tx);
            pool.spares.push(spare_tx);
            let (open, opened_tx) = (&open, opened_tx.clone());
            s.spawn(move || {
                let fail = |source| DeviceError {
                    label: label.clone(),
                    source: Box::new(source),
                };
                let mut device = match open(i) {
                    Ok(d) => d,
                    Err(e) => {
                        let _ = opened_tx.send((i, Err(fail(e))));
                        return;
                    }
                };
                let _ = opened_tx.send((i, Ok(device.describe())));
                drop(opened_tx);
                for job in job_rx {
                    let done = work(i, label, &mut device, &job, &spare_rx).map_err(|e| {
                        job.failed.store(true, Ordering::Relaxed);
                        fail(e)
                    });
                    let _ = job.results.send(Message::Done(done));
                }
            });
        }
        drop(opened_tx);
        let mut first_error = None;
        for (i, opened) in opened_rx {
            match opened {
                Ok(d) => pool.describe[i] = d,
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        if let Some(e) = first_error {
            // Dropping the pool's senders ends the workers that did open.
            return Err(e);
        }
        let out = body(&mut pool);
        drop(pool);
        Ok(out)
    })
}

/// One worker's part of `job`: bands from the shared counter until none is left or
/// another worker failed.
fn work<R: RenderRows>(
    worker: usize,
    label: &str,
    device: &mut R,
    job: &Job,
    spares: &mpsc::Receiver<Band>,
) -> Result<Share, BackendError> {
    let (width, height) = (job.scene.params.width, job.scene.params.height);
    let total = bands(height, job.band_rows);
    let mut share = Share {
        label: label.to_string(),
        describe: device.describe(),
        bands: 0,
        rows: 0,
        busy: Duration::ZERO,
    };
    while !job.failed.load(Ordering::Relaxed) {
        let band = job.next.fetch_add(1, Ordering::Relaxed);
        if band >= total {
            break;
        }
        let rows = band * job.band_rows..((band + 1) * job.band_rows).min(height);
        let n = ((rows.end - rows.start) * width) as usize;
        let start = Instant::now();
        // A buffer of an earlier band, else a new one.
        let spare = std::iter::from_fn(|| spares.try_recv().ok())
            .find(|b| matches!(b, Band::Rgb8(_)) == job.rgb8);
        let mut pixels = match spare {
            Some(b) => b,
            None if job.rgb8 => Band::Rgb8(Vec::new()),
            None => Band::Float(Vec::new()),
        };
        let out = match &mut pixels {
            Band::Float(v) => {
                v.resize(n, [0.0; 3]);
                Pixels::Float(v)
            }
            Band::Rgb8(v) => {
                v.resize(n, [0; 3]);
                Pixels::Rgb8(v)
            }
        };
        device.render_rows(&job.scene, rows.clone(), out)?;
        share.busy += start.elapsed();
        share.bands += 1;
        share.rows += rows.end - rows.start;
        let _ = job.results.send(Message::Band {
            worker,
            band,
            pixels,
        });
    }
    Ok(share)
}

impl Pool {
    /// Renders `scene` on every device: bands of `band_rows` rows taken from one shared
    /// queue in image order, each copied into its rows of the image as it comes back; the
    /// 8-bit image when `rgb8`. `progress(done, total)` counts bands. The first error
    /// stops the other devices (each finishes the band it is on) and is returned, naming
    /// the device.
    pub fn render(
        &mut self,
        scene: &Arc<GpuScene>,
        band_rows: u32,
        rgb8: bool,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Rendered, Vec<Share>), DeviceError> {
        let (width, height) = (scene.params.width, scene.params.height);
        let band_rows = band_rows.clamp(1, height.max(1));
        let total = bands(height, band_rows);
        let (results_tx, results_rx) = mpsc::channel();
        let next = Arc::new(AtomicU32::new(0));
        let failed = Arc::new(AtomicBool::new(false));
        for (jobs, label) in self.jobs.iter().zip(&self.labels) {
            let job = Job {
                scene: scene.clone(),
                band_rows,
                rgb8,
                next: next.clone(),
                failed: failed.clone(),
                results: results_tx.clone(),
            };
            jobs.send(job).map_err(|_| DeviceError {
                label: label.clone(),
                source: Box::new(BackendError::Unavailable(
                    "device",
                    "its thread ended".into(),
                )),
            })?;
        }
        drop(results_tx);
        let mut float = (!rgb8).then(Vec::new);
        let mut bytes = rgb8.then(Vec::new);
        let size = (width * height) as usize;
        let (mut done, mut workers_done) = (0, 0);
        let mut shares: Vec<Share> = Vec::new();
        let mut first_error = None;
        for message in results_rx {
            match message {
                Message::Band {
                    worker,
                    band,
                    pixels,
                } => {
                    let at = (band * band_rows * width) as usize;
                    // One band is the whole image: taken as it is, not copied.
                    let pixels = match (pixels, &mut float, &mut bytes) {
                        (Band::Float(v), Some(out), _) if total == 1 => {
                            *out = v;
                            None
                        }
                        (Band::Rgb8(v), _, Some(out)) if total == 1 => {
                            *out = v;
                            None
                        }
                        (Band::Float(v), Some(out), _) => {
                            out.resize(size, [0.0; 3]);
                            out[at..at + v.len()].copy_from_slice(&v);
                            Some(Band::Float(v))
                        }
                        (Band::Rgb8(v), _, Some(out)) => {
                            out.resize(size, [0; 3]);
                            out[at..at + v.len()].copy_from_slice(&v);
                            Some(Band::Rgb8(v))
                        }
                        _ => unreachable!("a band of the asked-for kind"),
                    };
                    if let Some(p) = pixels {
                        let _ = self.spares[worker].send(p);
                    }
                    done += 1;
                    progress(done, total as u64);
                }
                Message::Done(result) => {
                    workers_done += 1;
                    match result {
                        Ok(share) => shares.push(share),
                        Err(e) => {
                            first_error.get_or_insert(e);
                        }
                    }
                    if workers_done == self.jobs.len() {
                        break;
                    }
                }
            }
        }
        if let Some(e) = first_error {
            return Err(e);
        }
        shares.sort_by_key(|s| self.labels.iter().position(|l| *l == s.label));
        let image = match (float, bytes) {
            (Some(pixels), _) => Rendered::Float(Image {
                width,
                height,
                pixels,
            }),
            (_, Some(pixels)) => Rendered::Rgb8(Image8 {
                width,
                height,
                pixels,
            }),
            _ => unreachable!(),
        };
        Ok((image, shares))
    }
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
