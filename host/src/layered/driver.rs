//! The host loop of Algorithm 3: per bounce intersect, shadows, lighting (a layer pushed on
//! the host-side stack) and reflect; then the stack unwound with lerp, last bounce first.
//! Images larger than the device allows are rendered tile by tile.

use std::time::{Duration, Instant};

use strata_kernels::Params;

use crate::backend::{choose_compact, Accumulate, Backend, BackendKind, Compact, Pipeline, Stage};
use crate::image_io::Image;
use crate::plan::Features;
use crate::scene::gpu::GpuScene;

/// The tiles (x, y, width, height) of a width x height image with at most `max_pixels`
/// pixels each: whole rows when one row fits, else pieces of a row.
pub fn tiles(width: u32, height: u32, max_pixels: u64) -> Vec<(u32, u32, u32, u32)> {
    let mut out = Vec::new();
    let (mut x, mut y) = (0, 0);
    while y < height {
        let (tx, ty, w, h) = next_tile(width, x, y, height, max_pixels.max(1));
        out.push((tx, ty, w, h));
        (x, y) = if tx + w == width {
            (0, ty + h)
        } else {
            (tx + w, ty)
        };
    }
    out
}

/// The tile that starts at (x, y) of an image `width` wide, rows up to `rows_end`, of at
/// most `max_pixels` pixels (at least 1): whole rows from a row's start where one fits,
/// else a piece of that row. [`tiles`] is these in turn; the tree's bands take them as the
/// band size shrinks.
pub(super) fn next_tile(
    width: u32,
    x: u32,
    y: u32,
    rows_end: u32,
    max_pixels: u64,
) -> (u32, u32, u32, u32) {
    if x == 0 && max_pixels >= width as u64 {
        let rows = (max_pixels / width as u64).min((rows_end - y) as u64) as u32;
        (0, y, width, rows)
    } else {
        (x, y, max_pixels.min((width - x) as u64) as u32, 1)
    }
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

/// Where a frame's pixels go: linear floats (for float output and error measurement), or
/// the 8-bit image, which the GPU backends quantise on the device so that a quarter of the
/// bytes come back.
pub enum Pixels<'a> {
    Float(&'a mut [[f32; 3]]),
    Rgb8(&'a mut [[u8; 3]]),
}

/// How a session launches and composites the bounces: `--pipeline`, `--compact` and
/// `--accumulate`, as asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Launch {
    pub pipeline: Pipeline,
    pub compact: Compact,
    pub accumulate: Accumulate,
}

impl Launch {
    /// `pipeline`, every pixel traced at every bounce, composited as it is by default:
    /// the layer stack, forward for mega.
    pub fn of(pipeline: Pipeline) -> Launch {
        let accumulate = match pipeline {
            Pipeline::Mega => Accumulate::Forward,
            _ => Accumulate::Stack,
        };
        Launch {
            pipeline,
            compact: Compact::Off,
            accumulate,
        }
    }
}

impl Default for Launch {
    fn default() -> Self {
        Launch::of(Pipeline::Split)
    }
}

/// What a session's buffers are sized for: a scene of another shape needs a new session,
/// one of the same shape (a moved camera, other colours) only a new upload.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Shape {
    width: u32,
    height: u32,
    layers: u32,
    spheres: usize,
    lights: usize,
    pipeline: Pipeline,
    compact: Compact,
    /// As asked (`auto` included): a session opened for auto serves auto again.
    accumulate: Accumulate,
    /// The kernels a backend chose for the session are those of these features, and of
    /// this sphere test (`Params::intersect`, `Params::test_precision`).
    features: Features,
    intersect: u32,
    precision: u32,
    /// Some sphere transmits: the session traces a tree (tree.rs).
    glass: bool,
}

impl Shape {
    fn of(scene: &GpuScene, launch: Launch) -> Shape {
        let Launch {
            pipeline,
            compact,
            accumulate,
        } = launch;
        Shape {
            width: scene.params.width,
            height: scene.params.height,
            layers: scene.traced_layers(),
            spheres: scene.spheres.len(),
            lights: scene.lights.len(),
            pipeline,
            compact,
            accumulate,
            features: scene.features(),
            intersect: scene.params.intersect,
            precision: scene.params.test_precision,
            glass: scene.glass(),
        }
    }

    /// The work lists of compaction over `layers` layers: one per bounce after the
    /// first (the first runs over every pixel).
    fn lists(compact: Compact, layers: u32) -> usize {
        match compact {
            Compact::On => layers.saturating_sub(1) as usize,
            Compact::Off | Compact::Auto => 0,
        }
    }

