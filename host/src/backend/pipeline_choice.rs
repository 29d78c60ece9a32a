//! `--pipeline auto`: the fastest layered pipeline (split or fused) for the scene on the
//! opened backend, by a rule read off the H100 run of every bench scene
//! (docs/bench/<scene>.json, rows `<backend>/<layout>/split` against `.../fused`; every
//! pipeline passes `strata check` on every scene there). `mega` is never chosen: it is the
//! comparator the paper argues against.

use super::{AnyBackend, BackendError, BackendKind, Layout, Pipeline};

/// Most per-ray work, spheres x (lights + 1), at which wgpu's fused bounce beats split
/// with its shared-memory layouts (incremental, hybrid). It rests on two points of
/// docs/bench/*.json: matte (41 spheres, 2 lights: 123) is faster fused there, paper51 (51
/// spheres, 3 lights: 204) faster split, so the threshold lies between them.
pub const FUSED_MAX_WORK: usize = 128;

/// `--pipeline`: one of the [`Pipeline`]s, or `auto` ([`choose_pipeline`]); the command
/// says which.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PipelineChoice {
    #[default]
    Auto,
    Given(Pipeline),
}

impl From<Pipeline> for PipelineChoice {
    fn from(p: Pipeline) -> Self {
        PipelineChoice::Given(p)
    }
}

impl PipelineChoice {
    const VALUES: [PipelineChoice; 4] = [
        PipelineChoice::Given(Pipeline::Split),
        PipelineChoice::Given(Pipeline::Fused),
        PipelineChoice::Given(Pipeline::Mega),
        PipelineChoice::Auto,
    ];

    pub fn name(self) -> &'static str {
        match self {
            PipelineChoice::Auto => "auto",
            PipelineChoice::Given(p) => p.name(),
        }
    }

    /// Whether this is `mega` (auto never is): the megakernel composites forward.
    pub fn is_mega(self) -> bool {
        self == PipelineChoice::Given(Pipeline::Mega)
    }

    /// The pipeline given, or (auto) the one [`choose_pipeline`] takes on `b` for a scene
    /// of `spheres` spheres and `lights` lights, with why.
    pub fn on(self, b: &AnyBackend, spheres: usize, lights: usize) -> (Pipeline, Option<String>) {
        match self {
            PipelineChoice::Auto => {
                let (p, why) = choose_pipeline(b.kind(), b.layout(), spheres, lights);
                match b.fused_refused(spheres, lights) {
                    Some(refused) if p == Pipeline::Fused => (Pipeline::Split, Some(refused)),
                    _ => (p, Some(why)),
                }
            }
            PipelineChoice::Given(p) => (p, None),
        }
    }
}

impl clap::ValueEnum for PipelineChoice {
    fn value_variants<'a>() -> &'a [Self] {
        &Self::VALUES
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        let help = match self {
            PipelineChoice::Auto => {
                "Split or fused, the faster on the backend for the scene's spheres, lights \
                 and layout; the command says which"
            }
            PipelineChoice::Given(Pipeline::Split) => {
                "The paper's kernels: intersect, shadows, lighting and reflect, one launch each"
            }
            PipelineChoice::Given(Pipeline::Fused) => {
                "One kernel per bounce doing all four; still one layer per bounce"
            }
            PipelineChoice::Given(Pipeline::Mega) => {
                "One kernel per frame, composited forward: the comparator"
            }
        };
        Some(clap::builder::PossibleValue::new(self.name()).help(help))
    }
}

/// The pipeline `--pipeline auto` takes on `backend` (an opened backend's kind) with
/// `layout` for `spheres` spheres and `lights` lights, and why. From docs/bench/*.json:
/// on the CPU and on wgpu fused is faster than split on every scene with the naive
/// layout, on CUDA on every scene (its fused bounce traces a pixel's shadow rays before
/// shading; docs/performance.md, "Choices, and why each stands"); wgpu's shared-memory
/// layouts keep split above [`FUSED_MAX_WORK`]. The CPU's and CUDA's fused bounce walk the flat sphere list (no hierarchy), so with the bvh layout they
/// keep split, which walks it. Fused supports `--compact on` and `--accumulate forward`
/// on every backend, so neither changes the choice.
pub fn choose_pipeline(
    backend: BackendKind,
    layout: Layout,
    spheres: usize,
    lights: usize,
) -> (Pipeline, String) {
    let work = spheres * (lights + 1);
    let bound = |on: &str| match work <= FUSED_MAX_WORK {
        true => (
            Pipeline::Fused,
            format!(
                "{spheres} spheres x {} <= {FUSED_MAX_WORK} on {on}",
                lights + 1
            ),
        ),
        false => (
            Pipeline::Split,
            format!(
                "{spheres} spheres x {} > {FUSED_MAX_WORK} on {on}",
                lights + 1
            ),
        ),
    };
    match backend {
        BackendKind::Cpu | BackendKind::Cuda if layout == Layout::Bvh => (
            Pipeline::Split,
            format!(
                "the bvh layout on {}: the fused bounce walks no hierarchy",
                backend.name()
            ),
        ),
        BackendKind::Cpu => (Pipeline::Fused, "the sphere loop on the CPU".to_string()),
        BackendKind::Cuda => (Pipeline::Fused, "the flat sphere list on CUDA".to_string()),
        BackendKind::Wgpu if matches!(layout, Layout::Incremental | Layout::Hybrid) => {
            bound(&format!("wgpu, {} layout", layout.name()))
        }
        BackendKind::Wgpu => (
            Pipeline::Fused,
            format!("the {} layout on wgpu", layout.name()),
        ),
        BackendKind::Auto => (Pipeline::Split, "no backend opened".to_string()),
    }
}

