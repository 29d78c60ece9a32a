//! `strata check SCENE`: render with every available backend and layout and print each
//! one's error against the recursive f64 reference (Algorithm 1), each GPU backend's
//! layouts against each other, and wgpu against CUDA. Fails when any falls below the
//! tolerance, or when `--require-cuda` / `--require-wgpu` is given and that backend cannot
//! be opened (so a GPU check never passes by skipping).
//!
//! A row that misses the plain tolerance may still pass by the conditioned criterion
//! (host/src/conditioning.rs): the f64 reference rendered again with the camera moved a
//! few f32 ulps, to each corner of a box, tells which pixels are ill-conditioned (chaotic
//! mirror chains); the row is judged on the others, with no more pixels beyond 1/255 than
//! one such move makes.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use strata::backend::{
    Accumulate, AnyBackend, BackendKind, Compact, Layout, LayoutChoice, Pipeline, PipelineChoice,
    Precision,
};
use strata::conditioning::{self, Rule, Sensitivity};
use strata::image_io::Image;
use strata::metrics::{Comparison, Tolerance};
use strata::reference::recursive;
use strata::scene::gpu::GpuScene;

/// Most spheres for which `check` also runs the CPU's sphere loop (naive layout).
const CPU_SPHERE_LOOP_MAX: usize = 10_000;

#[derive(clap::Args)]
pub struct CheckArgs {
    /// The scene file (TOML; the format is in docs/spec.md).
    pub scene: PathBuf,
    /// Override the scene's max_bounces.
    #[arg(long, allow_negative_numbers = true, value_parser = super::render::bounces_parser())]
    pub bounces: Option<u32>,
    /// Least fraction of pixels within 1/255 of the reference that passes (in [0, 1]).
    /// A pixel that is NaN or infinite always fails.
    #[arg(long, default_value_t = 0.999, value_parser = super::fraction)]
    pub min_within: f64,
    /// Fail when the CUDA backend cannot be opened instead of reporting it skipped.
    #[arg(long)]
    pub require_cuda: bool,
    /// Fail when the wgpu backend cannot be opened instead of reporting it skipped.
    #[arg(long)]
    pub require_wgpu: bool,
    /// How every backend's main rows composite the bounces (default stack); the other
    /// accumulation and the megakernel are checked beside them on the naive layout.
    #[arg(long, value_enum, default_value_t = Accumulate::Stack)]
    pub accumulate: Accumulate,
    /// Whether every backend's rows trace only the live rays (auto, the default: as
    /// `render --compact auto` chooses per backend; the image is the same bit for bit).
    #[arg(long, value_enum, default_value_t = Compact::Auto)]
    pub compact: Compact,
    /// The sphere test's arithmetic on every backend (auto, the default: f64 where
    /// `strata info`'s rule says the scene needs it, as `render` takes it).
    #[arg(long, value_enum, default_value_t = Precision::Auto)]
    pub precision: Precision,
    /// Render the perturbed f64 reference (the camera moved one f32 ulp) up front and
    /// print every row's conditioned figures; by default it is rendered only once a row
    /// misses the plain tolerance.
    #[arg(long)]
    pub conditioning: bool,
    /// Check only these layouts (repeatable; default all four). The CPU's sphere loop,
    /// with its fused, accumulation and megakernel rows, stands for naive, incremental
    /// and hybrid; `auto` is not a layout to check.
    #[arg(long, value_enum)]
    pub layout: Vec<LayoutChoice>,
}