    /// What the tile plan sizes per pixel, in layers: the stack, and the work lists at a
    /// quarter of a layer each (a 4-byte pixel index against a 16-byte texel), rounded up.
    fn planned_layers(&self, compact: Compact) -> u32 {
        if self.glass {
            return tree_planned_layers(self.layers);
        }
        self.layers + (Shape::lists(compact, self.layers) as u32).div_ceil(4)
    }
}

/// A tree session's own buffers (a scene with glass, tree.rs): one layer of nodes per
/// depth, and the band size.
pub(super) struct Tree<B: Backend> {
    pub(super) nodes: Vec<B::Layer>,
    /// Pixels per band: the tile, halved each time a depth's queue outgrew the frame.
    pub(super) band: u64,
    /// Rays traced at each depth by the last render (every band's).
    pub(super) rays: Vec<u64>,
}

/// Queue entries a tree session's frame holds per image pixel, where memory allows: the
/// rays of every depth of most scenes' trees fit the whole image's band (glass scenes
/// trace one to two rays a pixel per depth), and a band is halved only past it.
const QUEUE_PER_PIXEL: u64 = 8;

/// Layers' worth of memory a tree session plans per queue entry beside its `depths`
/// layers of local colours: a node layer per depth, the spawned queue (a ray is two
/// texels) and the chunk counts (rounded up to a layer).
fn tree_planned_layers(depths: u32) -> u32 {
    2 * depths + 3
}

/// What a session opened for a scene takes for `--accumulate` and `--compact`, `auto`
/// resolved, each with why where `auto` chose it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolved {
    pub accumulate: (Accumulate, Option<String>),
    pub compact: (Compact, Option<String>),
}

/// The `auto`s of `launch` for `scene` on `backend`. `--pipeline mega` composites
/// forward whatever is asked (the CLI refuses mega with stack before); `--accumulate
/// auto` takes forward when the stack's tile plan would split the image, else the stack
/// (the work lists of `--compact auto` are not counted: compaction never pushes the stack
/// out). Forward accumulation traces every pixel at every bounce, so compaction applies
/// to the stack only (the CLI refuses `on` with anything else; `auto` is off there).
/// `--compact auto` follows [`choose_compact`] for the tile the stack and its work lists
/// get, and stays off where the lists would split the image into more tiles than the
/// stack alone (the measured gains are of whole tiles).
pub fn resolve<B: Backend>(backend: &B, scene: &GpuScene, launch: Launch) -> Resolved {
    let shape = Shape::of(scene, launch);
    if shape.glass {
        // The tree keeps a stack of its depths' queues, traced whole (tree.rs).
        return Resolved {
            accumulate: (
                Accumulate::Stack,
                Some("a scene with glass unwinds the tree's stack".to_string()),
            ),
            compact: (
                Compact::Off,
                Some("the tree's queues hold the live rays alone".to_string()),
            ),
        };
    }
    let total = shape.width as u64 * shape.height as u64;
    let counted = match launch.compact {
        Compact::On => Compact::On,
        Compact::Off | Compact::Auto => Compact::Off,
    };
    let accumulate = match (launch.pipeline, launch.accumulate) {
        (Pipeline::Mega, _) => (Accumulate::Forward, None),
        (_, Accumulate::Auto) => {
            let layers = shape.layers;
            match backend.max_tile_pixels(scene, shape.planned_layers(counted)) {
                Ok(tile) if tile >= total => (
                    Accumulate::Stack,
                    Some(format!(
                        "the stack of {} fits",
                        crate::words::plural(layers as usize, "layer")
                    )),
                ),
                Ok(tile) => (
                    Accumulate::Forward,
                    Some(format!(
                        "the stack of {} would split the image into tiles of {tile} pixels",
                        crate::words::plural(layers as usize, "layer")
                    )),
                ),
                Err(_) => (
                    Accumulate::Forward,
                    Some(format!(
                        "the stack of {} does not fit at all",
                        crate::words::plural(layers as usize, "layer")
                    )),
                ),
            }
        }
        (_, a) => (a, None),
    };
    let compact = match launch.compact {
        Compact::Auto if accumulate.0 == Accumulate::Forward => (
            Compact::Off,
            Some("forward accumulation traces every pixel".to_string()),
        ),
        Compact::Auto => {
            let tile = |compact| {
                backend
                    .max_tile_pixels(scene, shape.planned_layers(compact))
                    .map(|t| t.min(total))
            };
            match (tile(Compact::Off), tile(Compact::On)) {
                (Ok(off), Ok(on)) if on >= off => {
                    let (c, why) = choose_compact(B::KIND, on, shape.layers);
                    (c, Some(why))
                }
                _ => (
                    Compact::Off,
                    Some("the work lists would split the image into more tiles".to_string()),
                ),
            }
        }
        c => (c, None),
    };
    Resolved {
        accumulate,
        compact,
    }
}

