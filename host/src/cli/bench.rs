//! `strata bench`: the paper's table. Every configuration (the sequential reference,
//! Algorithm 2, the layered CPU backend, each GPU backend in each layout) is rendered
//! repeatedly after a warm-up; each row gives its times, its speedup over the reference
//! measured in the same run, and its error against the f64 reference. `--json` keeps the
//! rows, `--report` turns them into markdown and plots, `--sweep` adds the scaling sweeps.

use std::path::{Path, PathBuf};

use anyhow::Context;
use strata::backend::{
    choose_layout, Accumulate, BackendKind, Compact, Layout, LayoutChoice, Pipeline,
    PipelineChoice, Precision,
};
use strata::bench::config::{self, Algo, Config};
use strata::bench::peer::{self, PeerSpec};
use strata::bench::record::{Machine, SceneInfo, Speedup};
use strata::bench::run::{self, Counts, Job, Plan, Progress};
use strata::bench::{peer_scene, record, sweep, ErrorStats, Row, Summary, Sweep};
use strata::reference::recursive;
use strata::scene::gpu::GpuScene;
use strata::scene::Scene;

use super::render::{load_scene, scene_summary, Algorithm};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SweepKind {
    /// 0..=16, 24, 32, 64 bounces; error against the converged 256-bounce f64 image.
    Bounces,
    /// Image widths 256 .. 8192 (the scene's aspect ratio kept).
    Resolution,
    /// 8 .. 4096 random spheres at the scene's size and bounces.
    Spheres,
    /// SPD's sphereflake of sizes 1 .. 6 (10 to 597,871 spheres; `--sweep-values` gives
    /// the sizes) at the scene's size and bounces, under the name "sphereflake".
    Balls,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ConfigSet {
    /// Every configuration; GPU backends that cannot be opened are skipped with a note.
    All,
}

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files (TOML, docs/spec.md); each gets its own table.
    #[arg(required = true)]
    pub scene: Vec<PathBuf>,
    /// Backends of the layered rows (repeatable); a named backend that cannot be opened
    /// is an error. Without --backend, --layout and --algorithm every configuration runs
    /// (GPU backends that cannot be opened are skipped, with a line on stderr).
    #[arg(long, value_enum)]
    pub backend: Vec<BackendKind>,
    /// Algorithms (repeatable); the recursive reference always runs as the baseline.
    #[arg(long, value_enum)]
    pub algorithm: Vec<Algorithm>,
    /// Sphere layouts of the layered rows (repeatable: naive, incremental, hybrid, bvh;
    /// the CPU has naive and bvh); default: the one `--layout auto` takes on each backend
    /// for the scene, as `render` does.
    #[arg(long, value_enum)]
    pub layout: Vec<LayoutChoice>,
    /// Pipelines of the layered rows (repeatable); default: split (auto is refused: a
    /// row names what it times).
    #[arg(long, value_enum)]
    pub pipeline: Vec<PipelineChoice>,
    /// Accumulations of the layered rows (repeatable: stack, forward); default: stack.
    /// The mega pipeline's rows are always forward.
    #[arg(long, value_enum)]
    pub accumulate: Vec<Accumulate>,
    /// Compaction of the layered rows (repeatable: `--compact off --compact on` times
    /// both); default: off.
    #[arg(long, value_enum)]
    pub compact: Vec<Compact>,
    /// Also time each layered row reading back the 8-bit image (quantised on the device),
    /// as `render` does when only a PNG is asked for.
    #[arg(long)]
    pub rgb8: bool,
    /// Also time each layered row on these devices of its backend at once, as
    /// `render --devices` (a row named devices=LIST beside the one-device row).
    #[arg(long, value_name = "all|0,2,3", value_parser = devices_list)]
    pub devices: Option<String>,
    /// The --band-rows of the --devices rows.
    #[arg(long, value_name = "ROWS", requires = "devices", value_parser = clap::value_parser!(u32).range(1..))]
    pub band_rows: Option<u32>,
    /// Sphere-test precisions of the layered rows (repeatable: f32, f64); default: the
    /// one `--precision auto` takes for the scene, as `render` does.
    #[arg(long, value_enum)]
    pub precision: Vec<Precision>,
    /// Tolerances of the bounce cut-off of the layered rows (repeatable, or
    /// comma-separated; 0: exact, the default); each is one more row per configuration.
    #[arg(long, value_delimiter = ',', value_parser = super::render::tolerance_parser)]
    pub tolerance: Vec<f64>,
    /// Kernels of the layered rows: on (specialised for the scene's plan, the default),
    /// off (the general kernels), or both (repeatable).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub specialise: Vec<super::render::Switch>,
    /// A named set of configurations instead of --backend/--layout/--algorithm.
    #[arg(long, value_enum)]
    pub configs: Option<ConfigSet>,
    /// Timed renders per configuration (the paper times 30).
    #[arg(long, allow_negative_numbers = true, default_value_t = 30)]
    pub renders: usize,
    /// Untimed renders before them (module load, allocation, caches).
    #[arg(long, allow_negative_numbers = true, default_value_t = 1)]
    pub warmup: usize,
    /// Timed renders of the recursive reference (slow: one thread, f64).
    #[arg(long, allow_negative_numbers = true, default_value_t = 5)]
    pub reference_renders: usize,
    /// Skip the recursive reference (and the errors against it) where pixels x spheres x
    /// (bounces + 1) exceeds this.
    #[arg(long, default_value_t = 2.5e8)]
    pub reference_max_work: f64,
    /// Reflections after the primary hit, instead of the scene's max_bounces (0 ..= 1024).
    #[arg(long, allow_negative_numbers = true, value_parser = super::render::bounces_parser())]
    pub bounces: Option<u32>,
    /// Scaling sweeps to run as well (repeatable).
    #[arg(long, value_enum)]
    pub sweep: Vec<SweepKind>,
    /// The points of the sweeps instead of their defaults (comma-separated).
    #[arg(long, value_delimiter = ',')]
    pub sweep_values: Vec<u64>,
    /// Count the sphere and shadow tests of a frame (the floor) for each scene.
    #[arg(long)]
    pub count: bool,
    /// A peer program to run on each scene beside strata, checked against the f64
    /// reference first (repeatable; protocol: host/src/bench/peer.rs, peers: bench/peers/).
    #[arg(long, value_name = "NAME=CMD")]
    pub peer: Vec<PeerSpec>,
    /// Least fraction of a peer's pixels within 1/255 of the reference for it to be timed.
    #[arg(long, default_value_t = 0.99)]
    pub peer_min_within: f64,
    /// The GPU's measured FP32 rate and bandwidth (the JSON bench/peers/cuda/floor.cu
    /// prints), recorded in every row's machine for the floor.
    #[arg(long, value_name = "FILE")]
    pub floor: Option<PathBuf>,
    /// Write every row as JSON (one object per configuration and sweep point).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also write the markdown tables and plots of this run into DIR (as `strata report`).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
}

