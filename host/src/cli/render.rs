use std::path::PathBuf;
use std::time::Instant;

use strata::backend::{
    choose_layout, Accumulate, AnyBackend, BackendKind, Compact, Intersect, LayoutChoice, Pipeline,
    PipelineChoice, Precision,
};
use strata::image_io::{Format, Outputs, Rendered};
use strata::scene::{self, gpu::GpuScene, Scene, MAX_BOUNCES};

use super::plural;

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// Algorithm 1: recursive, f64, single-threaded on the CPU (the oracle).
    Recursive,
    /// Algorithm 2: naive iteration (f32, CPU), kept to show its error.
    Naive,
    /// Algorithm 3: the paper's layered iteration, on --backend.
    Layered,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// The scene file (TOML; the format is in docs/spec.md).
    pub scene: PathBuf,
    /// Output image: .png (8-bit, clamped, no gamma), .pfm or .exr (OpenEXR; float,
    /// unclamped). An existing file is replaced only once the render and every output are
    /// complete.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Where the layered algorithm runs (auto: CUDA, then a wgpu GPU, then the CPU).
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[arg(long, value_enum, default_value_t = Algorithm::Layered)]
    pub algorithm: Algorithm,
    /// How the intersect and shadow stages hold the sphere list (default auto: chosen by
    /// the sphere count and the backend, and said on stderr; refused with the CPU-only
    /// algorithms).
    #[arg(long, value_enum)]
    pub layout: Option<LayoutChoice>,
    /// How the stages of a bounce are launched (split: the paper's kernels; fused: one
    /// kernel per bounce; mega: one kernel per frame, composited forward; auto, the
    /// default: split or fused, the faster on the backend for the scene, said on stderr).
    #[arg(long, value_enum, default_value_t = PipelineChoice::Auto)]
    pub pipeline: PipelineChoice,
    /// How the bounces become the image (stack: the paper's layers, unwound by lerp;
    /// forward: composited as they come, memory that does not grow with the bounces;
    /// auto: forward where the stack would not fit whole, said on stderr). Default
    /// stack, forward with --pipeline mega.
    #[arg(long, value_enum)]
    pub accumulate: Option<Accumulate>,
    /// How the layered stages find sphere roots (textbook: the naive quadratic, to compare).
    #[arg(long, value_enum, default_value_t = Intersect::Robust)]
    pub intersect: Intersect,
    /// The layered stages' sphere-test arithmetic (f64: the test and hit record widened
    /// from the f32 buffers; auto, the default: f64 where the scene needs it, by the rule
    /// `strata info` prints, said on stderr when it takes f64). The CPU-only algorithms
    /// have their own (recursive f64, naive f32) and refuse it.
    #[arg(long, value_enum)]
    pub precision: Option<Precision>,
    /// Trace only the live rays (on: after each bounce the rays that missed or met a
    /// matte sphere leave a work list kept on the device; the image is the same bit for
    /// bit). Default auto: on where it was measured faster (CUDA from 2^18 pixels a
    /// tile, the CPU from 9 layers, never wgpu; docs/architecture.md), shown by --plan
    /// and, named, said on stderr.
    #[arg(long, value_enum)]
    pub compact: Option<Compact>,
    /// Override the scene's max_bounces.
    #[arg(long, allow_negative_numbers = true, value_parser = bounces_parser())]
    pub bounces: Option<u32>,
    /// Also write the unclamped linear image to this .pfm or .exr (OpenEXR) file (for
    /// error measurement).
    #[arg(long)]
    pub float_out: Option<PathBuf>,
    /// Render only the I-th (0-based) of N bands of rows, rows [floor(I*H/N),
    /// floor((I+1)*H/N)), to -o (a .pfm) and a sidecar -o.json; `strata assemble` joins
    /// them (docs/jobs.md). Several tiles in one process: A..B/N (both included) or
    /// I,J,K/N, named by -o's %d or %0Nd (-o t%04d.pfm).
    #[arg(long, value_name = "I/N", value_parser = super::jobs::parse_tile)]
    pub tile: Option<super::jobs::Tiles>,
    /// Render frames A through B (both included; K alone is K..K) of the scene's camera
    /// path ([[camera.key]], docs/spec.md), one file per frame: -o and --float-out name
    /// them with one %d or %0Nd (out_%04d.png); docs/jobs.md.
    #[arg(long, value_name = "A..B", value_parser = super::frames::parse_frames)]
    pub frames: Option<super::frames::Frames>,
    /// Render on these devices of --backend (cuda, wgpu; on cpu each one more session of
    /// the same cores) at once: bands of rows from one shared queue, joined into one image
    /// equal to a one-device render (docs/jobs.md). `strata devices` lists them.
    #[arg(long, value_name = "all|0,2,3", value_parser = strata::backend::devices::parse_devices)]
    pub devices: Option<strata::backend::devices::DeviceList>,
    /// With --devices: rows per band handed out (default: the image whole on one device,
    /// about 8 bands per device on several).
    #[arg(long, value_name = "ROWS", requires = "devices", value_parser = clap::value_parser!(u32).range(1..))]
    pub band_rows: Option<u32>,
    /// Leave out the layers that cannot move any channel of a pixel by this much (linear;
    /// default half an 8-bit level, 0.5/255; 0: every bounce). The bound it guarantees is
    /// printed (docs/spec.md, "Bounce cut-off").
    #[arg(long, allow_negative_numbers = true, value_parser = tolerance_parser)]
    pub tolerance: Option<f64>,
    /// Kernels specialised for the scene's plan (on, the default) or the general ones.
    #[arg(long, value_enum)]
    pub specialise: Option<Switch>,
    /// Print the plan (stages, specialised kernels, layers and their bound, layout,
    /// pipeline) on stderr before rendering.
    #[arg(long)]
    pub plan: bool,
    /// The 8-bit image's encoding, applied on the device before quantisation: linear
    /// (the default, SPEC's output) or srgb (the sRGB transfer function, IEC 61966-2-1).
    /// A PNG of --algorithm layered only (float images stay linear).
    #[arg(long, value_enum, default_value_t = Encode::Linear)]
    pub encode: Encode,
    /// Exposure in stops: every channel multiplied by 2^E before --encode (default 0,
    /// unchanged; 1 doubles). A PNG of --algorithm layered only.
    #[arg(long, value_name = "E", allow_negative_numbers = true, value_parser = exposure_parser, default_value_t = 0.0)]
    pub exposure: f64,
}