/// A render session, the buffers of a render owned by one long-lived object: the tile
/// plan, the scene upload, the per-pixel buffers and the layer stack are made once, and
/// every [`Session::render`] reuses them. A scene of the same shape is re-uploaded in
/// place when it changed; only a new shape needs a new session.
pub struct Session<B: Backend> {
    shape: Shape,
    pub(super) tile_pixels: u64,
    /// The scene on the device now, to skip uploading it again.
    uploaded: GpuScene,
    pub(super) frame: B::Frame,
    /// How the bounces are composited (stack or forward, `auto` resolved).
    accumulate: Accumulate,
    /// Why `auto` chose `accumulate`.
    reason: Option<String>,
    /// Whether the bounces after the first trace the live rays only (`auto` resolved).
    compact: Compact,
    /// Why `auto` chose `compact`.
    compact_reason: Option<String>,
    /// One layer per bounce (the stack, or the tree's depths); one scratch layer reused by
    /// every bounce (forward); none (mega).
    pub(super) stack: Vec<B::Layer>,
    /// The image being unwound.
    pub(super) image: B::Layer,
    /// A scene with glass: the tree's nodes and bands (tree.rs).
    pub(super) tree: Option<Tree<B>>,
}

impl<B: Backend> Session<B> {
    /// Plans the tiles, uploads `scene` and allocates the frame and the layer stack (or,
    /// composited forward, one scratch layer), for bounces launched as `launch` says.
    /// `--compact on` traces only the live rays after the first bounce (the frame then
    /// holds one work list per later bounce). The `auto`s are resolved by [`resolve`].
    pub fn open(backend: &mut B, scene: &GpuScene, launch: Launch) -> Result<Self, B::Error> {
        let shape = Shape::of(scene, launch);
        let total = shape.width as u64 * shape.height as u64;
        let Resolved {
            accumulate: (chosen, reason),
            compact: (compact, compact_reason),
        } = resolve(backend, scene, launch);
        let pipeline = launch.pipeline;
        // Forward keeps one scratch layer for every bounce; mega none; the tree (any
        // pipeline asked: the CLI refuses the others for glass) the stack and its nodes.
        let (layers, planned, lists) = match (pipeline, chosen) {
            _ if shape.glass => (shape.layers, shape.planned_layers(compact), 0),
            (Pipeline::Mega, _) => (0, 0, 0),
            (_, Accumulate::Forward) => (1, 1, 0),
            _ => (
                shape.layers,
                shape.planned_layers(compact),
                Shape::lists(compact, shape.layers),
            ),
        };
        // A tree's queues outgrow the image: its frame holds several times the pixels
        // where memory allows (bands take the rest, tree.rs).
        let wanted = match shape.glass {
            true => total.saturating_mul(QUEUE_PER_PIXEL),
            false => total,
        };
        let tile_pixels = backend.max_tile_pixels(scene, planned)?.min(wanted);
        let mut frame = backend.begin(scene, tile_pixels)?;
        if lists > 0 {
            backend.open_lists(&mut frame, lists)?;
        }
        let mut stack = Vec::with_capacity(layers as usize);
        for _ in 0..layers {
            stack.push(backend.new_layer(&frame)?);
        }
        let image = backend.new_layer(&frame)?;
        let tree = match shape.glass {
            false => None,
            true => {
                backend.open_tree(&mut frame)?;
                let nodes = (0..layers)
                    .map(|_| backend.new_layer(&frame))
                    .collect::<Result<_, _>>()?;
                Some(Tree {
                    nodes,
                    band: tile_pixels,
                    rays: Vec::new(),
                })
            }
        };
        Ok(Session {
            shape,
            tile_pixels,
            uploaded: scene.clone(),
            frame,
            accumulate: chosen,
            reason,
            compact,
            compact_reason,
            stack,
            image,
            tree,
        })
    }

