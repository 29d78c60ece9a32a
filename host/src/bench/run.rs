//! Running the configurations of one scene: warm-up and timed renders, the error of the
//! last image against the reference, and a row per configuration.

use std::time::{Duration, Instant};

use anyhow::Context;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use strata_kernels::math::Vec3;
use strata_kernels::{camera, intersect, reflect, shadows, NO_HIT};

use super::record::{Machine, Row, SceneInfo, Speedup, Sweep};
use super::{Algo, Config, ErrorStats, Summary};
use crate::backend::AnyBackend;
use crate::image_io::Image;
use crate::image_io::Image8;
use crate::reference::{naive, recursive};
use crate::scene::gpu::GpuScene;
use crate::scene::Scene;

/// How many renders, and when the sequential reference is too slow to run.
#[derive(Clone, Debug)]
pub struct Plan {
    pub renders: usize,
    pub warmup: usize,
    /// Timed renders of the recursive reference (it is slow; no warm-up: it allocates
    /// nothing worth warming).
    pub reference_renders: usize,
    /// The reference is skipped where pixels x spheres x (bounces + 1) exceeds this.
    pub reference_max_work: f64,
    /// A backend that cannot be opened is an error (it was named), not a skipped row.
    pub strict: bool,
}

impl Plan {
    /// Whether the recursive reference runs on `scene` at `bounces`.
    pub fn reference_runs(&self, scene: &Scene, bounces: u32) -> bool {
        work(scene, bounces) <= self.reference_max_work
    }
}

/// A frame's worst-case ray-sphere work: pixels x spheres x layers.
pub fn work(scene: &Scene, bounces: u32) -> f64 {
    scene.pixels() as f64 * scene.spheres.len().max(1) as f64 * (bounces as f64 + 1.0)
}

/// A progress bar on stderr of the renders done, with the time so far ticking while a
/// long render runs (only on a terminal: indicatif draws nothing elsewhere).
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    pub fn new(total: u64) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        Progress { bar }
    }

    /// One render of `msg` done.
    pub fn inc(&mut self, msg: &str) {
        self.bar.set_message(msg.to_string());
        self.bar.inc(1);
    }

    /// Prints `line` above the bar (straight to stderr while it is hidden).
    pub fn println(&self, line: &str) {
        if self.bar.is_hidden() {
            eprintln!("{line}");
        } else {
            self.bar.println(line);
        }
    }

    /// Runs `f` (which prints to stdout) with the bar out of the way.
    pub fn bar_suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.bar.suspend(f)
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Renders counted by [`Progress`] for `configs` under `plan`.
pub fn planned_renders(configs: &[Config], plan: &Plan) -> u64 {
    configs
        .iter()
        .map(|c| match c.algo {
            Algo::Recursive => plan.reference_renders,
            _ => plan.warmup + plan.renders,
        } as u64)
        .sum()
}

/// The work of one frame of the layered pipeline, counted by a pass that runs the very
/// stage functions the backends run, pixel by pixel: every alive ray of every traced
/// layer tests every sphere, and each shadow ray tests its likely occluder (the hit's own
/// sphere when the light is behind it), then spheres until the first that blocks it
/// (`shadows::occluded_first_by` stops there); a light the plan proved blocked only by
/// the hit's own sphere tests that one (`shadows::light_occluded_by`) when specialised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    pub rays: u64,
    pub sphere_tests: u64,
    pub shadow_rays: u64,
    pub shadow_tests: u64,
}