/// `--encode`: how the 8-bit image encodes the linear values (`Params::encode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Encode {
    #[default]
    Linear,
    Srgb,
}

impl Encode {
    pub fn name(self) -> &'static str {
        match self {
            Encode::Linear => "linear",
            Encode::Srgb => "srgb",
        }
    }
    pub fn code(self) -> u32 {
        match self {
            Encode::Linear => strata_kernels::ENCODE_LINEAR,
            Encode::Srgb => strata_kernels::ENCODE_SRGB,
        }
    }
}

/// `--exposure`: stops in [-64, 64], so that 2^E is a normal f32.
pub fn exposure_parser(s: &str) -> Result<f64, String> {
    let e: f64 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !(-64.0..=64.0).contains(&e) {
        return Err(format!("{s}: must be a number of stops in -64..=64"));
    }
    Ok(e)
}

impl RenderArgs {
    /// `--compact`, or its default: auto for the layered algorithm, off for the others
    /// (which refuse any other).
    pub fn compact(&self) -> Compact {
        self.compact.unwrap_or(match self.algorithm {
            Algorithm::Layered => Compact::Auto,
            _ => Compact::Off,
        })
    }

    /// `--precision`, or its default: auto.
    pub fn precision(&self) -> Precision {
        self.precision.unwrap_or(Precision::Auto)
    }

    /// `--tolerance`, or its default.
    pub fn tolerance(&self) -> f64 {
        self.tolerance.unwrap_or(strata::plan::DEFAULT_TOLERANCE)
    }

    /// Whether the kernels are specialised (`--specialise`, default on).
    pub fn specialised(&self) -> bool {
        self.specialise != Some(Switch::Off)
    }

