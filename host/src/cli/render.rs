use std::path::PathBuf;
use std::time::Instant;

use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::image_io::{self, Image};
use strata::scene::{self, gpu::GpuScene, Scene, MAX_BOUNCES};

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
    pub scene: PathBuf,
    /// Output PNG (8-bit, clamped, no gamma).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Where the layered algorithm runs (auto: CUDA, then a wgpu GPU, then the CPU).
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[arg(long, value_enum, default_value_t = Algorithm::Layered)]
    pub algorithm: Algorithm,
    /// How the intersect and shadow stages hold the sphere list (auto: chosen by the
    /// sphere count and the backend, and said on stderr).
    #[arg(long, value_enum, default_value_t = Layout::Naive)]
    pub layout: Layout,
    /// Override the scene's max_bounces (0 ..= 1024).
    #[arg(long)]
    pub bounces: Option<u32>,
    /// Also write the unclamped linear image as PFM (for error measurement).
    #[arg(long)]
    pub float_out: Option<PathBuf>,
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
        "{}x{}, {} spheres, {} lights, {} bounces",
        scene.width,
        scene.height,
        scene.spheres.len(),
        scene.lights.len(),
        bounces
    )
}

/// Renders `scene` with `algorithm`; the CPU-only algorithms refuse a GPU backend rather
/// than silently ignoring it.
pub fn render(
    scene: &Scene,
    bounces: u32,
    algorithm: Algorithm,
    backend: BackendKind,
    layout: Layout,
) -> anyhow::Result<(Image, String)> {
    if algorithm != Algorithm::Layered && !matches!(backend, BackendKind::Auto | BackendKind::Cpu) {
        anyhow::bail!("--algorithm {algorithm:?} runs on the CPU only; --backend {backend:?} applies to --algorithm layered");
    }
    Ok(match algorithm {
        Algorithm::Recursive => (
            strata::reference::recursive::render(scene, bounces),
            "cpu (recursive, f64, 1 thread)".into(),
        ),
        Algorithm::Naive => (
            strata::reference::naive::render(&GpuScene::new(scene, bounces)),
            "cpu (naive, f32)".into(),
        ),
        Algorithm::Layered => {
            let (mut b, chose) = AnyBackend::open_for(backend, layout, scene.spheres.len())?;
            if let Some(chose) = chose {
                eprintln!("strata: {chose}");
            }
            let image = b.render(&GpuScene::new(scene, bounces))?;
            (image, b.describe())
        }
    })
}

pub fn run(a: RenderArgs) -> anyhow::Result<()> {
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    let start = Instant::now();
    let (image, device) = render(&scene, bounces, a.algorithm, a.backend, a.layout)?;
    let elapsed = start.elapsed();
    image_io::write_png(&a.output, &image)?;
    if let Some(pfm) = &a.float_out {
        image_io::write_pfm(pfm, &image)?;
    }
    eprintln!(
        "{}: {}x{}, {} bounces, {:?} on {device}: {:.1} ms -> {}",
        a.scene.display(),
        scene.width,
        scene.height,
        bounces,
        a.algorithm,
        elapsed.as_secs_f64() * 1e3,
        a.output.display()
    );
    Ok(())
}