impl Counts {
    pub fn of(scene: &GpuScene) -> Counts {
        let p = scene.params;
        let layers = scene.traced_layers();
        let lights = scene.kernel_lights();
        (0..p.height)
            .into_par_iter()
            .map(|py| {
                let mut c = Counts::default();
                for px in 0..p.width {
                    let mut ray = camera::primary_ray(&p, px, py);
                    for _ in 0..layers {
                        if ray.alive == 0 {
                            break;
                        }
                        c.rays += 1;
                        c.sphere_tests += scene.spheres.len() as u64;
                        let hit = intersect::closest_hit(&ray, &scene.spheres);
                        if hit.sphere == NO_HIT {
                            break;
                        }
                        let o = shadows::offset_origin(
                            Vec3::from_array(hit.point),
                            Vec3::from_array(hit.normal),
                        );
                        for l in &lights {
                            c.shadow_rays += 1;
                            // A light proved blocked only by the hit's own sphere: one test.
                            if l.occluders == strata_kernels::OCCLUDERS_OWN {
                                c.shadow_tests += 1;
                                continue;
                            }
                            let target = Vec3::from_array(l.position);
                            let to = target - o;
                            let dist = to.length();
                            let d = to * (1.0 / dist);
                            let blocks =
                                |s: &strata_kernels::Sphere| intersect::sphere_t(o, d, s) < dist;
                            let first = shadows::likely_occluder(&hit, o, target, &scene.spheres);
                            c.shadow_tests += match first {
                                Some(s) if blocks(s) => 1,
                                _ => {
                                    let scanned = scene
                                        .spheres
                                        .iter()
                                        .position(blocks)
                                        .map_or(scene.spheres.len(), |i| i + 1);
                                    (scanned + first.is_some() as usize) as u64
                                }
                            };
                        }
                        ray = reflect::bounce(&ray, &hit, &scene.spheres);
                    }
                }
                c
            })
            .reduce(Counts::default, |a, b| Counts {
                rays: a.rays + b.rays,
                sphere_tests: a.sphere_tests + b.sphere_tests,
                shadow_rays: a.shadow_rays + b.shadow_rays,
                shadow_tests: a.shadow_tests + b.shadow_tests,
            })
    }
}

/// One scene (or one point of a sweep) to run.
pub struct Job<'a> {
    pub name: &'a str,
    pub scene: &'a Scene,
    pub bounces: u32,
    pub sweep: Option<Sweep>,
    /// The image errors are measured against, and what it is; None: the recursive f64
    /// reference at `bounces`, where the plan lets it run.
    pub against: Option<(&'a Image, String)>,
}

/// The CUDA driver version out of a backend's description ("driver CUDA 12.8").
fn driver_of(describe: &str) -> Option<String> {
    let at = describe.find("driver ")?;
    let rest = &describe[at + "driver ".len()..];
    Some(rest.split([',', ')']).next()?.trim().to_string())
}

/// The card out of a backend's description: "cuda naive layout on NVIDIA H100 (sm_90, ...)"
/// gives "NVIDIA H100 (sm_90, ...)"; the layout's own bracketed notes are dropped.
fn card_of(describe: &str) -> String {
    let s = describe
        .split_once(" layout on ")
        .map_or(describe, |(_, rest)| rest);
    let s = s.strip_prefix("wgpu ").unwrap_or(s);
    let s = s.rsplit_once(" [").map_or(s, |(head, _)| head);
    s.to_string()
}

