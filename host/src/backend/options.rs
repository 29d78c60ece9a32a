//! The options every backend takes: `--backend`, `--layout`, `--pipeline`,
//! `--accumulate`, `--compact`, `--intersect`, `--precision`, and the rules by which each
//! `auto` resolves for a scene and an opened backend.

use super::BackendError;
use crate::scene::gpu::GpuScene;

/// `--backend`: where the layered algorithm runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// CUDA when a GPU is present, else a wgpu discrete or integrated GPU, else the CPU.
    Auto,
    Cpu,
    Cuda,
    /// WGSL on wgpu (Vulkan): any GPU, or Mesa's lavapipe on a CPU-only machine.
    Wgpu,
}

impl BackendKind {
    /// The `--backend` value, as rows and messages name the backend.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Auto => "auto",
            BackendKind::Cpu => "cpu",
            BackendKind::Cuda => "cuda",
            BackendKind::Wgpu => "wgpu",
        }
    }
}

/// A sphere layout: defined once, in kernels-ptx's registry, for every backend.
pub use strata_kernels::registry::{Layout, Stage};

/// `--layout`: one of the [`Layout`]s, or `auto` (the default): one chosen by the scene's
/// sphere count and the backend ([`choose_layout`]); the command says which.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LayoutChoice {
    #[default]
    Auto,
    Given(Layout),
}

impl From<Layout> for LayoutChoice {
    fn from(l: Layout) -> Self {
        LayoutChoice::Given(l)
    }
}

impl LayoutChoice {
    /// Every layout, then auto: the values of `--layout`.
    const VALUES: [LayoutChoice; Layout::ALL.len() + 1] = {
        let mut v = [LayoutChoice::Auto; Layout::ALL.len() + 1];
        let mut i = 0;
        while i < Layout::ALL.len() {
            v[i] = LayoutChoice::Given(Layout::ALL[i]);
            i += 1;
        }
        v
    };

    pub fn name(self) -> &'static str {
        match self {
            LayoutChoice::Auto => "auto",
            LayoutChoice::Given(l) => l.name(),
        }
    }

    /// The layout given, or (auto) the one [`choose_layout`] takes on `backend`.
    pub fn resolve(self, backend: BackendKind, spheres: usize) -> Layout {
        match self {
            LayoutChoice::Auto => choose_layout(backend, spheres).0,
            LayoutChoice::Given(l) => l,
        }
    }
}

impl clap::ValueEnum for LayoutChoice {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::VALUES
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let help = match self {
            LayoutChoice::Auto => {
                "One of the others, chosen by the scene's sphere count and the backend; the \
                 command says which"
            }
            LayoutChoice::Given(l) => l.about(),
        };
        Some(clap::builder::PossibleValue::new(self.name()).help(help))
    }
}

/// Fewest spheres at which the CPU takes the bvh layout under `--layout auto`: the CPU's
/// crossing from naive to bvh in the sphere sweep (docs/performance.md, "The thresholds").
pub const CPU_BVH_MIN_SPHERES: usize = 32;
/// The same for CUDA: the crossing from the paper's layouts to bvh in the sphere sweep
/// (docs/bench/sweep-spheres.json).
pub const CUDA_BVH_MIN_SPHERES: usize = 128;
/// The same for wgpu. A GPU adapter is what the threshold serves: lavapipe crosses earlier.
pub const WGPU_BVH_MIN_SPHERES: usize = 128;

/// The layout `--layout auto` takes for `spheres` spheres on `backend` (an opened
/// backend's kind), and why. Below the bvh thresholds the naive layout on every backend:
/// on CUDA it is the fastest or within a few percent of the paper's other two on every
/// benchmarked scene (docs/bench/*.json); on wgpu the shared-memory layouts are slower;
/// the CPU has one sphere loop.
pub fn choose_layout(backend: BackendKind, spheres: usize) -> (Layout, String) {
    let n = crate::words::plural(spheres, "sphere");
    match backend {
        BackendKind::Cuda if spheres >= CUDA_BVH_MIN_SPHERES => (
            Layout::Bvh,
            format!("{n} >= {CUDA_BVH_MIN_SPHERES} on CUDA"),
        ),
        BackendKind::Cuda => (
            Layout::Naive,
            format!("{n} < {CUDA_BVH_MIN_SPHERES} on CUDA"),
        ),
        BackendKind::Wgpu if spheres >= WGPU_BVH_MIN_SPHERES => (
            Layout::Bvh,
            format!("{n} >= {WGPU_BVH_MIN_SPHERES} on wgpu"),
        ),
        BackendKind::Wgpu => (
            Layout::Naive,
            format!("{n} < {WGPU_BVH_MIN_SPHERES} on wgpu"),
        ),
        BackendKind::Cpu if spheres >= CPU_BVH_MIN_SPHERES => (
            Layout::Bvh,
            format!("{n} >= {CPU_BVH_MIN_SPHERES} on the CPU"),
        ),
        BackendKind::Cpu => (
            Layout::Naive,
            format!("{n} < {CPU_BVH_MIN_SPHERES} on the CPU"),
        ),
        BackendKind::Auto => (Layout::Naive, "no backend opened".to_string()),
    }
}