    /// Whether this session's buffers serve `scene` launched as `launch` says (as asked:
    /// `auto` is served by a session opened for auto).
    pub fn fits(&self, scene: &GpuScene, launch: Launch) -> bool {
        self.shape == Shape::of(scene, launch)
    }

    /// How this session composites the bounces: stack or forward.
    pub fn accumulate(&self) -> Accumulate {
        self.accumulate
    }

    /// Why `--accumulate auto` chose [`Session::accumulate`]; None where it was asked.
    pub fn accumulate_reason(&self) -> Option<&str> {
        self.reason.as_deref()
    }

    /// Whether this session traces only the live rays: on or off.
    pub fn compact(&self) -> Compact {
        self.compact
    }

    /// Why `--compact auto` chose [`Session::compact`]; None where it was asked.
    pub fn compact_reason(&self) -> Option<&str> {
        self.compact_reason.as_deref()
    }

    /// A scene with glass: the rays the last render traced at each depth of its tree.
    pub fn tree_rays(&self) -> Option<&[u64]> {
        self.tree.as_ref().map(|t| t.rays.as_slice())
    }

    /// The pixels of one tile (the whole image when it fits).
    pub fn tile_pixels(&self) -> u64 {
        self.tile_pixels
    }

    /// Bytes the session's frame, layers and image hold, as the backend counts them
    /// (None where it does not).
    pub fn allocated_bytes(&self, backend: &B) -> Option<u64> {
        let mut bytes = backend.frame_bytes(&self.frame)?;
        let nodes = self.tree.iter().flat_map(|t| &t.nodes);
        for layer in self
            .stack
            .iter()
            .chain(std::iter::once(&self.image))
            .chain(nodes)
        {
            bytes += backend.layer_bytes(layer)?;
        }
        Some(bytes)
    }

    /// Renders `scene` (of the session's shape, see [`Session::fits`]) into `out`,
    /// width x height pixels; returns the host time of the launch and read phases.
    /// `progress(done, total)` counts each tile's bounces (one step each) and its
    /// read-back (one step), as they finish: the CPU's bounce by bounce, a GPU backend's
    /// at the read-back that waits for them.
    pub fn render(
        &mut self,
        backend: &mut B,
        scene: &GpuScene,
        out: Pixels<'_>,
        progress: &dyn Fn(u64, u64),
    ) -> Result<HostTimes, B::Error> {
        let rows = 0..scene.params.height;
        self.render_rows(backend, scene, rows, out, progress)
    }

    /// [`Session::render`] of the band `rows` of the image only, into `out` (width x
    /// rows.len() pixels). The camera is computed per pixel from the whole image's size,
    /// so the band's pixels are those rows of a whole render, bit for bit (`--tile`).
    pub fn render_rows(
        &mut self,
        backend: &mut B,
        scene: &GpuScene,
        rows: std::ops::Range<u32>,
        mut out: Pixels<'_>,
        progress: &dyn Fn(u64, u64),
    ) -> Result<HostTimes, B::Error> {
        assert!(
            rows.start <= rows.end && rows.end <= scene.params.height,
            "rows {rows:?} outside the image"
        );
        let mut times = HostTimes::default();
        let mut clock = Instant::now();
        let mut lap = |slot: &mut Duration| {
            let now = Instant::now();
            *slot += now - clock;
            clock = now;
        };
        let shape = self.shape;
        let launch = Launch {
            pipeline: shape.pipeline,
            compact: shape.compact,
            accumulate: shape.accumulate,
        };
        assert!(
            self.fits(scene, launch),
            "a session renders scenes of its own shape"
        );
        if !same_scene(&self.uploaded, scene) {
            if backend.update(&mut self.frame, scene)? {
                self.uploaded = scene.clone();
            } else {
                *self = Session::open(backend, scene, launch)?;
            }
        }
        backend.start_frame(&mut self.frame)?;
        lap(&mut times.setup);
        if self.tree.is_some() {
            self.render_tree_rows(backend, scene, rows, out, progress, &mut times)?;
            return Ok(times);
        }
        let p = scene.params;
        let tiles = tiles(p.width, rows.end - rows.start, self.tile_pixels);
        // One tile: the same stages on the same buffers every frame, so the backend may
        // record them once and replay them as one launch (the params are set outside).
        // A band is rendered once per job, so it is never recorded.
        let whole = rows == (0..p.height);
        let replayable = tiles.len() == 1 && whole;
        let layers = self.shape.layers as u64;
        let steps = tiles.len() as u64 * (layers + 1);
        let mut done = 0;
        // The CPU runs each stage as it is issued; a GPU backend only queues it, so its
        // bounces are reported done once the tile's read-back has waited for them.
        let runs_when_issued = B::KIND == BackendKind::Cpu;
        for (x, band_y, w, h) in tiles {
            let y = rows.start + band_y;
            let params = Params {
                tile_x: x,
                tile_y: y,
                tile_width: w,
                tile_height: h,
                ..p
            };
            backend.set_tile(&mut self.frame, &params)?;
            let mut step = || {
                done += 1;
                if runs_when_issued {
                    progress(done, steps);
                }
            };
            if replayable && backend.replay(&mut self.frame)? {
                (0..layers).for_each(|_| step());
            } else {
                let recording = replayable && backend.start_recording(&mut self.frame)?;
                let issued = self.issue_tile(backend, p.num_lights > 0, &mut step);
                // A recording is ended even when a stage failed, so the backend is usable.
                if recording {
                    backend.end_recording(&mut self.frame)?;
                }
                issued?;
                if recording {
                    backend.replay(&mut self.frame)?;
                }
            }
            lap(&mut times.launch);
            // A tile is whole rows or a piece of one row, so it is one run of the band.
            let start = (band_y * p.width + x) as usize;
            let n = (w * h) as usize;
            let run = start..start + n;
            read_tile(backend, &mut self.frame, &mut self.image, &p, &mut out, run)?;
            lap(&mut times.read);
            done += 1;
            progress(done, steps);
        }
        Ok(times)
    }

