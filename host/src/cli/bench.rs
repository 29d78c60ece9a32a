//! `strata bench`: whole renders timed repeatedly; medians, not means, because the
//! machines are noisy. Device time comes from the backend's own events where it has them.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use strata::backend::{AnyBackend, BackendKind, Layout};
use strata::scene::gpu::GpuScene;

use super::render::{load_scene, scene_summary, Algorithm};

#[derive(clap::Args)]
pub struct BenchArgs {
    pub scene: PathBuf,
    #[arg(long, value_enum, default_value_t = BackendKind::Auto)]
    pub backend: BackendKind,
    #[arg(long, value_enum, default_value_t = Algorithm::Layered)]
    pub algorithm: Algorithm,
    /// Layouts to time (repeatable); default: the naive layout.
    #[arg(long, value_enum)]
    pub layout: Vec<Layout>,
    /// Timed renders (the paper times 30).
    #[arg(long, default_value_t = 30)]
    pub renders: usize,
    /// Untimed renders first (module load, allocation, caches).
    #[arg(long, default_value_t = 1)]
    pub warmup: usize,
    #[arg(long)]
    pub bounces: Option<u32>,
}

/// Appends `d` to the series named `name`, in first-seen order.
fn push(series: &mut Vec<(&'static str, Vec<Duration>)>, name: &'static str, d: Duration) {
    match series.iter_mut().find(|(s, _)| *s == name) {
        Some((_, v)) => v.push(d),
        None => series.push((name, vec![d])),
    }
}

/// median, min, max
fn summary(mut xs: Vec<Duration>) -> Option<(f64, f64, f64)> {
    if xs.is_empty() {
        return None;
    }
    xs.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let n = xs.len();
    let median = if n % 2 == 1 {
        ms(xs[n / 2])
    } else {
        (ms(xs[n / 2 - 1]) + ms(xs[n / 2])) / 2.0
    };
    Some((median, ms(xs[0]), ms(xs[n - 1])))
}

fn fmt(s: Option<(f64, f64, f64)>) -> String {
    match s {
        Some((med, min, max)) => format!("{med:10.3} {min:10.3} {max:10.3}"),
        None => format!("{:>10} {:>10} {:>10}", "-", "-", "-"),
    }
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.renders > 0, "--renders must be at least 1");
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    let layouts = if a.layout.is_empty() {
        vec![Layout::Naive]
    } else {
        a.layout.clone()
    };
    println!(
        "# {}: {}, {} renders after {} warm-up",
        a.scene.display(),
        scene_summary(&scene, bounces),
        a.renders,
        a.warmup
    );
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "layout / algorithm", "wall med", "wall min", "wall max", "dev med", "dev min", "dev max"
    );
    let gpu = GpuScene::new(&scene, bounces);
    for layout in layouts {
        let mut wall = Vec::with_capacity(a.renders);
        let mut device = Vec::with_capacity(a.renders);
        // Per-stage device time of each timed render, where the backend has events.
        let mut stages: Vec<(&'static str, Vec<Duration>)> = Vec::new();
        // Host time per phase of the driver, each timed render.
        let mut host: Vec<(&'static str, Vec<Duration>)> = Vec::new();
        let label;
        if a.algorithm == Algorithm::Layered {
            let (mut b, chose) = AnyBackend::open_for(a.backend, layout, scene.spheres.len())?;
            if let Some(chose) = chose {
                println!("{chose}");
            }
            println!("{}", b.describe());
            label = match &b {
                AnyBackend::CpuBvh(_) => "bvh".to_string(),
                AnyBackend::Cpu(_) => "layered".to_string(),
                _ => layout.name().to_string(),
            };
            for i in 0..a.warmup + a.renders {
                let t = Instant::now();
                let (_, times) = b.render_timed(&gpu)?;
                if i >= a.warmup {
                    wall.push(t.elapsed());
                    for (phase, d) in times.phases() {
                        push(&mut host, phase, d);
                    }
                    device.extend(b.device_time());
                    for (stage, d) in b.stage_times() {
                        push(&mut stages, stage, d);
                    }
                }
            }
        } else {
            println!("cpu, 1 thread for recursive");
            label = format!("{:?}", a.algorithm).to_lowercase();
            for i in 0..a.warmup + a.renders {
                let t = Instant::now();
                super::render::render(&scene, bounces, a.algorithm, BackendKind::Cpu, layout)?;
                if i >= a.warmup {
                    wall.push(t.elapsed());
                }
            }
        }
        println!(
            "{label:<20} {} {}",
            fmt(summary(wall)),
            fmt(summary(device))
        );
        for (phase, times) in host {
            println!("  {:<18} {}", format!("host {phase}"), fmt(summary(times)));
        }
        for (stage, times) in stages {
            println!(
                "  {:<18} {:>32} {}",
                format!("stage {stage}"),
                "",
                fmt(summary(times))
            );
        }
        if a.algorithm != Algorithm::Layered {
            break; // layouts mean nothing to the CPU-only algorithms
        }
    }
    println!(
        "(milliseconds; dev = the backend's own device timing of the stages, where it has one;\n host = wall time of the driver's phases; stage = device time per stage)"
    );
    Ok(())
}