    /// `--encode` and `--exposure` shape the 8-bit image the layered algorithm reads back:
    /// refused where a render writes none (the options rule of options.rs).
    pub fn check_output_encoding(&self) -> anyhow::Result<()> {
        let option = match (self.encode, self.exposure) {
            (Encode::Linear, 0.0) => return Ok(()),
            (Encode::Linear, e) => format!("--exposure {e}"),
            (encode, _) => format!("--encode {}", encode.name()),
        };
        let not_with = if self.algorithm != Algorithm::Layered {
            format!("--algorithm {}", super::options::name(self.algorithm))
        } else if self.float_out.is_some() {
            "--float-out (a float image stays linear)".to_string()
        } else if self.tile.is_some() {
            "--tile (a tile is a float image)".to_string()
        } else if self.frames.is_some() {
            "--frames".to_string()
        } else if self.devices.is_some() {
            "--devices".to_string()
        } else if Format::from_extension(&self.output)? != Format::Png {
            format!("-o {} (a float image stays linear)", self.output.display())
        } else {
            return Ok(());
        };
        anyhow::bail!("{option} applies to a PNG of --algorithm layered only, not with {not_with}")
    }

    /// The plan's options apply to the layered algorithm only: given with another, they
    /// are refused (the options rule of options.rs).
    pub fn check_plan_options(&self) -> anyhow::Result<()> {
        if self.algorithm == Algorithm::Layered {
            return Ok(());
        }
        if let Some(p) = self.precision {
            anyhow::bail!(
                "--precision {} applies to --algorithm layered only; {}",
                p.name(),
                own_precision(self.algorithm)
            );
        }
        let given = [
            (self.tolerance.is_some(), "--tolerance"),
            (self.specialise.is_some(), "--specialise"),
            (self.plan, "--plan"),
        ];
        if let Some((_, option)) = given.iter().find(|(given, _)| *given) {
            anyhow::bail!(
                "{option} applies to --algorithm layered only, not to --algorithm {}",
                super::options::name(self.algorithm)
            );
        }
        Ok(())
    }
}

/// The arithmetic a CPU-only algorithm computes in, which `--precision` cannot change.
pub fn own_precision(algorithm: Algorithm) -> &'static str {
    match algorithm {
        Algorithm::Recursive => "--algorithm recursive computes in f64 throughout",
        Algorithm::Naive => "--algorithm naive computes in f32 throughout",
        Algorithm::Layered => "--algorithm layered takes f32, f64 or auto",
    }
}

/// `--specialise on|off`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

/// `--tolerance`: a finite number >= 0.
pub fn tolerance_parser(s: &str) -> Result<f64, String> {
    let t: f64 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if !t.is_finite() || t < 0.0 {
        return Err(format!("{s}: must be a finite number >= 0"));
    }
    Ok(t)
}

/// `--bounces`: a count in SPEC's range, so clap's message states that range.
pub fn bounces_parser() -> clap::builder::RangedI64ValueParser<u32> {
    clap::value_parser!(u32).range(0..=MAX_BOUNCES as i64)
}

/// The scene and the bounce count to render it with (`--bounces` checked as SPEC's rule).
pub fn load_scene(path: &std::path::Path, bounces: Option<u32>) -> anyhow::Result<(Scene, u32)> {
    let scene = scene::load(path)?;
    let bounces = bounces.unwrap_or(scene.max_bounces);
    if bounces > MAX_BOUNCES {
        anyhow::bail!("--bounces {bounces}: must be in 0..={MAX_BOUNCES}");
    }
    Ok((scene, bounces))
}

/// "WxH, N spheres, M lights, B bounces": the scene line `check` and `bench` print.
pub fn scene_summary(scene: &Scene, bounces: u32) -> String {
    format!(
        "{}x{}, {}, {}, {}",
        scene.width,
        scene.height,
        plural(scene.spheres.len(), "sphere"),
        plural(scene.lights.len(), "light"),
        plural(bounces as usize, "bounce")
    )
}

/// How the layered algorithm runs: its sphere layout, pipeline and root formulation,
/// the bounce cut-off's tolerance and whether its kernels are specialised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layered {
    pub layout: LayoutChoice,
    pub pipeline: PipelineChoice,
    pub intersect: Intersect,
    pub precision: Precision,
    pub compact: Compact,
    pub tolerance: f64,
    pub specialise: bool,
    /// Print the plan on stderr first.
    pub print_plan: bool,
    pub accumulate: Accumulate,
    /// Say the session's bytes on stderr (when `--accumulate` was named).
    pub say_memory: bool,
    /// Say what `--compact auto` chose on stderr (when it was named; the default's
    /// choice is in the plan).
    pub say_compact: bool,
    /// The 8-bit image's encoding and exposure in stops (`--encode`, `--exposure`).
    pub encode: Encode,
    pub exposure: f64,
}