pub fn run(a: CheckArgs) -> anyhow::Result<()> {
    if a.layout.contains(&LayoutChoice::Auto) {
        anyhow::bail!(
            "--layout auto: check compares the layouts it names (naive, incremental, hybrid, bvh); \
             auto is one of them chosen per backend"
        );
    }
    let layouts: Vec<Layout> = Layout::ALL
        .into_iter()
        .filter(|&l| a.layout.is_empty() || a.layout.contains(&l.into()))
        .collect();
    // Options that cannot go together are refused before the reference is rendered.
    super::render::accumulate_for(Pipeline::Split.into(), Some(a.accumulate), a.compact)?;
    let (scene, bounces) = super::render::load_scene(&a.scene, a.bounces)?;
    let precision = a.precision.resolve(&scene, bounces);
    super::render::say_precision(&scene, bounces, a.precision);
    let gpu = precision.apply(&scene, GpuScene::new(&scene, bounces));
    let rule = Rule::check(a.min_within);
    say!(
        "check {}: {}, precision {}{}; pass: >= {:.2}% of pixels within 1/255 of the reference, none NaN or infinite, \
         or else the conditioned criterion for chaotic scenes (docs/spec.md)",
        a.scene.display(),
        super::render::scene_summary(&scene, bounces),
        precision.name(),
        if a.precision == Precision::Auto { " (auto)" } else { "" },
        a.min_within * 100.0,
    );
    let _activity = super::progress::Activity::start(&format!("check {}", a.scene.display()), None);
    super::progress::doing("the recursive f64 reference");
    let t = Instant::now();
    let reference = recursive::render(&scene, bounces);
    super::progress::step();
    say!(
        "  reference: recursive f64 ({:.2} s)",
        t.elapsed().as_secs_f64()
    );
    // The reference's sensitivity costs a second reference render: made when a row
    // first needs it, or up front with --conditioning.
    let mut sensitivity: Option<Sensitivity> = None;
    let sensitivity_of = |sensitivity: &mut Option<Sensitivity>| -> anyhow::Result<()> {
        if sensitivity.is_none() {
            super::progress::doing("the reference with the camera moved to 8 corners");
            let t = Instant::now();
            let s = Sensitivity::of(&scene, bounces, &reference, conditioning::CHECK_ULPS)
                .context("the perturbed reference")?;
            super::progress::step();
            say!(
                "  conditioning: the reference with the camera moved {} f32 ulps to each of 8 corners: {:.4}% of pixels beyond 1/255 \
                 in one move, {:.4}% in some (ill-conditioned); allowed beyond: {:.4}% ({:.2} s)",
                conditioning::CHECK_ULPS,
                s.one_move * 100.0,
                s.fraction * 100.0,
                rule.allowed_beyond(&s) * 100.0,
                t.elapsed().as_secs_f64()
            );
            if s.fraction > rule.max_ill {
                say!(
                    "  conditioning: more than {}% ill-conditioned: too chaotic for the conditioned criterion",
                    rule.max_ill * 100.0
                );
            }
            *sensitivity = Some(s);
        }
        Ok(())
    };
    if a.conditioning {
        sensitivity_of(&mut sensitivity)?;
    }

    let mut failed = Vec::new();
    let mut by_conditioning = Vec::new();
    let tolerance = Tolerance {
        min_within: Some(a.min_within),
        max_abs: None,
    };
    let mut row = |label: &str, image: &Image, against: &Image, what: &str| -> anyhow::Result<()> {
        let c = Comparison::new(image, against).context("comparing images")?;
        let plain = tolerance.failures(&c).is_empty();
        if !plain {
            sensitivity_of(&mut sensitivity)?;
        }
        let judged = sensitivity
            .as_ref()
            .map(|s| conditioning::judge(image, against, s, &rule))
            .transpose()
            .context("judging the image")?;
        let conditioned = judged.is_some_and(|j| j.passes);
        let verdict = match (plain, conditioned) {
            (true, _) => "PASS",
            (false, true) => "PASS",
            (false, false) => "FAIL",
        };
        let tail = judged.map_or(String::new(), |j| {
            format!(
                "  | conditioned {}: well-conditioned {:.4}% within, beyond {:.4}% (allowed {:.4}%), ill {:.4}%; passed by {}",
                if j.passes { "pass" } else { "fail" },
                j.well_within * 100.0,
                j.beyond * 100.0,
                j.allowed_beyond * 100.0,
                j.ill * 100.0,
                match (plain, conditioned) {
                    (true, _) => "plain",
                    (false, true) => "conditioned",
                    (false, false) => "neither",
                }
            )
        });
        say!("  {label:<18} vs {what:<10} {verdict}  {c}{tail}");
        if !plain && conditioned {
            by_conditioning.push(format!("{label} vs {what}"));
        }
        if !plain && !conditioned {
            failed.push(format!("{label} vs {what}"));
        }
        Ok(())
    };

    let acc = a.accumulate;
    let tree = if layouts.contains(&Layout::Bvh) {
        let mut cpu_bvh = AnyBackend::open(BackendKind::Cpu, Layout::Bvh)?;
        cpu_bvh.set_accumulate(acc);
        cpu_bvh.set_compact(a.compact);
        let tree = timed(&mut cpu_bvh, &gpu, "cpu bvh")?;
        row("cpu bvh", &tree, &reference, "reference")?;
        Some(tree)
    } else {
        None
    };
    let sphere_loop = layouts.iter().any(|l| l.is_paper());
    // The sphere loop on the CPU tests every sphere for every ray: left out where that
    // would take minutes (the bvh row above is the same image, bit for bit, when run).
    if sphere_loop && scene.spheres.len() <= CPU_SPHERE_LOOP_MAX {
        let mut cpu = AnyBackend::open(BackendKind::Cpu, Layout::Naive)?;
        cpu.set_accumulate(acc);
        cpu.set_compact(a.compact);
        let image = timed(&mut cpu, &gpu, "cpu")?;
        row("cpu layered", &image, &reference, "reference")?;
        if let Some(tree) = &tree {
            row("cpu bvh", tree, &image, "cpu layered")?;
        }
        if let Some(fused) = other_pipelines(&mut cpu, &gpu, "cpu", &image, &mut row)? {
            row("cpu fused", &fused, &reference, "reference")?;
        }
        accumulations(&mut cpu, &gpu, "cpu", acc, &image, &reference, &mut row)?;
    } else if sphere_loop {
        say!(
            "  cpu layered        left out: {} spheres > {CPU_SPHERE_LOOP_MAX} (the sphere loop would take minutes)",
            scene.spheres.len()
        );
    }

    let mut skipped = Vec::new();
    // The naive-layout image of each GPU backend that ran, for the cross-backend row.
    let mut firsts: Vec<(String, Image)> = Vec::new();
    for (kind, required) in [
        (BackendKind::Cuda, a.require_cuda),
        (BackendKind::Wgpu, a.require_wgpu),
    ] {
        let name = super::options::name(kind);
        let mut images: Vec<(String, Image)> = Vec::new();
        for &layout in &layouts {
            let label = format!("{name} {}", layout.name());
            match AnyBackend::open(kind, layout) {
                Ok(mut b) => {
                    b.set_accumulate(acc);
                    b.set_compact(a.compact);
                    let image = timed(&mut b, &gpu, &label)?;
                    row(&label, &image, &reference, "reference")?;
                    if layout == Layout::Naive {
                        if let Some(fused) = other_pipelines(&mut b, &gpu, &name, &image, &mut row)?
                        {
                            row(&format!("{name} fused"), &fused, &reference, "reference")?;
                        }
                    } else if kind == BackendKind::Wgpu && !gpu.glass() {
                        // CUDA's fused bounce reads the spheres as the naive layout does;
                        // wgpu's finds the closest hit as the layout's intersect does.
                        let fused = fused_vs_split(&mut b, &gpu, &label, &image, &mut row)?;
                        row(&format!("{label} fused"), &fused, &reference, "reference")?;
                    }
                    if layout == Layout::Naive {
                        accumulations(&mut b, &gpu, &name, acc, &image, &reference, &mut row)?;
                    }
                    images.push((label, image));
                }
                Err(e) if !required => {
                    say!("  {label:<18} SKIPPED: {e}");
                    skipped.push(label);
                }
                Err(e) => {
                    return Err(e)
                        .with_context(|| format!("--require-{name}: the {name} backend must open"))
                }
            }
        }
        if let Some(((first_label, first), rest)) = images.split_first() {
            for (label, image) in rest {
                row(label, image, first, first_label)?;
            }
            firsts.push((first_label.clone(), first.clone()));
        }
    }
    if let [(la, a), (lb, b)] = firsts.as_slice() {
        row(lb, b, a, la)?;
    }
    if !by_conditioning.is_empty() {
        say!(
            "check {}: passed by the conditioned criterion only (chaotic pixels): {}",
            a.scene.display(),
            by_conditioning.join(", ")
        );
    }
    if failed.is_empty() && skipped.is_empty() {
        say!("check {}: all passed", a.scene.display());
        Ok(())
    } else if failed.is_empty() {
        say!(
            "check {}: passed what ran; SKIPPED (not checked): {}",
            a.scene.display(),
            skipped.join(", ")
        );
        Ok(())
    } else {
        anyhow::bail!("check {}: failed: {}", a.scene.display(), failed.join(", "))
    }
}