    /// Every stage of one tile in SPEC order: per bounce intersect, shadows, lighting (the
    /// bounce's layer) and reflect (or the fused bounce doing all four), then the unwind.
    /// `bounced()` after each bounce.
    ///
    /// With `--compact on`, bounce b > 0 runs over work list b - 1, which the compact
    /// stage after bounce b - 1's reflect filled with the pixels whose ray is still alive.
    /// The lists are nested, so with the image cleared to zero the unwind lerps layer b
    /// over the same list: a pixel left out of it holds zero there, exactly what the lerp
    /// of its all-zero texel would have given, and layer b is never read where bounce b
    /// did not write it.
    fn issue_tile(
        &mut self,
        backend: &mut B,
        lights: bool,
        bounced: &mut dyn FnMut(),
    ) -> Result<(), B::Error> {
        if self.accumulate == Accumulate::Forward {
            return self.issue_tile_forward(backend, lights, bounced);
        }
        let frame = &mut self.frame;
        let layers = self.stack.len();
        let compact = self.compact == Compact::On && layers > 1;
        // The work of bounce b: every pixel for the first, else list b - 1.
        let work = |b: usize| (compact && b > 0).then(|| b - 1);
        backend.camera(frame)?;
        match self.shape.pipeline {
            Pipeline::Split => {
                for (bounce, layer) in self.stack.iter_mut().enumerate() {
                    if compact {
                        backend.use_list(frame, work(bounce))?;
                    }
                    backend.intersect(frame)?;
                    // Without lights there is nothing to shadow: lighting sees no lights.
                    if lights {
                        backend.shadows(frame)?;
                    }
                    backend.lighting(frame, layer)?;
                    if bounce + 1 < layers {
                        backend.reflect(frame)?;
                        if compact {
                            backend.compact(frame, bounce)?;
                        }
                    }
                    bounced();
                }
            }
            Pipeline::Fused => {
                for (bounce, layer) in self.stack.iter_mut().enumerate() {
                    if compact {
                        backend.use_list(frame, work(bounce))?;
                    }
                    backend.fused_bounce(frame, layer)?;
                    if compact && bounce + 1 < layers {
                        backend.compact(frame, bounce)?;
                    }
                    bounced();
                }
            }
            Pipeline::Mega => unreachable!("mega composites forward"),
        }
        if compact {
            backend.use_list(frame, None)?;
        }
        backend.clear(frame, &mut self.image)?;
        for (bounce, layer) in self.stack.iter().enumerate().rev() {
            if compact {
                backend.use_list(frame, work(bounce))?;
            }
            backend.lerp(frame, &mut self.image, layer)?;
        }
        if compact {
            backend.use_list(frame, None)?;
        }
        Ok(())
    }

