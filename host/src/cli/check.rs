//! `strata check SCENE`: render with every available backend and layout and print each
//! one's error against the recursive f64 reference (Algorithm 1), and the CUDA layouts
//! against each other. Fails when any falls below the tolerance, or when `--require-cuda`
//! is given and CUDA cannot be opened (so a GPU check never passes by skipping).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::image_io::Image;
use strata::metrics::Comparison;
use strata::reference::recursive;
use strata::scene::{self, gpu::GpuScene};

#[derive(clap::Args)]
pub struct CheckArgs {
    pub scene: PathBuf,
    /// Override the scene's max_bounces.
    #[arg(long)]
    pub bounces: Option<u32>,
    /// Least fraction of pixels within 1/255 of the reference that passes.
    #[arg(long, default_value_t = 0.999)]
    pub min_within: f64,
    /// Fail when the CUDA backend cannot be opened instead of reporting it skipped.
    #[arg(long)]
    pub require_cuda: bool,
}

pub fn run(a: CheckArgs) -> anyhow::Result<()> {
    let scene = scene::load(&a.scene)?;
    let bounces = a.bounces.unwrap_or(scene.max_bounces);
    let gpu = GpuScene::new(&scene, bounces);
    println!(
        "check {}: {}x{}, {} spheres, {} lights, {} bounces; pass: >= {:.2}% of pixels within 1/255 of the reference",
        a.scene.display(),
        scene.width,
        scene.height,
        scene.spheres.len(),
        scene.lights.len(),
        bounces,
        a.min_within * 100.0
    );
    let t = Instant::now();
    let reference = recursive::render(&scene, bounces);
    println!(
        "  reference: recursive f64 ({:.2} s)",
        t.elapsed().as_secs_f64()
    );

    let mut failed = Vec::new();
    let mut row = |label: &str, image: &Image, against: &Image, what: &str| -> anyhow::Result<()> {
        let c = Comparison::new(image, against).context("comparing images")?;
        let ok = c.within_1 >= a.min_within && !c.max_abs.is_nan();
        println!(
            "  {label:<18} vs {what:<10} {}  {c}",
            if ok { "PASS" } else { "FAIL" }
        );
        if !ok {
            failed.push(format!("{label} vs {what}"));
        }
        Ok(())
    };

    let mut cpu = AnyBackend::open(BackendKind::Cpu, Layout::Naive)?;
    let image = timed(&mut cpu, &gpu, "cpu")?;
    row("cpu layered", &image, &reference, "reference")?;

    let mut cuda_images: Vec<(Layout, Image)> = Vec::new();
    let mut skipped = Vec::new();
    for layout in Layout::ALL {
        match AnyBackend::open(BackendKind::Cuda, layout) {
            Ok(mut b) => {
                let label = format!("cuda {}", layout.name());
                let image = timed(&mut b, &gpu, &label)?;
                row(&label, &image, &reference, "reference")?;
                cuda_images.push((layout, image));
            }
            Err(e) if !a.require_cuda => {
                println!("  cuda {:<13} SKIPPED: {e}", layout.name());
                skipped.push(format!("cuda {}", layout.name()));
            }
            Err(e) => return Err(e).context("--require-cuda: the CUDA backend must open"),
        }
    }
    if let Some(((_, first), rest)) = cuda_images.split_first() {
        for (layout, image) in rest {
            row(
                &format!("cuda {}", layout.name()),
                image,
                first,
                "cuda naive",
            )?;
        }
    }
    if failed.is_empty() && skipped.is_empty() {
        println!("check {}: all passed", a.scene.display());
        Ok(())
    } else if failed.is_empty() {
        println!(
            "check {}: passed what ran; SKIPPED (not checked): {}",
            a.scene.display(),
            skipped.join(", ")
        );
        Ok(())
    } else {
        anyhow::bail!("check {}: failed: {}", a.scene.display(), failed.join(", "))
    }
}

/// One render, with its wall (and device, where measured) time printed.
fn timed(b: &mut AnyBackend, gpu: &GpuScene, label: &str) -> anyhow::Result<Image> {
    let t = Instant::now();
    let image = b
        .render(gpu)
        .with_context(|| format!("rendering with {label}"))?;
    let device = b
        .device_time()
        .map(|d| format!(", device {:.3} ms", d.as_secs_f64() * 1e3))
        .unwrap_or_default();
    println!(
        "  {label:<18} {} (wall {:.3} ms{device})",
        b.describe(),
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(image)
}