impl Default for Layered {
    fn default() -> Self {
        Layered {
            layout: LayoutChoice::default(),
            pipeline: PipelineChoice::default(),
            intersect: Intersect::default(),
            precision: Precision::Auto,
            tolerance: 0.0,
            specialise: true,
            print_plan: false,
            accumulate: Accumulate::Stack,
            say_memory: false,
            say_compact: false,
            compact: Compact::Off,
            encode: Encode::Linear,
            exposure: 0.0,
        }
    }
}

impl Layered {
    /// The options of `a` with the sphere layout `layout` and the resolved
    /// `accumulate`; nothing said on stderr (the callers that say more set those fields).
    pub fn of(a: &RenderArgs, layout: LayoutChoice, accumulate: Accumulate) -> Layered {
        Layered {
            layout,
            pipeline: a.pipeline,
            intersect: a.intersect,
            precision: a.precision(),
            compact: a.compact(),
            tolerance: a.tolerance(),
            specialise: a.specialised(),
            print_plan: false,
            accumulate,
            say_memory: false,
            say_compact: false,
            encode: a.encode,
            exposure: a.exposure,
        }
    }
}

/// The scene in kernel form as `how` renders it.
pub fn planned_scene(scene: &Scene, bounces: u32, how: &Layered) -> GpuScene {
    let mut gpu = how
        .intersect
        .apply(GpuScene::new(scene, bounces))
        .with_tolerance(how.tolerance);
    gpu.specialise = how.specialise;
    gpu.params.encode = how.encode.code();
    // Exact for whole stops; 0 gives 1, where the encode stage does not run.
    gpu.params.exposure = how.exposure.exp2() as f32;
    how.precision.apply(scene, gpu)
}

/// "the tree traced 1,234 rays: 640, 400, ... per depth" (a scene with glass).
pub fn tree_rays_line(rays: &[u64]) -> String {
    let per: Vec<String> = rays.iter().map(u64::to_string).collect();
    format!(
        "the tree traced {} rays over {}: {} per depth",
        rays.iter().sum::<u64>(),
        plural(rays.len(), "depth"),
        per.join(", ")
    )
}

/// The plan of `gpu` on the opened backend `b` with `how`'s options.
pub fn plan_for(gpu: &GpuScene, b: &AnyBackend, how: &Layered) -> strata::plan::Plan {
    let mut plan = strata::plan::Plan::of(gpu);
    let spheres = gpu.spheres.len();
    plan.layout = Some(match how.layout {
        LayoutChoice::Auto => {
            let (l, why) = choose_layout(b.kind(), spheres);
            format!("{} (auto: {why})", l.name())
        }
        LayoutChoice::Given(l) => l.name().to_string(),
    });
    plan.pipeline = match how.pipeline.on(b, spheres, gpu.lights.len()) {
        (p, Some(why)) => format!("{} (auto: {why})", p.name()),
        (p, None) => p.name().to_string(),
    };
    if how.precision == Precision::Auto {
        plan.precision += " (auto)";
    }
    plan.compact = Some(match b.compact_for(gpu) {
        (c, Some(why)) => format!("{} (auto: {why})", c.name()),
        (c, None) => c.name().to_string(),
    });
    plan
}

/// The accumulation of `--accumulate` (None: stack, or forward for mega), refusing
/// `--pipeline mega --accumulate stack`, and `--compact on` with anything but the stack
/// (forward accumulation traces every pixel at every bounce).
pub fn accumulate_for(
    pipeline: PipelineChoice,
    accumulate: Option<Accumulate>,
    compact: Compact,
) -> anyhow::Result<Accumulate> {
    let a = accumulate.unwrap_or(match pipeline.is_mega() {
        true => Accumulate::Forward,
        false => Accumulate::Stack,
    });
    if pipeline.is_mega() {
        strata::backend::check_modes(Pipeline::Mega, a)?;
    }
    if compact == Compact::On && a != Accumulate::Stack {
        anyhow::bail!(
            "--compact on applies to --accumulate stack only, not to --accumulate {} or \
             --pipeline mega (forward accumulation traces every pixel at every bounce)",
            a.name()
        );
    }
    Ok(a)
}