/// The configurations the options select for `scene` at `bounces`.
pub fn select(a: &BenchArgs, scene: &Scene, bounces: u32) -> anyhow::Result<Vec<Config>> {
    if a.configs == Some(ConfigSet::All)
        || (a.backend.is_empty()
            && a.layout.is_empty()
            && a.algorithm.is_empty()
            && a.pipeline.is_empty()
            && a.accumulate.is_empty()
            && a.precision.is_empty()
            && a.compact.is_empty()
            && a.tolerance.is_empty()
            && a.specialise.is_empty()
            && !a.rgb8)
    {
        return Ok(config::all(bounces));
    }
    if a.accumulate.contains(&Accumulate::Auto) {
        anyhow::bail!("--accumulate auto means nothing to bench: name stack or forward");
    }
    if a.compact.contains(&Compact::Auto) {
        anyhow::bail!("--compact auto means nothing to bench: name off or on");
    }
    if a.precision.contains(&Precision::Auto) {
        anyhow::bail!("--precision auto means nothing to bench: name f32 or f64");
    }
    if a.backend.contains(&BackendKind::Auto) {
        anyhow::bail!("--backend auto means nothing to bench: name cpu, cuda or wgpu");
    }
    if a.layout.contains(&LayoutChoice::Auto) {
        anyhow::bail!(
            "--layout auto means nothing to bench: name naive, incremental, hybrid or bvh"
        );
    }
    if a.pipeline.contains(&PipelineChoice::Auto) {
        anyhow::bail!("--pipeline auto means nothing to bench: name split, fused or mega");
    }
    let algorithms = if a.algorithm.is_empty() {
        vec![Algorithm::Layered]
    } else {
        a.algorithm.clone()
    };
    // The options rule `render` follows: a --backend or --layout that no selected row
    // would use is refused rather than ignored.
    let layered = algorithms.contains(&Algorithm::Layered);
    let cpu_only = algorithms
        .iter()
        .copied()
        .find(|&x| x != Algorithm::Layered);
    match (layered, cpu_only) {
        (false, Some(algo)) => {
            for &kind in &a.backend {
                super::options::check(algo, kind, &a.layout)?;
            }
            super::options::check(algo, BackendKind::Cpu, &a.layout)?;
        }
        _ if !a.backend.is_empty() && a.backend.iter().all(|&k| k == BackendKind::Cpu) => {
            super::options::check(Algorithm::Layered, BackendKind::Cpu, &a.layout)?;
        }
        _ => {}
    }
    if let (false, Some(&p), Some(algo)) = (layered, a.precision.first(), cpu_only) {
        anyhow::bail!(
            "--precision {} applies to --algorithm layered only; {}",
            p.name(),
            super::render::own_precision(algo)
        );
    }
    if let (false, Some(&compact)) = (layered, a.compact.first()) {
        anyhow::bail!(
            "--compact {} applies to --algorithm layered only",
            compact.name()
        );
    }
    let mut out = vec![Config::recursive(bounces)];
    for algo in algorithms {
        match algo {
            Algorithm::Recursive => {}
            Algorithm::Naive => out.push(Config::naive(bounces)),
            Algorithm::Layered => {
                let backends = if a.backend.is_empty() {
                    vec![BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu]
                } else {
                    a.backend.clone()
                };
                let given: Vec<Layout> = a
                    .layout
                    .iter()
                    .map(|l| l.resolve(BackendKind::Auto, 0))
                    .collect();
                let accumulates = if a.accumulate.is_empty() {
                    vec![Accumulate::Stack]
                } else {
                    a.accumulate.clone()
                };
                let pipelines = if a.pipeline.is_empty() {
                    vec![Pipeline::Split]
                } else {
                    a.pipeline
                        .iter()
                        .filter_map(|p| match p {
                            PipelineChoice::Given(p) => Some(*p),
                            PipelineChoice::Auto => None,
                        })
                        .collect()
                };
                let precisions = if a.precision.is_empty() {
                    vec![Precision::Auto.resolve(scene, bounces)]
                } else {
                    a.precision.clone()
                };
                let compacts = if a.compact.is_empty() {
                    vec![Compact::Off]
                } else {
                    a.compact.clone()
                };
                for kind in backends {
                    // By default the layout `render` takes there; the CPU's one sphere
                    // loop serves the paper's three layouts.
                    let layouts: Vec<Layout> = match (kind, given.is_empty()) {
                        (_, true) => vec![choose_layout(kind, scene.spheres.len()).0],
                        (BackendKind::Cpu, false) if given.contains(&Layout::Bvh) => {
                            vec![Layout::Naive, Layout::Bvh]
                        }
                        (BackendKind::Cpu, false) => vec![Layout::Naive],
                        (_, false) => given.clone(),
                    };
                    for &l in &layouts {
                        // Mega, and the fused pipeline on the CPU and CUDA, read the spheres
                        // as the naive layout does (the CPU's loop); wgpu's fused bounce
                        // finds the closest hit in each layout, as its intersect does.
                        let fused = kind == BackendKind::Wgpu || l == Layout::Naive;
                        let mega = l == Layout::Naive;
                        let pipelines = pipelines.iter().filter(|&&p| match p {
                            Pipeline::Split => true,
                            Pipeline::Fused => fused,
                            Pipeline::Mega => mega,
                        });
                        for (&p, &precision) in
                            pipelines.flat_map(|p| precisions.iter().map(move |q| (p, q)))
                        {
                            for &acc in &accumulates {
                                let c = Config::layered(kind, l, bounces)
                                    .with_pipeline(p)
                                    .with_precision(precision)
                                    .with_accumulate(acc);
                                for c in plan_variants(a, c).into_iter().flat_map(|c| {
                                    compacts.iter().map(move |&x| c.clone().with_compact(x))
                                }) {
                                    if a.rgb8 {
                                        out.push(c.clone().rgb8());
                                    }
                                    out.push(c);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    if let Some(list) = &a.devices {
        let on_devices: Vec<Config> = out
            .iter()
            .filter(|c| c.algo == strata::bench::Algo::Layered)
            .map(|c| c.clone().with_devices(list, a.band_rows))
            .collect();
        out.extend(on_devices);
    }
    // Mega is forward whatever --accumulate says: one row each. Compaction applies to
    // the stack only (forward traces every pixel), so forward rows are not compacted.
    let mut seen = std::collections::HashSet::new();
    out.retain(|c| seen.insert(c.name()));
    out.retain(|c| c.compact_kind() == Compact::Off || c.accumulate_kind() == Accumulate::Stack);
    Ok(out)
}

/// `--devices`, checked as `render --devices` checks it, kept as written.
fn devices_list(s: &str) -> Result<String, String> {
    strata::backend::devices::parse_devices(s).map(|_| s.trim().to_string())
}

/// `c` at each of `--tolerance` and `--specialise` (by default: exact, specialised).
fn plan_variants(a: &BenchArgs, c: Config) -> Vec<Config> {
    let tolerances = if a.tolerance.is_empty() {
        vec![0.0]
    } else {
        a.tolerance.clone()
    };
    let kernels = if a.specialise.is_empty() {
        vec![super::render::Switch::On]
    } else {
        a.specialise.clone()
    };
    let mut out = Vec::new();
    for &t in &tolerances {
        for &k in &kernels {
            let v = c.clone().with_tolerance(t);
            out.push(match k {
                super::render::Switch::On => v,
                super::render::Switch::Off => v.general(),
            });
        }
    }
    out
}

fn ms(s: Option<Summary>) -> String {
    match s {
        Some(s) => format!(
            "{:9.3} {:9.3} {:9.3} {:9.3}",
            s.median, s.mean, s.min, s.max
        ),
        None => format!("{:>9} {:>9} {:>9} {:>9}", "-", "-", "-", "-"),
    }
}

fn opt(x: Option<f64>, w: usize, p: usize) -> String {
    x.map_or(format!("{:>w$}", "-"), |v| format!("{v:w$.p$}"))
}

fn sci(x: Option<f64>) -> String {
    x.map_or(format!("{:>9}", "-"), |v| format!("{v:9.2e}"))
}

/// The table of `rows` on stdout.
fn print_rows(rows: &[Row]) {
    // One floor for every layered row, unless they differ (`--specialise off` scans the
    // spheres a specialised row skips): then each row's that differs from the last shown.
    let mut floors = rows.iter().filter_map(|r| r.counts);
    let one_floor = floors
        .next()
        .is_some_and(|first| floors.all(|c| c == first));
    let mut floor_shown: Option<Counts> = None;
    println!(
        "{:<32} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7} {:>9} {:>9} {:>7} {:>9} {:>9}",
        "configuration", "wall med", "mean", "min", "max", "dev med", "mean", "min", "max",
        "x wall", "x dev", "rmse", "max abs", "psnr", "<=1/255", "flip"
    );
    for r in rows {
        let e = r.error;
        println!(
            "{:<32} {} {} {} {} {} {} {} {} {}",
            if r.peer {
                format!("{} (peer)", r.config)
            } else {
                r.config.clone()
            },
            ms(r.wall_ms),
            ms(r.device_ms),
            opt(r.speedup.wall, 7, 1),
            opt(r.speedup.device, 7, 1),
            sci(e.and_then(|e| e.rmse)),
            sci(e.and_then(|e| e.max_abs)),
            opt(e.and_then(|e| e.psnr), 7, 1),
            e.map_or(format!("{:>9}", "-"), |e| format!(
                "{:8.4}%",
                e.within_1_255 * 100.0
            )),
            sci(e.and_then(|e| e.flip_mean)),
        );
        if let Some(n) = &r.note {
            println!("  ({n})");
        }
        if let Some(c) = r.counts.filter(|&c| floor_shown != Some(c)) {
            if !(one_floor && floor_shown.is_some()) {
                println!(
                    "  floor ({}): {} rays, {} sphere tests, {} shadow rays, {} shadow tests per frame",
                    if one_floor { "every layered row" } else { "from this row" },
                    c.rays,
                    c.sphere_tests,
                    c.shadow_rays,
                    c.shadow_tests
                );
            }
            floor_shown = Some(c);
        }
    }
}

fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// The jobs of one scene: the scene itself, and each sweep's points.
fn jobs_of(
    a: &BenchArgs,
    name: &str,
    scene: &Scene,
    bounces: u32,
    progress_total: &mut Vec<(String, Scene, u32, Option<Sweep>, bool)>,
) {
    let values = |default: &[u64]| -> Vec<u64> {
        if a.sweep_values.is_empty() {
            default.to_vec()
        } else {
            a.sweep_values.clone()
        }
    };
    if a.sweep.is_empty() {
        progress_total.push((name.to_string(), scene.clone(), bounces, None, false));
    }
    for kind in &a.sweep {
        match kind {
            SweepKind::Bounces => {
                for b in values(&sweep::BOUNCES.map(u64::from)) {
                    let sweep = Sweep {
                        kind: "bounces".into(),
                        value: b,
                    };
                    progress_total.push((
                        name.to_string(),
                        scene.clone(),
                        b as u32,
                        Some(sweep),
                        true,
                    ));
                }
            }
            SweepKind::Resolution => {
                for w in values(&sweep::RESOLUTIONS.map(u64::from)) {
                    let sweep = Sweep {
                        kind: "resolution".into(),
                        value: w,
                    };
                    progress_total.push((
                        name.to_string(),
                        sweep::at_width(scene, w as u32),
                        bounces,
                        Some(sweep),
                        false,
                    ));
                }
            }
            SweepKind::Spheres => {
                for n in values(&sweep::SPHERES.map(|n| n as u64)) {
                    let sweep = Sweep {
                        kind: "spheres".into(),
                        value: n,
                    };
                    let s = sweep::spheres(n as usize, scene.width, scene.height, bounces, 51);
                    progress_total.push(("random-spheres".into(), s, bounces, Some(sweep), false));
                }
            }
            SweepKind::Balls => {
                for size in values(&sweep::BALLS_SIZES.map(u64::from)) {
                    let s = sweep::balls(size as u32, scene.width, scene.height, bounces);
                    let sweep = Sweep {
                        kind: "spheres".into(),
                        value: s.spheres.len() as u64,
                    };
                    progress_total.push(("sphereflake".into(), s, bounces, Some(sweep), false));
                }
            }
        }
    }
}

/// What bench/peers/cuda/floor.cu prints.
#[derive(serde::Deserialize)]
struct FloorFile {
    fp32_gflops: Option<f64>,
    bandwidth_gbs: Option<f64>,
}

fn scene_info(scene: &Scene) -> SceneInfo {
    SceneInfo {
        width: scene.width,
        height: scene.height,
        spheres: scene.spheres.len(),
        lights: scene.lights.len(),
    }
}

/// A peer's row with no figures, and why.
fn failed_peer_row(
    p: &PeerSpec,
    name: &str,
    scene: &Scene,
    bounces: u32,
    a: &BenchArgs,
    why: String,
) -> Row {
    Row {
        scene: name.to_string(),
        scene_info: scene_info(scene),
        config: format!("{}/b{bounces}", p.name),
        config_detail: None,
        peer: true,
        renders: 0,
        warmup: a.warmup,
        device_ms: None,
        wall_ms: None,
        stages_ms: Default::default(),
        speedup: Speedup::default(),
        error: None,
        error_against: None,
        machine: Machine::host(),
        sweep: None,
        counts: None,
        tree_rays: None,
        note: Some(why),
    }
}

/// Runs peer `p` on `scene`: once to check its image against the reference, then timed.
fn peer_row(
    a: &BenchArgs,
    p: &PeerSpec,
    name: &str,
    scene: &Scene,
    bounces: u32,
    reference: Option<&strata::image_io::Image>,
) -> anyhow::Result<Row> {
    let dir = tempfile::tempdir().context("a folder for the peer's files")?;
    let txt = dir.path().join("scene.txt");
    let text = peer_scene::text(&GpuScene::new(scene, bounces));
    strata::image_io::write_atomic(&txt, |w| w.write_all(text.as_bytes()))?;
    let against = format!(
        "recursive f64 reference, {}",
        super::plural(bounces as usize, "bounce")
    );
    if let Some(reference) = reference {
        let check = peer::run(p, &txt, dir.path(), 1, 0)?;
        let e = ErrorStats::new(&check.image, reference).context("the peer's image")?;
        if e.within_1_255 < a.peer_min_within {
            let mut r = failed_peer_row(
                p,
                name,
                scene,
                bounces,
                a,
                format!(
                    "failed the check: {:.4}% of pixels within 1/255 of the reference (needs {:.2}%): not timed",
                    e.within_1_255 * 100.0,
                    a.peer_min_within * 100.0
                ),
            );
            r.error = Some(e);
            r.error_against = Some(against);
            return Ok(r);
        }
    }
    let out = peer::run(p, &txt, dir.path(), a.renders, a.warmup)?;
    let mut r = failed_peer_row(p, name, scene, bounces, a, String::new());
    r.note = None;
    r.renders = a.renders;
    r.device_ms = Summary::of_ms(&out.times.device_ms);
    r.wall_ms = Summary::of_ms(&out.times.wall_ms);
    r.machine.card = out.times.device.clone();
    if let Some(reference) = reference {
        r.error = Some(ErrorStats::new(&out.image, reference).context("the peer's image")?);
        r.error_against = Some(against);
    } else {
        r.note = Some("no reference at this size: not checked".into());
    }
    Ok(r)
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.renders > 0, "--renders must be at least 1");
    anyhow::ensure!(
        a.reference_renders > 0,
        "--reference-renders must be at least 1"
    );
    for &v in &a.sweep_values {
        anyhow::ensure!(v <= 16384, "--sweep-values {v}: at most 16384");
        let max = strata::scene::balls::MAX_SIZE as u64;
        anyhow::ensure!(
            !a.sweep.contains(&SweepKind::Balls) || (1..=max).contains(&v),
            "--sweep-values {v}: the sphereflake's sizes are 1 ..= {max}"
        );
    }
    // Every output checked before any work, so a bad path fails at once and no input
    // (a scene, the floor file) can be written over.
    let mut inputs: Vec<&Path> = a.scene.iter().map(PathBuf::as_path).collect();
    inputs.extend(a.floor.as_deref());
    if let Some(path) = &a.json {
        strata::outputs::check(&[path.as_path()], &inputs)?;
    }
    if let Some(dir) = &a.report {
        super::report::check_report(dir, "benchmarks.md", &inputs)?;
    }
    // Load every scene before any work, so a bad file fails at once.
    let mut loaded = Vec::new();
    for path in &a.scene {
        let (scene, bounces) = load_scene(path, a.bounces)?;
        let rows = select(&a, &scene, bounces)?;
        super::glass::refuse_bench(&scene, path, &rows, !a.peer.is_empty())?;
        loaded.push((stem(path), scene, bounces));
    }
    let floor: Option<FloorFile> = match &a.floor {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("--floor: reading {}", path.display()))?;
            Some(serde_json::from_str(&text).with_context(|| {
                format!(
                    "--floor {}: not the JSON of bench/peers/cuda/floor.cu",
                    path.display()
                )
            })?)
        }
        None => None,
    };
    let plan = Plan {
        renders: a.renders,
        warmup: a.warmup,
        reference_renders: a.reference_renders,
        reference_max_work: a.reference_max_work,
        strict: !a.backend.is_empty() && a.configs.is_none(),
    };
    let mut jobs = Vec::new();
    for (name, scene, bounces) in &loaded {
        jobs_of(&a, name, scene, *bounces, &mut jobs);
    }
    let total: u64 = jobs
        .iter()
        .map(|(_, s, b, _, _)| Ok(run::planned_renders(&select(&a, s, *b)?, &plan)))
        .sum::<anyhow::Result<u64>>()?;
    let mut progress = Progress::new(total);
    let mut all_rows = Vec::new();
    // The converged image of the bounce sweep, per scene.
    let mut converged: Vec<(String, strata::image_io::Image)> = Vec::new();
    let mut last_header = String::new();
    for (name, scene, bounces, sweep, against_converged) in &jobs {
        let header = match sweep {
            None => format!(
                "# {name}: {}; {} after {} warm-up (reference: {})",
                scene_summary(scene, *bounces),
                super::plural(a.renders, "render"),
                a.warmup,
                a.reference_renders
            ),
            Some(s) => format!(
                "# {name}: sweep over {} ({})",
                s.kind,
                scene_summary(scene, *bounces)
            ),
        };
        if *against_converged && !converged.iter().any(|(n, _)| n == name) {
            progress.println(&format!(
                "strata bench: {name}: rendering the converged image ({} bounces, f64)",
                sweep::CONVERGED_BOUNCES
            ));
            converged.push((
                name.clone(),
                recursive::render(scene, sweep::CONVERGED_BOUNCES),
            ));
        }
        let against = against_converged
            .then(|| converged.iter().find(|(n, _)| n == name))
            .flatten()
            .map(|(_, im)| {
                (
                    im,
                    format!(
                        "recursive f64, {} bounces (converged)",
                        sweep::CONVERGED_BOUNCES
                    ),
                )
            });
        let job = Job {
            name,
            scene,
            bounces: *bounces,
            sweep: sweep.clone(),
            against,
        };
        let configs = select(&a, scene, *bounces)?;
        let mut rows = run::run_job(&job, &configs, &plan, &mut progress)?;
        if a.count && sweep.is_none() {
            // Per `--specialise`: the specialised kernels skip the spheres the plan proved
            // unable to block a light (GpuScene::kernel_lights).
            let mut counted: Vec<(bool, Counts)> = Vec::new();
            for r in rows.iter_mut() {
                let Some(c) = r.config_detail.as_ref().filter(|c| c.algo == Algo::Layered) else {
                    continue;
                };
                let counts = match counted.iter().find(|(s, _)| *s == c.specialise) {
                    Some((_, counts)) => *counts,
                    None => {
                        let mut gpu = GpuScene::new(scene, *bounces);
                        gpu.specialise = c.specialise;
                        let counts = Counts::of(&gpu);
                        counted.push((c.specialise, counts));
                        counts
                    }
                };
                r.counts = Some(counts);
            }
        }
        if sweep.is_none() && !a.peer.is_empty() {
            let reference_wall = rows
                .iter()
                .find(|r| {
                    r.config_detail
                        .as_ref()
                        .is_some_and(|c| c.algo == Algo::Recursive)
                })
                .and_then(|r| r.wall_ms.map(|s| s.median));
            let reference = plan
                .reference_runs(scene, *bounces)
                .then(|| recursive::render(scene, *bounces));
            for p in &a.peer {
                progress.println(&format!("strata bench: {name}: peer {}", p.name));
                let r = peer_row(&a, p, name, scene, *bounces, reference.as_ref()).unwrap_or_else(
                    |e| failed_peer_row(p, name, scene, *bounces, &a, format!("{e:#}")),
                );
                rows.push(r);
            }
            run::set_speedups(&mut rows, reference_wall);
        }
        progress.bar_suspend(|| {
            if header != last_header {
                println!("{header}");
            }
            if let Some(s) = sweep {
                println!("## {} = {}", s.kind, s.value);
            }
            print_rows(&rows);
        });
        last_header = header;
        if let Some(fl) = &floor {
            for r in rows.iter_mut() {
                r.machine.fp32_gflops = fl.fp32_gflops;
                r.machine.bandwidth_gbs = fl.bandwidth_gbs;
            }
        }
        all_rows.extend(rows);
    }
    progress.finish();
    println!(
        "(milliseconds; dev = the backend's own device timing, where it has one; x = speedup over the\n recursive reference's median wall time; errors against the f64 reference unless a sweep says otherwise)"
    );
    if let Some(path) = &a.json {
        record::write(path, &all_rows, &inputs)?;
        eprintln!(
            "strata bench: {} -> {}",
            super::plural(all_rows.len(), "row"),
            path.display()
        );
    }
    if let Some(dir) = &a.report {
        super::report::write_report(&all_rows, dir, "benchmarks.md", "plots", None, &inputs)
            .context("writing the report")?;
    }
    Ok(())
}