/// `--pipeline`: how the stages of a bounce are launched.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Pipeline {
    /// The paper's kernels: intersect, shadows, lighting and reflect, one launch each.
    #[default]
    Split,
    /// One kernel per bounce doing all four (the hit and the shadow mask stay in
    /// registers); still one layer per bounce, unwound by lerp. CPU, CUDA and wgpu.
    Fused,
    /// One kernel per frame: the camera and every bounce of a pixel, composited forward
    /// (implies `--accumulate forward`). The design the paper argues against, kept as a
    /// comparator. CPU, CUDA and wgpu.
    Mega,
}

impl Pipeline {
    pub const ALL: [Pipeline; 3] = [Pipeline::Split, Pipeline::Fused, Pipeline::Mega];
    pub fn name(self) -> &'static str {
        match self {
            Pipeline::Split => "split",
            Pipeline::Fused => "fused",
            Pipeline::Mega => "mega",
        }
    }
}

/// `--accumulate`: how a frame's bounces become the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Accumulate {
    /// The paper's layer stack: one layer per bounce, unwound by lerp from the last.
    #[default]
    Stack,
    /// Each bounce composited into the image as it is made (pixel += w (1 - a) c;
    /// w *= a): one scratch layer, memory that does not grow with the bounces.
    Forward,
    /// Forward where the stack would not fit the device whole (its tile plan would split
    /// the image because of the layers), else the stack; the command says which.
    Auto,
}

impl Accumulate {
    pub const ALL: [Accumulate; 2] = [Accumulate::Stack, Accumulate::Forward];
    pub fn name(self) -> &'static str {
        match self {
            Accumulate::Stack => "stack",
            Accumulate::Forward => "forward",
            Accumulate::Auto => "auto",
        }
    }
}

/// `--compact`: whether each bounce traces only the rays still alive. `on`: after each
/// bounce's reflect a compact stage writes the pixels whose ray lives on into the next
/// bounce's work list (on the device, no count read back), the next bounce runs over that
/// list only, and the unwind lerps each layer over its own list. The image is the same bit
/// for bit: a pixel outside list i would have written an all-zero texel at bounce i.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Compact {
    /// Every bounce launches every pixel of the tile; dead rays are skipped by the stages.
    #[default]
    Off,
    /// Bounces after the first run over the work list of the live rays.
    On,
    /// On or off by the backend, the tile and the layers ([`choose_compact`]), resolved
    /// when the session opens; the command says which.
    Auto,
}

impl Compact {
    pub const ALL: [Compact; 2] = [Compact::Off, Compact::On];
    pub fn name(self) -> &'static str {
        match self {
            Compact::Off => "off",
            Compact::On => "on",
            Compact::Auto => "auto",
        }
    }
}

/// `--compact auto` on CUDA: on from this many pixels in a tile. Measured on the H100
/// (docs/bench/compact-*.json, device time, every paper layout): at 512x512 (2^18
/// pixels) compaction was faster on paper51, matte and sparse, at mirrors' 160x120
/// slower; between the two nothing is measured, so the threshold is the smallest size
/// measured faster.
pub const CUDA_COMPACT_MIN_TILE_PIXELS: u64 = 1 << 18;
/// `--compact auto` on the CPU: on from this many traced layers. Measured with 16
/// threads (docs/bench/compact-*.json, wall time): faster on matte, sparse and mirrors
/// (9 layers each, whether most rays die or few), slower on paper51 (4 layers), at
/// 512x512 and 160x120 alike; the fraction of matte spheres separates none of them
/// (sparse and mirrors have none). Between 4 and 9 layers nothing is measured, so the
/// threshold is the smallest count measured faster.
pub const CPU_COMPACT_MIN_LAYERS: u32 = 9;

