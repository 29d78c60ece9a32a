//! `strata info SCENE`: what a scene holds and which pipeline stages it needs.

use std::path::PathBuf;

use glam::DVec3;
use strata::backend::{
    choose_compact, choose_layout, choose_pipeline, AnyBackend, BackendKind, Compact, LayoutChoice,
    PipelineChoice, Precision,
};
use strata::plan::{Plan, DEFAULT_TOLERANCE};
use strata::scene::stats::{
    light_bounds, primary_hits_in, sphere_bounds, spheres_containing, Aabb,
};
use strata::scene::{self, gpu::GpuScene, Scene};

use super::plural;

#[derive(clap::Args)]
pub struct InfoArgs {
    /// The scene file (TOML; the format is in docs/spec.md).
    pub scene: PathBuf,
    /// Also say which devices `strata render --devices LIST` would use, and its bands.
    #[arg(long, value_name = "all|0,2,3", value_parser = strata::backend::devices::parse_devices)]
    pub devices: Option<strata::backend::devices::DeviceList>,
    /// The backend of --devices.
    #[arg(long, value_enum, requires = "devices", default_value_t = strata::backend::BackendKind::Auto)]
    pub backend: strata::backend::BackendKind,
    /// The --band-rows of --devices.
    #[arg(long, value_name = "ROWS", requires = "devices", value_parser = clap::value_parser!(u32).range(1..))]
    pub band_rows: Option<u32>,
}

pub fn run(a: InfoArgs) -> anyhow::Result<()> {
    let (scene, path) = scene::load_with_path(&a.scene)?;
    let mut out = describe(&a.scene.display().to_string(), &scene);
    out.push_str(&format!("{:<20}{}\n", "camera path", camera_path(&path)));
    if let Some(list) = &a.devices {
        let plan = super::multi_device::plan(
            a.backend,
            list,
            None,
            a.band_rows,
            scene.spheres.len(),
            scene.height,
        )?;
        let line = super::multi_device::describe(&plan, scene.height);
        out.push_str(&format!("{:<20}{line}\n", "devices"));
    }
    print!("{out}");
    Ok(())
}

/// "2 keys, frames 0..4 (strata render --frames)", or none.
fn camera_path(path: &strata::scene::path::CameraPath) -> String {
    match path.frames() {
        None => "none ([camera] only)".into(),
        Some(f) => format!(
            "{}, frames {}..{} (strata render --frames)",
            plural(path.keys.len(), "key"),
            f.start(),
            f.end()
        ),
    }
}

fn v(p: DVec3) -> String {
    format!("[{}, {}, {}]", num(p.x), num(p.y), num(p.z))
}

/// Three decimals for everyday magnitudes; scientific notation for very large or very
/// small ones, which would otherwise print as dozens of digits (or as 0.000).
fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e6).contains(&x.abs()) {
        format!("{x:.3e}")
    } else {
        format!("{x:.3}")
    }
}