/// Says on stderr when `--precision auto` takes f64 for `scene` with `bounces`, and on
/// which of the rule's grounds (f32, the common case, goes unsaid; `--plan` and `strata
/// info` show it).
pub fn say_precision(scene: &Scene, bounces: u32, precision: Precision) {
    if precision != Precision::Auto {
        return;
    }
    let need = strata::scene::precision::Need::of(scene, bounces);
    if need.wants_f64() {
        eprintln!("strata: --precision auto: {}", need.describe());
    }
}

/// Says on stderr what `--pipeline auto` chose and why
/// ([`AnyBackend::set_pipeline_for`]'s answer).
pub fn say_pipeline(chose: Option<String>) {
    if let Some(chose) = chose {
        eprintln!("strata: {chose}");
    }
}

/// Says on stderr what `--accumulate auto` chose for the last render of `b`, and why,
/// and with `memory` what its session allocated where the backend counts it (the CPU and
/// CUDA do): the memory that the stack grows with the bounces and forward does not.
pub fn say_accumulate(b: &AnyBackend, memory: bool) {
    if let Some((chosen, why)) = b.accumulate_chosen() {
        if let Some(why) = why {
            eprintln!("strata: --accumulate auto: {} ({why})", chosen.name());
        }
        if let Some(bytes) = b.session_bytes().filter(|_| memory) {
            eprintln!(
                "strata: session memory: {bytes} bytes ({:.1} MiB: frame, layers and image; --accumulate {})",
                bytes as f64 / (1u64 << 20) as f64,
                chosen.name()
            );
        }
    }
}

/// Says on stderr what `--compact auto` chose for the last render of `b`, and why.
pub fn say_compact(b: &AnyBackend) {
    if let Some((chosen, Some(why))) = b.compact_chosen() {
        eprintln!("strata: --compact auto: {} ({why})", chosen.name());
    }
}

/// Renders `scene` with `algorithm` (the CPU-only algorithms refuse a GPU backend rather
/// than silently ignoring it), reporting the layered driver's progress as
/// [`strata::layered::render_progress`] does (the CPU-only algorithms report none); with
/// `rgb8` the layered algorithm reads back the 8-bit image (the CPU-only ones give floats).
pub fn render_progress(
    scene: &Scene,
    bounces: u32,
    algorithm: Algorithm,
    backend: BackendKind,
    how: Layered,
    rgb8: bool,
    progress: &dyn Fn(u64, u64),
) -> anyhow::Result<(Rendered, String, Option<String>)> {
    if algorithm != Algorithm::Layered && how.intersect != Intersect::Robust {
        anyhow::bail!(
            "--intersect {} applies to --algorithm layered only",
            how.intersect.name()
        );
    }
    // auto is the default: a CPU-only algorithm keeps its own arithmetic under it.
    if algorithm != Algorithm::Layered && how.precision != Precision::Auto {
        anyhow::bail!(
            "--precision {} applies to --algorithm layered only; {}",
            how.precision.name(),
            own_precision(algorithm)
        );
    }
    if algorithm != Algorithm::Layered && how.compact != Compact::Off {
        anyhow::bail!(
            "--compact {} applies to --algorithm layered only",
            how.compact.name()
        );
    }
    super::options::check(algorithm, backend, &[])?;
    Ok(match algorithm {
        Algorithm::Recursive => (
            Rendered::Float(strata::reference::recursive::render(scene, bounces)),
            "cpu (recursive, f64, 1 thread)".into(),
            None,
        ),
        Algorithm::Naive => (
            Rendered::Float(strata::reference::naive::render(&GpuScene::new(
                scene, bounces,
            ))),
            "cpu (naive, f32)".into(),
            None,
        ),
        Algorithm::Layered => {
            let (mut b, chose) = AnyBackend::open_for(backend, how.layout, scene.spheres.len())?;
            if let Some(chose) = chose {
                eprintln!("strata: {chose}");
            }
            say_pipeline(b.set_pipeline_for(
                how.pipeline,
                scene.spheres.len(),
                scene.lights.len(),
            )?);
            b.set_accumulate(how.accumulate);
            b.set_compact(how.compact);
            let gpu = planned_scene(scene, bounces, &how);
            let precision = how.precision.resolve(scene, bounces);
            say_precision(scene, bounces, how.precision);
            let plan = plan_for(&gpu, &b, &how);
            if how.print_plan {
                eprint!("{plan}");
            }
            let image = if rgb8 {
                Rendered::Rgb8(b.render_rgb8_progress(&gpu, progress)?.0)
            } else {
                Rendered::Float(b.render_progress(&gpu, progress)?.0)
            };
            say_accumulate(&b, how.say_memory);
            if how.say_compact {
                say_compact(&b);
            }
            if let Some(rays) = b.tree_rays() {
                eprintln!("strata: {}", tree_rays_line(&rays));
            }
            let chosen = match how.precision {
                Precision::Auto => " (--precision auto)",
                _ => "",
            };
            (
                image,
                format!("{}; sphere test {}{chosen}", b.describe(), precision.name()),
                Some(plan.cut_summary()),
            )
        }
    })
}