/// What `--compact auto` takes on `backend` for a tile of `tile_pixels` pixels tracing
/// `layers` layers on the stack, and why. wgpu: off (compaction measured slower on every
/// scene on the H100's Vulkan driver, docs/bench/compact-*.json).
pub fn choose_compact(backend: BackendKind, tile_pixels: u64, layers: u32) -> (Compact, String) {
    match backend {
        BackendKind::Cuda if tile_pixels >= CUDA_COMPACT_MIN_TILE_PIXELS => (
            Compact::On,
            format!("a tile of {tile_pixels} pixels >= {CUDA_COMPACT_MIN_TILE_PIXELS} on CUDA"),
        ),
        BackendKind::Cuda => (
            Compact::Off,
            format!("a tile of {tile_pixels} pixels < {CUDA_COMPACT_MIN_TILE_PIXELS} on CUDA"),
        ),
        BackendKind::Cpu if layers >= CPU_COMPACT_MIN_LAYERS => (
            Compact::On,
            format!(
                "{} >= {CPU_COMPACT_MIN_LAYERS} on the CPU",
                crate::words::plural(layers as usize, "layer")
            ),
        ),
        BackendKind::Cpu => (
            Compact::Off,
            format!(
                "{} < {CPU_COMPACT_MIN_LAYERS} on the CPU",
                crate::words::plural(layers as usize, "layer")
            ),
        ),
        BackendKind::Wgpu => (Compact::Off, "measured slower on wgpu".to_string()),
        BackendKind::Auto => (Compact::Off, "no backend opened".to_string()),
    }
}

/// `--pipeline mega` with `--accumulate stack`: the megakernel keeps no layers.
pub fn check_modes(pipeline: Pipeline, accumulate: Accumulate) -> Result<(), BackendError> {
    if pipeline == Pipeline::Mega && accumulate == Accumulate::Stack {
        return Err(BackendError::MegaStack);
    }
    Ok(())
}

/// `--intersect`: how the closest-hit and shadow tests find a sphere's roots
/// (`Params::intersect`), on every backend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Intersect {
    /// Ray Tracing Gems ch. 7: discriminant r^2 - |f - (f.d) d|^2, roots c/q and q.
    #[default]
    Robust,
    /// The textbook quadratic, b^2 - 4ac and (-b +- sqrt) / 2a: kept to show what the
    /// robust form buys (`strata stress`).
    Textbook,
}

impl Intersect {
    pub const ALL: [Intersect; 2] = [Intersect::Robust, Intersect::Textbook];
    pub fn name(self) -> &'static str {
        match self {
            Intersect::Robust => "robust",
            Intersect::Textbook => "textbook",
        }
    }
    /// The `Params::intersect` value.
    pub fn code(self) -> u32 {
        match self {
            Intersect::Robust => strata_kernels::INTERSECT_ROBUST,
            Intersect::Textbook => strata_kernels::INTERSECT_TEXTBOOK,
        }
    }
    /// `scene` with this formulation selected for every stage that tests spheres.
    pub fn apply(self, mut scene: GpuScene) -> GpuScene {
        scene.params.intersect = self.code();
        scene
    }
}

/// `--precision`: the arithmetic of the sphere test (`Params::test_precision`), on every
/// backend. f64 widens only the closest-hit and shadow tests and the hit record (f =
/// o - c, |f|^2 - r^2, the roots, the hit point and normal, from the f32 buffers); the
/// buffers and the other stages stay f32. `auto` takes f64 only where the scene needs
/// it, by [`crate::scene::precision::Need`] (`strata info` prints it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Precision {
    #[default]
    F32,
    F64,
    Auto,
}

impl Precision {
    /// The two a backend runs (`auto` resolves to one of them).
    pub const BOTH: [Precision; 2] = [Precision::F32, Precision::F64];
    pub fn name(self) -> &'static str {
        match self {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
            Precision::Auto => "auto",
        }
    }
    /// F32 or F64: `auto` decided for `scene` with `bounces`.
    pub fn resolve(self, scene: &crate::scene::Scene, bounces: u32) -> Precision {
        match self {
            Precision::Auto if crate::scene::precision::Need::of(scene, bounces).wants_f64() => {
                Precision::F64
            }
            Precision::Auto => Precision::F32,
            p => p,
        }
    }
    /// The `Params::test_precision` value (`auto` must be resolved first; it counts as f32).
    pub fn code(self) -> u32 {
        match self {
            Precision::F64 => strata_kernels::PRECISION_F64,
            Precision::F32 | Precision::Auto => strata_kernels::PRECISION_F32,
        }
    }
    /// `gpu` (made from `scene`) with this precision, resolved, for every sphere test.
    pub fn apply(self, scene: &crate::scene::Scene, mut gpu: GpuScene) -> GpuScene {
        gpu.params.test_precision = self.resolve(scene, gpu.bounces).code();
        gpu
    }
}