fn aabb(b: Aabb) -> String {
    format!("{} .. {}", v(b.min), v(b.max))
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// "no", or which spheres transmit and what renders them (docs/spec.md, "Transmission").
fn glass(s: &Scene) -> String {
    let Some((count, first)) = s.glass() else {
        return "no (no sphere with transmission > 0)".into();
    };
    let iors = s.spheres.iter().filter(|s| s.is_glass()).map(|s| s.ior);
    let ior_min = iors.clone().fold(f64::INFINITY, f64::min);
    let ior_max = iors.fold(f64::NEG_INFINITY, f64::max);
    let ior = if ior_min == ior_max {
        format!("ior {ior_min}")
    } else {
        format!("ior {ior_min} ..= {ior_max}")
    };
    format!(
        "yes: {} with transmission > 0 (the first sphere[{first}]), {ior}; a tree of rays per \
         pixel, traced by the layered backends a depth at a time (split's stages, the layer \
         stack; at most 2^d rays a pixel at depth d) and by --algorithm recursive",
        plural(count, "sphere")
    )
}

fn describe(name: &str, s: &Scene) -> String {
    let alphas = s.spheres.iter().map(|s| s.alpha);
    let alpha_min = alphas.clone().fold(f64::INFINITY, f64::min);
    let alpha_max = alphas.fold(f64::NEG_INFINITY, f64::max);
    let reflective = s.spheres.iter().filter(|s| s.alpha > 0.0).count();
    let specular = s.spheres.iter().filter(|s| s.specular > 0.0).count();
    let inside = spheres_containing(s, s.camera.position);
    let gpu = GpuScene::new(s, s.max_bounces);
    let hits = primary_hits_in(&gpu);
    // A stage is needed only when it can change a pixel: shadow rays only test lights,
    // and reflections only add weight when some sphere reflects and a bounce is traced.
    let shadows = !s.lights.is_empty();
    let reflections = reflective > 0 && s.max_bounces > 0;
    let highlights = specular > 0 && shadows;

    let mut out = String::new();
    let mut line = |k: &str, val: String| out.push_str(&format!("{k:<20}{val}\n"));
    line("scene", name.to_string());
    line("image", format!("{} x {}", s.width, s.height));
    line("spheres", s.spheres.len().to_string());
    line("lights", s.lights.len().to_string());
    line("max bounces", s.max_bounces.to_string());
    line("sphere bounds", aabb(sphere_bounds(s)));
    line(
        "light bounds",
        light_bounds(s).map_or("none (no lights)".into(), aabb),
    );
    line("alpha", format!("min {alpha_min}, max {alpha_max}"));
    line(
        "reflective",
        format!(
            "{reflective} of {} (alpha > 0)",
            plural(s.spheres.len(), "sphere")
        ),
    );
    line(
        "specular",
        format!(
            "{} ({} with specular > 0)",
            yes(specular > 0),
            plural(specular, "sphere")
        ),
    );
    line("glass", glass(s));
    line(
        "camera inside",
        if inside.is_empty() {
            "no".into()
        } else {
            let list: Vec<String> = inside.iter().map(|i| format!("sphere[{i}]")).collect();
            format!("yes: {}", list.join(", "))
        },
    );
    line(
        "primary hits",
        format!(
            "{:.2}% ({} of {} rays, f32 kernel intersection)",
            100.0 * hits.hit_fraction(),
            hits.rays() - hits.misses,
            hits.rays()
        ),
    );
    // One sphere taking most rays (a backdrop, a room) hides how dense the rest is.
    if let Some((i, &n)) = hits.per_sphere.iter().enumerate().max_by_key(|&(_, n)| n) {
        line(
            "most hit",
            format!(
                "sphere[{i}]: {:.2}% of rays",
                100.0 * n as f64 / hits.rays() as f64
            ),
        );
    }
    line(
        "needs shadows",
        format!("{} (lights: {})", yes(shadows), s.lights.len()),
    );
    line(
        "needs reflections",
        format!(
            "{} (reflective spheres: {reflective}, max bounces: {})",
            yes(reflections),
            s.max_bounces
        ),
    );
    line("needs highlights", yes(highlights).to_string());
    line(
        "precision auto",
        strata::scene::precision::Need::of(s, s.max_bounces).describe(),
    );
    let bvh = gpu.bvh();
    line(
        "bvh",
        format!(
            "{}, {}, depth {}, {} bytes ({:.1} bytes per sphere), built in {:.1} ms on {}",
            super::plural(bvh.nodes.len(), "node"),
            match bvh.leaves() {
                1 => "1 leaf".to_string(),
                n => format!("{n} leaves"),
            },
            bvh.depth(),
            bvh.bytes(),
            bvh.bytes() as f64 / s.spheres.len() as f64,
            bvh.build_time.as_secs_f64() * 1e3,
            super::plural(rayon::current_num_threads(), "thread")
        ),
    );
    // The plan `strata render` makes by default (its --tolerance), with the auto layout
    // and pipeline per backend, since no backend is opened here.
    let planned = Precision::Auto.apply(s, gpu.clone().with_tolerance(DEFAULT_TOLERANCE));
    let mut plan = Plan::of(&planned);
    plan.precision += " (auto)";
    plan.layout = Some(
        [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu]
            .map(|k| {
                let (l, _) = choose_layout(k, s.spheres.len());
                format!("{} on {}", l.name(), k.name())
            })
            .join(", ")
            + " (auto)",
    );
    // --compact auto per backend. On the CPU by the function `render --plan` asks, on a
    // CPU backend opened as render opens it (no device is touched); CUDA and wgpu are not
    // opened here, so theirs is for the image as one tile (a device that must split it
    // compacts by its tile, which `render --plan` shows).
    let pixels = s.width as u64 * s.height as u64;
    let layers = plan.cut.layers;
    plan.compact = Some(
        [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu]
            .map(|k| {
                let (c, why) = match k {
                    BackendKind::Cpu => cpu_compact(&planned),
                    _ => choose_compact(k, pixels, layers),
                };
                format!("{} on {} ({why})", c.name(), k.name())
            })
            .join(", ")
            + " (auto)",
    );
    // `--pipeline auto` with render's default layout.
    plan.pipeline = [BackendKind::Cpu, BackendKind::Cuda, BackendKind::Wgpu]
        .map(|k| {
            let layout = LayoutChoice::default().resolve(k, s.spheres.len());
            let (p, _) = choose_pipeline(k, layout, s.spheres.len(), s.lights.len());
            format!("{} on {}", p.name(), k.name())
        })
        .join(", ")
        + " (auto)";
    out.push_str(&plan.to_string());
    out
}

/// What `render --backend cpu` takes for `--compact auto` on `gpu` with its default layout
/// and pipeline: the backend's own answer ([`AnyBackend::compact_for`]).
fn cpu_compact(gpu: &GpuScene) -> (Compact, String) {
    let spheres = gpu.spheres.len();
    let (mut b, _) = match AnyBackend::open_for(BackendKind::Cpu, LayoutChoice::Auto, spheres) {
        Ok(opened) => opened,
        Err(e) => return (Compact::Off, format!("the cpu backend did not open: {e}")),
    };
    let _ = b.set_pipeline_for(PipelineChoice::Auto, spheres, gpu.lights.len());
    b.set_compact(Compact::Auto);
    match b.compact_for(gpu) {
        (c, Some(why)) => (c, why),
        (c, None) => (c, "as asked".into()),
    }
}