    /// [`Session::issue_tile`] composited forward: the image is cleared first and each
    /// bounce's layer (the one scratch layer) is accumulated into it straight away; the
    /// megakernel does all of it in one launch.
    fn issue_tile_forward(
        &mut self,
        backend: &mut B,
        lights: bool,
        bounced: &mut dyn FnMut(),
    ) -> Result<(), B::Error> {
        let frame = &mut self.frame;
        let image = &mut self.image;
        let layers = self.shape.layers;
        backend.clear(frame, image)?;
        if self.shape.pipeline == Pipeline::Mega {
            backend.mega(frame, image, layers)?;
            (0..layers).for_each(|_| bounced());
            return Ok(());
        }
        let scratch = &mut self.stack[0];
        backend.camera(frame)?;
        for bounce in 0..layers {
            match self.shape.pipeline {
                Pipeline::Fused => backend.fused_bounce(frame, scratch)?,
                _ => {
                    backend.intersect(frame)?;
                    if lights {
                        backend.shadows(frame)?;
                    }
                    backend.lighting(frame, scratch)?;
                    if bounce + 1 < layers {
                        backend.reflect(frame)?;
                    }
                }
            }
            backend.accumulate(frame, image, scratch)?;
            bounced();
        }
        Ok(())
    }
}

/// The tile's unwound `image` into `out[run]`: the floats, or the 8-bit image (with its
/// exposure and encoding, launched only where they change a texel: the float image stays
/// linear).
pub(super) fn read_tile<B: Backend>(
    backend: &mut B,
    frame: &mut B::Frame,
    image: &mut B::Layer,
    p: &Params,
    out: &mut Pixels<'_>,
    run: std::ops::Range<usize>,
) -> Result<(), B::Error> {
    match out {
        Pixels::Float(out) => backend.read(frame, image, &mut out[run]),
        Pixels::Rgb8(out) => {
            if strata_kernels::stages::encode::changes(p) {
                backend.texel_stage(frame, Stage::Encode, image)?;
            }
            backend.read_rgb8(frame, image, &mut out[run])
        }
    }
}

/// Whether two scenes upload the same bytes (the lights with their occluder flags).
fn same_scene(a: &GpuScene, b: &GpuScene) -> bool {
    bytemuck::bytes_of(&a.params) == bytemuck::bytes_of(&b.params)
        && bytemuck::cast_slice::<_, u8>(&a.spheres) == bytemuck::cast_slice::<_, u8>(&b.spheres)
        && bytemuck::cast_slice::<_, u8>(&a.lights) == bytemuck::cast_slice::<_, u8>(&b.lights)
        && a.specialise == b.specialise
}

/// Renders `scene` with Algorithm 3 on `backend`, in a session of its own.
pub fn render<B: Backend>(backend: &mut B, scene: &GpuScene) -> Result<Image, B::Error> {
    render_progress(backend, scene, &|_, _| {}).map(|(image, _)| image)
}

/// [`render`], with the host time of each phase (a fresh session, one frame, torn down),
/// calling `progress(done, total)` as [`Session::render`] does.
pub fn render_progress<B: Backend>(
    backend: &mut B,
    scene: &GpuScene,
    progress: &dyn Fn(u64, u64),
) -> Result<(Image, HostTimes), B::Error> {
    let start = Instant::now();
    let mut session = Session::open(backend, scene, Launch::default())?;
    let opened = start.elapsed();
    let mut out = Image::new(scene.params.width, scene.params.height);
    let mut times = session.render(backend, scene, Pixels::Float(&mut out.pixels), progress)?;
    times.setup += opened;
    let t = Instant::now();
    drop(session);
    times.teardown = t.elapsed();
    Ok((out, times))
}

#[cfg(test)]
mod tests {
    use super::{next_tile, tiles};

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

    /// Bands cover the rows once, whole rows where one fits, else pieces of a row.
    #[test]
    fn bands_cover_the_rows_once() {
        for (width, rows, band) in [(7u32, 5u32, 100u64), (7, 5, 14), (7, 5, 3), (7, 5, 1)] {
            let (mut x, mut y, mut seen) = (0, 0, 0u64);
            while y < rows {
                let (bx, by, w, h) = next_tile(width, x, y, rows, band);
                assert_eq!((bx, by), (x, y));
                assert!(w as u64 * h as u64 <= band.max(width as u64));
                assert!(w as u64 * h as u64 <= band || (bx == 0 && h == 1));
                seen += (w * h) as u64;
                (x, y) = if bx + w == width {
                    (0, by + h)
                } else {
                    (bx + w, by)
                };
            }
            assert_eq!(seen, (width * rows) as u64);
        }
    }
}