/// Runs `configs` (the recursive one, if present, first) on `job`; configurations whose
/// backend cannot be opened are skipped with a line on stderr. Errors of a render stop
/// the run.
pub fn run_job(
    job: &Job,
    configs: &[Config],
    plan: &Plan,
    progress: &mut Progress,
) -> anyhow::Result<Vec<Row>> {
    let scene = job.scene;
    let gpu = GpuScene::new(scene, job.bounces);
    let info = SceneInfo {
        width: scene.width,
        height: scene.height,
        spheres: scene.spheres.len(),
        lights: scene.lights.len(),
    };
    let host = Machine::host();
    let reference_runs = plan.reference_runs(scene, job.bounces);
    let mut rows = Vec::new();
    let mut reference: Option<Image> = None;
    let mut reference_wall: Option<f64> = None;

    let row = |config: &Config, wall: &[Duration], device: &[Duration], renders: usize| Row {
        scene: job.name.to_string(),
        scene_info: info.clone(),
        config: config.name(),
        config_detail: Some(config.clone()),
        peer: false,
        renders,
        warmup: 0,
        device_ms: Summary::of(device),
        wall_ms: Summary::of(wall),
        stages_ms: Default::default(),
        speedup: Speedup::default(),
        error: None,
        error_against: None,
        machine: host.clone(),
        sweep: job.sweep.clone(),
        counts: None,
        tree_rays: None,
        note: None,
    };

    // The reference first: its time is every speedup's numerator and (without `against`)
    // its image every error's denominator.
    let wants_reference = configs.iter().any(|c| c.algo == Algo::Recursive);
    if reference_runs && (wants_reference || job.against.is_none()) {
        let n = if wants_reference {
            plan.reference_renders.max(1)
        } else {
            1
        };
        let mut wall = Vec::new();
        for _ in 0..n {
            let t = Instant::now();
            reference = Some(recursive::render(scene, job.bounces));
            wall.push(t.elapsed());
            if wants_reference {
                progress.inc("recursive");
            }
        }
        if wants_reference {
            let config = Config::recursive(job.bounces);
            let mut r = row(&config, &wall, &[], n);
            reference_wall = r.wall_ms.map(|s| s.median);
            r.speedup = Speedup {
                wall: Some(1.0),
                device: None,
            };
            r.note = (n < plan.renders).then(|| {
                format!(
                    "{} (the other rows: {})",
                    crate::words::plural(n, "render"),
                    plan.renders
                )
            });
            if let Some((against, what)) = &job.against {
                r.error = Some(ErrorStats::new(reference.as_ref().unwrap(), against)?);
                r.error_against = Some(what.clone());
            } else {
                r.error_against = Some("itself".into());
            }
            rows.push(r);
        }
    } else if wants_reference {
        progress.println(&format!(
            "strata bench: {}: recursive reference skipped (pixels x spheres x layers = {:.2e} > --reference-max-work {:.2e})",
            job.name,
            work(scene, job.bounces),
            plan.reference_max_work
        ));
        for _ in 0..plan.reference_renders {
            progress.inc("recursive (skipped)");
        }
    }
    let against: Option<(&Image, String)> = match &job.against {
        Some((im, what)) => Some((im, what.clone())),
        None => reference.as_ref().map(|im| {
            (
                im,
                format!(
                    "recursive f64 reference, {}",
                    crate::words::plural(job.bounces as usize, "bounce")
                ),
            )
        }),
    };

    for config in configs.iter().filter(|c| c.algo != Algo::Recursive) {
        let label = config.name();
        let mut wall = Vec::with_capacity(plan.renders);
        let mut device = Vec::new();
        let mut stages: Vec<(&'static str, Vec<Duration>)> = Vec::new();
        let mut last: Option<Image> = None;
        let mut clamp_reference = false;
        let mut tree_rays = None;
        let mut machine = host.clone();
        match config.algo {
            Algo::Naive => {
                for i in 0..plan.warmup + plan.renders {
                    let t = Instant::now();
                    let image = naive::render(&gpu);
                    if i >= plan.warmup {
                        wall.push(t.elapsed());
                    }
                    last = Some(image);
                    progress.inc(&label);
                }
            }
            // `--devices`: every device opened once, the renders through them (devices.rs).
            Algo::Layered if config.devices.is_some() => {
                let (kind, layout) = config
                    .backend_kind()
                    .with_context(|| format!("{label}: unknown backend"))?;
                let (w, p) = (plan.warmup, plan.renders);
                let mut inc = || progress.inc(&label);
                let gpu = config.apply(&gpu);
                match super::devices::time(config, kind, layout, &gpu, w, p, &mut inc) {
                    Ok(t) => {
                        wall = t.wall;
                        last = t.last;
                        if let Some(d) = t
                            .describe
                            .first()
                            .filter(|_| kind != crate::backend::BackendKind::Cpu)
                        {
                            machine.driver = driver_of(d);
                            machine.card = Some(card_of(d));
                        }
                    }
                    Err(e) if plan.strict => {
                        return Err(e.context(format!(
                            "{label}: the devices were named, so they must open"
                        )));
                    }
                    Err(e) => {
                        progress.println(&format!("strata bench: {label}: skipped: {e:#}"));
                        for _ in 0..plan.warmup + plan.renders {
                            progress.inc(&label);
                        }
                        continue;
                    }
                }
                clamp_reference = config.output == "rgb8";
            }
            Algo::Layered => {
                let (kind, layout) = config
                    .backend_kind()
                    .with_context(|| format!("{label}: unknown backend"))?;
                let mut b = match AnyBackend::open(kind, layout) {
                    Ok(b) => b,
                    Err(e) if plan.strict => {
                        return Err(e).with_context(|| {
                            format!("{label}: the backend was named, so it must open")
                        });
                    }
                    Err(e) => {
                        progress.println(&format!("strata bench: {label}: skipped: {e}"));
                        for _ in 0..plan.warmup + plan.renders {
                            progress.inc(&label);
                        }
                        continue;
                    }
                };
                if kind != crate::backend::BackendKind::Cpu {
                    let d = b.describe();
                    machine.driver = driver_of(&d);
                    machine.card = Some(card_of(&d));
                }
                b.set_pipeline(config.pipeline_kind())
                    .with_context(|| format!("{label}: the pipeline"))?;
                b.set_accumulate(config.accumulate_kind());
                b.set_compact(config.compact_kind());
                let rgb8 = config.output == "rgb8";
                let gpu = config.apply(&gpu);
                // The 8-bit frames go into one image kept across the renders, as a frame
                // loop would keep it.
                let mut frame8 = Image8::new(gpu.params.width, gpu.params.height);
                for i in 0..plan.warmup + plan.renders {
                    let t = Instant::now();
                    let float = match rgb8 {
                        true => b
                            .render_rgb8_reusing(&gpu, &mut frame8, &|_, _| {})
                            .map(|_| None),
                        false => b.render_timed(&gpu).map(|(image, _)| Some(image)),
                    };
                    let elapsed = t.elapsed();
                    let float = float.with_context(|| format!("rendering {label}"))?;
                    if i >= plan.warmup {
                        wall.push(elapsed);
                        device.extend(b.device_time());
                        for (stage, d) in b.stage_times() {
                            match stages.iter_mut().find(|(s, _)| *s == stage) {
                                Some((_, v)) => v.push(d),
                                None => stages.push((stage, vec![d])),
                            }
                        }
                    }
                    // An 8-bit row's error is that of the image it delivers, against the
                    // reference as a PNG would hold it: clamped.
                    if i + 1 == plan.warmup + plan.renders {
                        last = Some(float.unwrap_or_else(|| frame8.to_float()));
                    }
                    progress.inc(&label);
                }
                if rgb8 {
                    clamp_reference = true;
                }
                tree_rays = b.tree_rays();
            }
            Algo::Recursive => unreachable!("filtered out above"),
        }
        let mut r = row(config, &wall, &device, plan.renders);
        r.warmup = plan.warmup;
        r.tree_rays = tree_rays;
        // A cut row states the bound its error against the reference may exceed the
        // exact row's by.
        let cut_note = config.tolerance.map(|_| {
            let planned = crate::plan::Plan::of(&config.apply(&gpu));
            format!("bounce cut-off: {}", planned.cut_summary())
        });
        r.machine = machine;
        r.stages_ms = stages
            .into_iter()
            .filter_map(|(s, v)| Some((s.to_string(), Summary::of(&v)?)))
            .collect();
        if let (Some((im, what)), Some(last)) = (&against, &last) {
            let (im, what) = match clamp_reference {
                true => (
                    &crate::metrics::clamp01(im),
                    format!("{what}, clamped to [0, 1] as a PNG holds it"),
                ),
                false => (*im, what.clone()),
            };
            r.error = Some(ErrorStats::new(last, im).with_context(|| format!("error of {label}"))?);
            r.error_against = Some(what);
            r.note = cut_note;
        } else {
            r.note = Some("no reference image at this size (too slow): error not measured".into());
        }
        rows.push(r);
    }
    set_speedups(&mut rows, reference_wall);
    Ok(rows)
}

/// Each row's speedup over the reference's median wall time.
pub fn set_speedups(rows: &mut [Row], reference_wall: Option<f64>) {
    let Some(reference) = reference_wall else {
        return;
    };
    for r in rows {
        r.speedup.wall = r.wall_ms.map(|s| reference / s.median);
        r.speedup.device = r.device_ms.map(|s| reference / s.median);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driver_is_read_from_the_cuda_description() {
        let d = "cuda naive layout on NVIDIA H100 (sm_90, driver CUDA 12.8, PTX ISA 8.7, 227 KB)";
        assert_eq!(driver_of(d).as_deref(), Some("CUDA 12.8"));
        assert_eq!(driver_of("cpu (layered, f32, 2 threads)"), None);
        assert_eq!(
            card_of(d),
            "NVIDIA H100 (sm_90, driver CUDA 12.8, PTX ISA 8.7, 227 KB)"
        );
        assert_eq!(
            card_of("wgpu llvmpipe (Cpu, Vulkan) [naive; device time: x]"),
            "llvmpipe (Cpu, Vulkan)"
        );
    }
}