/// The checks of one backend beyond its split-pipeline image `split`: the 8-bit image
/// read back (quantised on the device by the GPU backends) must be the quantised floats
/// byte for byte, and the fused pipeline's image is returned for its rows (None for a
/// scene with glass, whose tree only split's stages trace: [`not_for_glass`]).
fn other_pipelines(
    b: &mut AnyBackend,
    gpu: &GpuScene,
    name: &str,
    split: &Image,
    row: &mut impl FnMut(&str, &Image, &Image, &str) -> anyhow::Result<()>,
) -> anyhow::Result<Option<Image>> {
    super::progress::doing(&format!("{name} 8-bit"));
    let (rgb8, _) = b
        .render_rgb8_timed(gpu)
        .with_context(|| format!("rendering the 8-bit image with {name}"))?;
    super::progress::step();
    let quantised = split.to_rgb8();
    let pairs = rgb8.pixels.iter().zip(&quantised.pixels);
    let differ = pairs.filter(|(a, b)| a != b).count();
    say!(
        "  {:<18} vs its floats  {}  {differ} of {} pixels differ",
        format!("{name} 8-bit"),
        if differ == 0 { "PASS" } else { "FAIL" },
        rgb8.pixels.len()
    );
    anyhow::ensure!(
        differ == 0,
        "{name}: the 8-bit read-back differs from the quantised floats"
    );
    if not_for_glass(gpu, name) {
        return Ok(None);
    }
    let fused = fused_vs_split(b, gpu, name, split, row)?;
    say_auto_pipeline(b, gpu, name);
    Ok(Some(fused))
}