impl AnyBackend {
    /// The layout the backend runs: the CPU's one sphere loop stands for the paper's three
    /// (naive).
    pub fn layout(&self) -> Layout {
        match self {
            AnyBackend::Cpu(b) if b.bvh => Layout::Bvh,
            AnyBackend::Cpu(_) => Layout::Naive,
            #[cfg(feature = "cuda")]
            AnyBackend::Cuda(b) => b.backend.layout(),
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => b.backend.engine().layout(),
        }
    }

    /// Why this backend would refuse the fused bounce for `spheres` spheres and `lights`
    /// lights (a wgpu driver that bounds shader loops, below the loop count of one fused
    /// invocation), or None where it runs it.
    pub fn fused_refused(&self, spheres: usize, lights: usize) -> Option<String> {
        match self {
            #[cfg(feature = "wgpu")]
            AnyBackend::Wgpu(b) => {
                let clamp = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
                let (iterations, budget) = b
                    .backend
                    .engine()
                    .fused_past_budget(clamp(spheres), clamp(lights))?;
                Some(format!(
                    "fused would run {iterations} loop iterations per invocation, and this \
                     adapter's driver stops every shader loop after {budget}; split runs the \
                     sphere list in ranges"
                ))
            }
            _ => {
                let _ = (spheres, lights);
                None
            }
        }
    }

    /// [`AnyBackend::set_pipeline`] with `choice` resolved for a scene of `spheres`
    /// spheres and `lights` lights; for auto, returns what it chose and why.
    pub fn set_pipeline_for(
        &mut self,
        choice: PipelineChoice,
        spheres: usize,
        lights: usize,
    ) -> Result<Option<String>, BackendError> {
        let (pipeline, why) = choice.on(self, spheres, lights);
        self.set_pipeline(pipeline)?;
        Ok(why.map(|why| format!("--pipeline auto: {} ({why})", pipeline.name())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (spheres, lights) of the bench scene `name` (scenes/NAME.toml).
    fn counts(name: &str) -> (usize, usize) {
        let path = format!("{}/../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let s = crate::scene::load(std::path::Path::new(&path)).unwrap();
        (s.spheres.len(), s.lights.len())
    }

    #[test]
    fn the_bench_scenes_lie_either_side_of_the_bound() {
        let work = |(s, l): (usize, usize)| s * (l + 1);
        assert!(work(counts("matte")) <= FUSED_MAX_WORK);
        assert!(work(counts("paper51")) > FUSED_MAX_WORK);
    }

    fn pick(b: BackendKind, l: Layout, (s, n): (usize, usize)) -> Pipeline {
        choose_pipeline(b, l, s, n).0
    }

    #[test]
    fn cuda_takes_fused_over_the_flat_list() {
        let [paper51, matte, sparse, mirrors] =
            ["paper51", "matte", "sparse", "mirrors"].map(counts);
        for s in [paper51, matte, sparse, mirrors, (1, 0), (10_000, 8)] {
            for l in [Layout::Naive, Layout::Incremental, Layout::Hybrid] {
                assert_eq!(pick(BackendKind::Cuda, l, s), Pipeline::Fused);
            }
        }
    }

    #[test]
    fn wgpu_takes_fused_but_for_its_shared_layouts_above_the_bound() {
        let [paper51, matte, sparse, mirrors] =
            ["paper51", "matte", "sparse", "mirrors"].map(counts);
        for s in [paper51, matte, sparse, mirrors] {
            assert_eq!(pick(BackendKind::Wgpu, Layout::Naive, s), Pipeline::Fused);
            assert_eq!(pick(BackendKind::Wgpu, Layout::Bvh, s), Pipeline::Fused);
        }
        for l in [Layout::Incremental, Layout::Hybrid] {
            assert_eq!(pick(BackendKind::Wgpu, l, paper51), Pipeline::Split);
            assert_eq!(pick(BackendKind::Wgpu, l, matte), Pipeline::Fused);
        }
    }

    #[test]
    fn the_cpu_takes_fused_but_with_the_bvh() {
        let [paper51, matte, sparse, mirrors] =
            ["paper51", "matte", "sparse", "mirrors"].map(counts);
        for s in [paper51, matte, sparse, mirrors] {
            assert_eq!(pick(BackendKind::Cpu, Layout::Naive, s), Pipeline::Fused);
            assert_eq!(pick(BackendKind::Cpu, Layout::Bvh, s), Pipeline::Split);
            assert_eq!(pick(BackendKind::Cuda, Layout::Bvh, s), Pipeline::Split);
        }
    }

    #[test]
    fn auto_never_takes_mega_and_says_why() {
        let [paper51, matte] = ["paper51", "matte"].map(counts);
        for b in [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu] {
            for l in Layout::ALL {
                for s in [paper51, matte, (0, 0), (10_000, 8)] {
                    let (p, why) = choose_pipeline(b, l, s.0, s.1);
                    assert_ne!(p, Pipeline::Mega);
                    assert!(!why.is_empty());
                }
            }
        }
        assert_eq!(PipelineChoice::default(), PipelineChoice::Auto);
        assert!(!PipelineChoice::Auto.is_mega());
        assert!(PipelineChoice::from(Pipeline::Mega).is_mega());
    }
}