pub fn run(mut a: RenderArgs) -> anyhow::Result<()> {
    a.check_output_encoding()?;
    if a.algorithm == Algorithm::Layered {
        a.layout = super::options::layout_for_intersect(a.intersect, a.layout)?;
    }
    if let Some(frames) = a.frames {
        return super::frames::render_frames(&a, frames);
    }
    if let Some(list) = &a.devices {
        return super::multi_device::render_devices(&a, list);
    }
    if let Some(tiles) = &a.tile {
        return super::jobs::render_tiles(&a, tiles, None);
    }
    super::options::check(a.algorithm, a.backend, a.layout.as_slice())?;
    let accumulate = accumulate_for(a.pipeline, a.accumulate, a.compact())?;
    if a.algorithm != Algorithm::Layered && a.accumulate.is_some() {
        anyhow::bail!("--accumulate applies to --algorithm layered only");
    }
    a.check_plan_options()?;
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    super::glass::refuse(&scene, &a.scene, a.algorithm)?;
    let pipeline = match a.algorithm {
        Algorithm::Layered => {
            super::glass::launch(&scene, &a.scene, a.pipeline, accumulate, a.compact())?
        }
        _ => a.pipeline,
    };
    // Every output is checked and its temporary file created before the render, so a
    // path that cannot be written fails now, not after a long render.
    let mut outputs = vec![(a.output.as_path(), None)];
    if let Some(pfm) = &a.float_out {
        outputs.push((pfm.as_path(), None));
    }
    let pending = Outputs::prepare(&outputs, &[a.scene.as_path()])?;
    if let Some(pfm) = &a.float_out {
        super::check_float_out(pfm)?;
    }

    let bar = super::progress::start(&format!("rendering {}", a.scene.display()));
    let progress = |done: u64, total: u64| super::progress::update(&bar, done, total);
    let start = Instant::now();
    let rendered = render_progress(
        &scene,
        bounces,
        a.algorithm,
        a.backend,
        Layered {
            say_memory: a.accumulate.is_some(),
            say_compact: a.compact.is_some(),
            print_plan: a.plan,
            pipeline,
            ..Layered::of(&a, a.layout.unwrap_or_default(), accumulate)
        },
        // Only a PNG is asked for: the GPU backends quantise on the device.
        a.float_out.is_none() && Format::from_extension(&a.output)? == Format::Png,
        &progress,
    );
    let elapsed = start.elapsed();
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let (image, device, cut) = rendered?;
    match &image {
        Rendered::Float(image) => pending.commit(image)?,
        Rendered::Rgb8(image) => pending.commit_rgb8(image)?,
    }
    let mut written = a.output.display().to_string();
    if let Some(pfm) = &a.float_out {
        written += &format!(", {}", pfm.display());
    }
    let cut = cut.map(|c| format!(" ({c})")).unwrap_or_default();
    eprintln!(
        "{}: {}x{}, {}, {}{cut} on {device}: {:.1} ms -> {written}",
        a.scene.display(),
        scene.width,
        scene.height,
        plural(bounces as usize, "bounce"),
        super::options::name(a.algorithm),
        elapsed.as_secs_f64() * 1e3,
    );
    Ok(())
}