/// Whether `gpu` has glass, saying so for `name`'s rows of the other pipelines and
/// accumulation: the tree runs with split's stages and the layer stack alone (the
/// commands refuse the others for such a scene), so there is nothing else to compare.
fn not_for_glass(gpu: &GpuScene, name: &str) -> bool {
    if gpu.glass() {
        say!(
            "  {:<18} not run: a scene with glass traces its tree with split's stages and the stack",
            format!("{name} fused, forward, mega")
        );
    }
    gpu.glass()
}

/// What `render --pipeline auto` takes on `b` (its layout) for `gpu`, whose rows are
/// those above: the default is one of the pipelines `check` has just judged.
fn say_auto_pipeline(b: &AnyBackend, gpu: &GpuScene, name: &str) {
    let (p, why) = PipelineChoice::Auto.on(b, gpu.spheres.len(), gpu.lights.len());
    say!(
        "  {:<18} takes {} ({})",
        format!("{name} auto"),
        p.name(),
        why.unwrap_or_default()
    );
}

/// The fused pipeline's image on `b` (labelled `name` fused), with its row against the
/// split pipeline's image `split`.
fn fused_vs_split(
    b: &mut AnyBackend,
    gpu: &GpuScene,
    name: &str,
    split: &Image,
    row: &mut impl FnMut(&str, &Image, &Image, &str) -> anyhow::Result<()>,
) -> anyhow::Result<Image> {
    b.set_pipeline(Pipeline::Fused)?;
    let fused = timed(b, gpu, &format!("{name} fused"))?;
    b.set_pipeline(Pipeline::Split)?;
    row(
        &format!("{name} fused"),
        &fused,
        split,
        &format!("{name} split"),
    )?;
    Ok(fused)
}

/// The rows of the accumulation other than `asked` (whose image is `main`), and of the
/// megakernel: each against `main` and the reference.
fn accumulations(
    b: &mut AnyBackend,
    gpu: &GpuScene,
    name: &str,
    asked: Accumulate,
    main: &Image,
    reference: &Image,
    row: &mut impl FnMut(&str, &Image, &Image, &str) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    if gpu.glass() {
        return Ok(());
    }
    let main_label = format!("{name} {}", asked.name());
    let other = match asked {
        Accumulate::Forward => Accumulate::Stack,
        _ => Accumulate::Forward,
    };
    let label = format!("{name} {}", other.name());
    b.set_accumulate(other);
    let image = timed(b, gpu, &label)?;
    row(&label, &image, reference, "reference")?;
    row(&label, &image, main, &main_label)?;
    // The megakernel, composited forward.
    b.set_pipeline(Pipeline::Mega)?;
    b.set_accumulate(Accumulate::Forward);
    let label = format!("{name} mega");
    let mega = timed(b, gpu, &label)?;
    row(&label, &mega, reference, "reference")?;
    row(&label, &mega, main, &main_label)?;
    b.set_pipeline(Pipeline::Split)?;
    b.set_accumulate(asked);
    Ok(())
}

/// One render, with its wall (and device, where measured) time printed.
fn timed(b: &mut AnyBackend, gpu: &GpuScene, label: &str) -> anyhow::Result<Image> {
    super::progress::doing(label);
    let t = Instant::now();
    let image = b
        .render(gpu)
        .with_context(|| format!("rendering with {label}"))?;
    super::progress::step();
    let device = b
        .device_time()
        .map(|d| format!(", device {:.3} ms", d.as_secs_f64() * 1e3))
        .unwrap_or_default();
    say!(
        "  {label:<18} {} (wall {:.3} ms{device})",
        b.describe(),
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(image)
}
