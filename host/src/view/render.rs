//! What the viewer renders and how: the scene (reloaded when its file changes), the
//! camera, the knobs (bounces, tolerance, precision, layout, pipeline) and the backend,
//! whose kept render session serves every frame: a camera move or a changed knob
//! re-renders through `AnyBackend::render_rgb8_reusing`, which updates the session's
//! scene in place (`Backend::update`) where the shape allows, as `render --frames` does.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context;
use strata::backend::{
    AnyBackend, BackendKind, Compact, Layout, LayoutChoice, Pipeline, PipelineChoice, Precision,
    WgpuDevice,
};
use strata::image_io::{Image, Image8, Outputs};
use strata::scene::{self, gpu::GpuScene, path::with_camera, Camera, Scene, MAX_BOUNCES};

use crate::cli::render::{accumulate_for, plan_for, planned_scene, Layered};
use crate::cli::view::ViewArgs;

/// The knobs a key turns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Knobs {
    pub bounces: u32,
    pub tolerance: f64,
    pub precision: Precision,
    pub layout: LayoutChoice,
    pub pipeline: PipelineChoice,
}

/// The last frame's times.
#[derive(Clone, Copy, Debug)]
pub struct FrameTimes {
    /// The render call, scene update and read-back included.
    pub wall: Duration,
    /// The device's own time for the stages, where the backend measures it.
    pub device: Option<Duration>,
}

pub struct Viewer {
    pub file: PathBuf,
    size: Option<(u32, u32)>,
    /// The last scene that loaded (an invalid edit keeps it).
    pub scene: Scene,
    modified: Option<SystemTime>,
    /// Why the file's latest edit did not load, shown until one does.
    pub reload_error: Option<String>,
    /// Why the last render failed (the knob that caused it can be turned back).
    pub render_error: Option<String>,
    pub camera: Camera,
    pub knobs: Knobs,
    pub backend: AnyBackend,
    /// The frame shown, as the PNG holds it.
    pub image: Image8,
    pub times: Option<FrameTimes>,
    /// Bumped whenever what a frame shows changes (camera, knob, scene).
    pub generation: u64,
    /// What the plan chose, one line each (layout, pipeline, precision, cut, ...).
    pub choices: Vec<String>,
    /// The window's device, which the wgpu backend renders on ([`Viewer::present_on`]).
    device: Option<WgpuDevice>,
    /// The last frame went into a texture, not into [`Viewer::image`].
    image_stale: bool,
    /// The backend's description while it is lent to the worker ([`Viewer::lend`]).
    lent: Option<String>,
}

/// The scene at `path`, at `size` when given.
fn load(path: &Path, size: Option<(u32, u32)>) -> anyhow::Result<Scene> {
    let mut scene = scene::load(path)?;
    if let Some((w, h)) = size {
        (scene.width, scene.height) = (w, h);
    }
    Ok(scene)
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl Viewer {
    pub fn open(a: &ViewArgs) -> anyhow::Result<Viewer> {
        let layouts: Vec<LayoutChoice> = a.layout.into_iter().collect();
        crate::cli::options::check(crate::cli::render::Algorithm::Layered, a.backend, &layouts)?;
        let scene = load(&a.scene, a.size)?;
        let knobs = Knobs {
            bounces: a.bounces.unwrap_or(scene.max_bounces).min(MAX_BOUNCES),
            tolerance: a.tolerance.unwrap_or(strata::plan::DEFAULT_TOLERANCE),
            precision: a.precision,
            layout: a.layout.unwrap_or_default(),
            pipeline: a.pipeline,
        };
        let backend = open_backend(a.backend, &knobs, &scene, None)?;
        let mut v = Viewer {
            file: a.scene.clone(),
            size: a.size,
            camera: scene.camera,
            modified: modified(&a.scene),
            scene,
            reload_error: None,
            render_error: None,
            knobs,
            backend,
            image: Image8::new(1, 1),
            times: None,
            generation: 0,
            choices: Vec::new(),
            device: None,
            image_stale: false,
            lent: None,
        };
        v.set_pipeline(knobs.pipeline)?;
        Ok(v)
    }

    /// How the layered algorithm runs with the current knobs (render's defaults else).
    pub fn how(&self) -> Layered {
        let accumulate = accumulate_for(self.knobs.pipeline, None, Compact::Auto)
            .expect("the default accumulation fits every pipeline");
        Layered {
            layout: self.knobs.layout,
            pipeline: self.knobs.pipeline,
            precision: self.knobs.precision,
            compact: Compact::Auto,
            tolerance: self.knobs.tolerance,
            accumulate,
            ..Layered::default()
        }
    }

    /// The scene seen through the current camera.
    pub fn posed(&self) -> Scene {
        with_camera(&self.scene, self.camera)
    }

    /// The current frame's scene in kernel form.
    pub fn gpu_scene(&self) -> GpuScene {
        planned_scene(&self.posed(), self.knobs.bounces, &self.how())
    }

    /// Renders the current frame into [`Viewer::image`] through the kept session.
    pub fn render(&mut self) -> anyhow::Result<FrameTimes> {
        self.image_stale = false;
        let gpu = self.gpu_scene();
        let start = Instant::now();
        let rendered = self
            .backend
            .render_rgb8_reusing(&gpu, &mut self.image, &|_, _| {});
        let wall = start.elapsed();
        if let Err(e) = rendered {
            self.render_error = Some(format!("{e:#}"));
            return Err(e.into());
        }
        self.render_error = None;
        let times = FrameTimes {
            wall,
            device: self.backend.device_time(),
        };
        self.times = Some(times);
        if self.choices.is_empty() {
            self.choices = self.describe_choices(&gpu);
        }
        Ok(times)
    }

    /// From now on the wgpu backend renders on `device` (the window's), so that
    /// [`Viewer::render_to`] leaves its frames there; the other backends are kept.
    pub fn present_on(&mut self, device: WgpuDevice) -> anyhow::Result<()> {
        self.device = Some(device);
        if self.backend.kind() == BackendKind::Wgpu {
            // The old engine's device goes first.
            self.backend = AnyBackend::open(BackendKind::Cpu, Layout::Naive)?;
            self.backend = open_backend(
                BackendKind::Wgpu,
                &self.knobs,
                &self.scene,
                self.device.as_ref(),
            )?;
            self.set_pipeline(self.knobs.pipeline)?;
        }
        Ok(())
    }

    /// Renders the current frame: into `texture` (of [`strata_wgpu::TARGET_FORMAT`], the
    /// frame's size, on the window's device) where the backend renders on the window's
    /// device (the wgpu backend after [`Viewer::present_on`]), nothing read back; else
    /// into [`Viewer::image`]. Returns the times and whether `texture` holds the frame.
    pub fn render_to(&mut self, texture: &wgpu::Texture) -> anyhow::Result<(FrameTimes, bool)> {
        let on_device = self.device.is_some() && self.backend.set_wgpu_target(Some(texture))?;
        let rendered = self.render();
        if on_device {
            self.backend.set_wgpu_target(None)?;
            self.image_stale |= rendered.is_ok();
        }
        rendered.map(|t| (t, on_device))
    }

    /// Whether this frame renders on the window's device ([`Viewer::render_to`]) rather
    /// than on the worker.
    pub fn renders_on_window_device(&self) -> bool {
        self.device.is_some() && self.backend.kind() == BackendKind::Wgpu
    }

    /// The current frame as a job for the worker: the backend (its session) and the
    /// image lent, until [`Viewer::take_back`]; a stand-in CPU backend holds their place.
    pub fn lend(&mut self, input: Option<Instant>) -> super::worker::Job {
        let scene = self.gpu_scene();
        self.lent = Some(self.backend.describe());
        super::worker::Job {
            backend: std::mem::replace(&mut self.backend, AnyBackend::open_cpu(Layout::Naive)),
            image: std::mem::replace(&mut self.image, Image8::new(1, 1)),
            scene,
            generation: self.generation,
            input,
        }
    }

    /// The backend and image back from the worker with its frame (or its error).
    pub fn take_back(&mut self, done: super::worker::Done) -> anyhow::Result<FrameTimes> {
        let job = done.job;
        self.backend = job.backend;
        self.image = job.image;
        self.lent = None;
        self.image_stale = job.generation != self.generation;
        if let Err(e) = done.rendered {
            self.render_error = Some(e.clone());
            anyhow::bail!(e);
        }
        self.render_error = None;
        let times = FrameTimes {
            wall: done.wall,
            device: done.device,
        };
        self.times = Some(times);
        if self.choices.is_empty() {
            self.choices = self.describe_choices(&job.scene);
        }
        Ok(times)
    }

    /// [`Viewer::image`] as the last frame shows it (rendered again into the image where
    /// that frame went into a texture: the same camera and knobs, the same bytes).
    pub fn refresh_image(&mut self) -> anyhow::Result<()> {
        if self.image_stale {
            let times = self.times;
            self.render()?;
            self.times = times;
            self.image_stale = false;
        }
        Ok(())
    }

    /// The current frame as floats (unclamped), for its error against the reference.
    pub fn render_float(&mut self) -> anyhow::Result<Image> {
        let gpu = self.gpu_scene();
        Ok(self.backend.render_progress(&gpu, &|_, _| {})?.0)
    }

    fn describe_choices(&self, gpu: &GpuScene) -> Vec<String> {
        let plan = plan_for(gpu, &self.backend, &self.how());
        let precision = self
            .knobs
            .precision
            .resolve(&self.scene, self.knobs.bounces);
        let mut lines = vec![
            format!("layout {}", plan.layout.as_deref().unwrap_or("-")),
            format!("pipeline {}", plan.pipeline),
            format!(
                "precision {}{}",
                precision.name(),
                if self.knobs.precision == Precision::Auto {
                    " (auto)"
                } else {
                    ""
                }
            ),
            format!("compact {}", plan.compact.as_deref().unwrap_or("-")),
        ];
        if let Some((a, _)) = self.backend.accumulate_chosen() {
            lines.push(format!("accumulate {}", a.name()));
        }
        lines.push(format!(
            "{} bounces, tolerance {:.2}/255: {}",
            self.knobs.bounces,
            self.knobs.tolerance * 255.0,
            plan.cut_summary()
        ));
        lines
    }

    /// Marks the frame changed: a new generation, the plan described again.
    pub fn changed(&mut self) {
        self.generation += 1;
        self.choices.clear();
    }

    pub fn set_camera(&mut self, camera: Camera) {
        if camera != self.camera {
            self.camera = camera;
            self.generation += 1;
        }
    }

    pub fn set_bounces(&mut self, bounces: u32) {
        self.knobs.bounces = bounces.min(MAX_BOUNCES);
        self.changed();
    }

    pub fn set_tolerance(&mut self, tolerance: f64) {
        self.knobs.tolerance = tolerance;
        self.changed();
    }

    pub fn set_precision(&mut self, precision: Precision) {
        self.knobs.precision = precision;
        self.changed();
    }

    /// The pipeline from the next frame on (mega composites forward, the others keep the
    /// stack, as `render` defaults them); what auto chose is said on stderr.
    pub fn set_pipeline(&mut self, pipeline: PipelineChoice) -> anyhow::Result<()> {
        let (spheres, lights) = (self.scene.spheres.len(), self.scene.lights.len());
        // A scene with glass traces its tree with split's stages alone.
        let pipeline = match (self.scene.glass(), pipeline) {
            (None, p) | (Some(_), p @ PipelineChoice::Given(strata::backend::Pipeline::Split)) => p,
            (Some(_), p) => {
                eprintln!(
                    "strata: --pipeline {}: a scene with glass traces its tree with split's stages; keeping split",
                    p.name()
                );
                PipelineChoice::Given(strata::backend::Pipeline::Split)
            }
        };
        let chose = self.backend.set_pipeline_for(pipeline, spheres, lights)?;
        crate::cli::render::say_pipeline(chose);
        self.knobs.pipeline = pipeline;
        self.backend.set_accumulate(self.how().accumulate);
        self.backend.set_compact(Compact::Auto);
        self.changed();
        Ok(())
    }

    /// The layout from the next frame on: the backend is opened again (a layout is how
    /// its kernels were built), so the scene is uploaded anew.
    pub fn set_layout(&mut self, layout: LayoutChoice) -> anyhow::Result<()> {
        let knobs = Knobs {
            layout,
            ..self.knobs
        };
        let kind = self.backend.kind();
        // The old backend's device memory goes first (the CPU backend holds none).
        self.backend = AnyBackend::open(BackendKind::Cpu, Layout::Naive)?;
        match open_backend(kind, &knobs, &self.scene, self.device.as_ref()) {
            Ok(b) => {
                self.backend = b;
                self.knobs = knobs;
            }
            Err(e) => {
                self.backend = open_backend(kind, &self.knobs, &self.scene, self.device.as_ref())?;
                self.set_pipeline(self.knobs.pipeline)?;
                return Err(e.context(format!("--layout {}", layout.name())));
            }
        }
        self.set_pipeline(self.knobs.pipeline)
    }

    /// The layouts L cycles through on this backend (the CPU has one sphere loop and
    /// the hierarchy; the paper's three are the GPUs').
    pub fn layouts(&self) -> Vec<LayoutChoice> {
        let mut all: Vec<LayoutChoice> = Layout::ALL
            .iter()
            .filter(|l| {
                self.backend.kind() != BackendKind::Cpu || !l.is_paper() || **l == Layout::Naive
            })
            .map(|&l| LayoutChoice::Given(l))
            .collect();
        all.push(LayoutChoice::Auto);
        all
    }

    /// Loads the scene again when its file's modification time changed since the last
    /// look. Returns whether a new scene was taken; an invalid one is kept out, its error
    /// in [`Viewer::reload_error`].
    pub fn reload_if_changed(&mut self) -> bool {
        let now = modified(&self.file);
        if now == self.modified {
            return false;
        }
        self.modified = now;
        match load(&self.file, self.size) {
            Ok(scene) => {
                let camera_moved = scene.camera != self.scene.camera;
                self.scene = scene;
                if camera_moved {
                    self.camera = self.scene.camera;
                }
                self.reload_error = None;
                self.changed();
                eprintln!("strata: {}: reloaded", self.file.display());
                true
            }
            Err(e) => {
                let e = format!("{e:#}");
                eprintln!(
                    "strata: {}: not reloaded, keeping the last good scene: {e}",
                    self.file.display()
                );
                self.reload_error = Some(e);
                false
            }
        }
    }

    /// Writes the frame shown to `path` as a PNG, through render's output transaction
    /// (a temporary renamed over the target once complete).
    pub fn write_png(&self, path: &Path) -> anyhow::Result<()> {
        let pending = Outputs::prepare(&[(path, None)], &[self.file.as_path()])?;
        pending.commit_rgb8(&self.image)?;
        Ok(())
    }

    /// The frame shown as a scene file: the scene through the current camera at the
    /// current bounce count, its header the `strata render` command (the knobs) that
    /// renders the same picture, so a view can be reproduced and compared.
    pub fn write_scene(&self, path: &Path) -> anyhow::Result<()> {
        use crate::cli::options::name;
        let mut scene = self.posed();
        scene.max_bounces = self.knobs.bounces;
        let k = &self.knobs;
        let kind = self.backend.kind();
        // render refuses a paper layout on the CPU, whose one sphere loop serves all three.
        let paper = matches!(k.layout, LayoutChoice::Given(l) if l.is_paper());
        let layout = if kind == BackendKind::Cpu && paper {
            String::new()
        } else {
            format!(" --layout {}", name(k.layout))
        };
        let header = format!(
            "strata view's frame of {}; the same picture:\n  strata render {} --backend {} \
             --tolerance {} --precision {}{layout} --pipeline {}",
            self.file.display(),
            path.display(),
            name(kind),
            k.tolerance,
            name(k.precision),
            name(k.pipeline),
        );
        let text = strata::scene::write::to_toml(&scene, &header);
        strata::image_io::write_atomic(path, |w: &mut dyn std::io::Write| {
            w.write_all(text.as_bytes())
        })
        .with_context(|| format!("writing {}", path.display()))?;
        Ok(())
    }

    /// Writes the frame shown as `dir`/view_NNNN.png and its camera and knobs as
    /// view_NNNN.toml (NNNN the first number whose PNG is not taken); returns the PNG.
    pub fn shoot(&mut self, dir: &Path) -> anyhow::Result<PathBuf> {
        self.refresh_image()?;
        std::fs::create_dir_all(dir).with_context(|| format!("--shots {}", dir.display()))?;
        let png = (0..10_000)
            .map(|n| dir.join(format!("view_{n:04}.png")))
            .find(|p| !p.exists())
            .with_context(|| format!("{}: view_0000..9999.png are all taken", dir.display()))?;
        self.write_scene(&png.with_extension("toml"))?;
        self.write_png(&png)?;
        Ok(png)
    }

    /// "paper51.toml 512x512 on <backend>".
    pub fn title(&self) -> String {
        format!(
            "{} {}x{} on {}",
            self.file.display(),
            self.scene.width,
            self.scene.height,
            self.lent.clone().unwrap_or_else(|| self.backend.describe())
        )
    }
}

/// The backend `kind` with the knobs' layout for `scene`, saying what auto chose; the
/// wgpu backend on `device` where given.
fn open_backend(
    kind: BackendKind,
    knobs: &Knobs,
    scene: &Scene,
    device: Option<&WgpuDevice>,
) -> anyhow::Result<AnyBackend> {
    let open = |kind, layout| match device {
        Some(d) if kind == BackendKind::Wgpu => AnyBackend::open_wgpu_on(layout, d),
        _ => AnyBackend::open(kind, layout),
    };
    let (b, chose) = AnyBackend::open_for_on(kind, knobs.layout, scene.spheres.len(), &open)?;
    if let Some(chose) = chose {
        eprintln!("strata: {chose}");
    }
    Ok(b)
}

/// The pipelines K cycles through.
pub const PIPELINES: [PipelineChoice; 4] = [
    PipelineChoice::Given(Pipeline::Split),
    PipelineChoice::Given(Pipeline::Fused),
    PipelineChoice::Given(Pipeline::Mega),
    PipelineChoice::Auto,
];

/// The precisions F cycles through.
pub const PRECISIONS: [Precision; 3] = [Precision::F32, Precision::F64, Precision::Auto];

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Args {
        #[command(flatten)]
        view: ViewArgs,
    }

    /// Rewrites `path` with `text`, its modification time moved on by `secs` (a reload
    /// is seen by the time, which a fast edit could leave unchanged).
    fn edit(path: &Path, text: &str, secs: u64) {
        std::fs::write(path, text).unwrap();
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000 + secs);
        std::fs::File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_modified(t)
            .unwrap();
    }

    #[test]
    fn an_invalid_edit_keeps_the_last_good_scene() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.toml");
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/mirrors.toml");
        let good = std::fs::read_to_string(root).unwrap();
        edit(&path, &good, 0);
        let args = Args::parse_from([
            "t",
            path.to_str().unwrap(),
            "--backend",
            "cpu",
            "--size",
            "32x24",
        ]);
        let mut v = Viewer::open(&args.view).unwrap();
        v.render().unwrap();
        assert!(!v.reload_if_changed(), "unchanged file");
        let spheres = v.scene.spheres.len();

        edit(&path, &good.replace("width = 160", "width = -3"), 1);
        assert!(!v.reload_if_changed());
        let e = v
            .reload_error
            .clone()
            .expect("the error is kept for the screen");
        assert!(e.contains("width"), "{e}");
        assert_eq!(v.scene.spheres.len(), spheres);
        v.render().unwrap();

        let moved = good.replace("position = [0.0, 1.5, -7.0]", "position = [1.0, 1.5, -7.0]");
        edit(&path, &moved, 2);
        assert!(v.reload_if_changed());
        assert!(v.reload_error.is_none());
        assert_eq!(v.camera.position.x, 1.0, "a new [camera] is taken");
        assert_eq!(
            (v.scene.width, v.scene.height),
            (32, 24),
            "--size still applies"
        );
        v.render().unwrap();
    }

    #[test]
    fn knobs_change_the_frame_through_one_backend() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/mirrors.toml");
        let args = Args::parse_from([
            "t",
            root,
            "--backend",
            "cpu",
            "--size",
            "40x30",
            "--tolerance",
            "0",
        ]);
        let mut v = Viewer::open(&args.view).unwrap();
        v.render().unwrap();
        let first = v.image.pixels.clone();
        v.set_bounces(0);
        v.render().unwrap();
        assert_ne!(v.image.pixels, first, "0 bounces shows no reflections");
        v.set_bounces(8);
        v.set_pipeline(PipelineChoice::Given(Pipeline::Mega))
            .unwrap();
        v.render().unwrap();
        assert_eq!(v.image.pixels, first, "mega renders the same picture");
        assert!(
            v.choices.iter().any(|c| c.contains("pipeline mega")),
            "{:?}",
            v.choices
        );
        v.set_layout(LayoutChoice::Given(Layout::Bvh)).unwrap();
        v.render().unwrap();
        assert_eq!(v.image.pixels, first, "the hierarchy finds the same hits");
    }

    #[test]
    fn the_saved_scene_renders_the_frame_shown() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/mirrors.toml");
        let args = Args::parse_from(["t", root, "--backend", "cpu", "--size", "40x30"]);
        let mut v = Viewer::open(&args.view).unwrap();
        let moved = crate::view::controls::orbit(v.camera, 0.7, 0.2);
        v.set_camera(moved);
        v.set_bounces(1);
        v.render().unwrap();
        let dir = tempfile::tempdir().unwrap();
        let png = v.shoot(dir.path()).unwrap();
        assert!(png.is_file());
        let saved = png.with_extension("toml");
        let text = std::fs::read_to_string(&saved).unwrap();
        assert!(text.contains("max_bounces = 1"), "{text}");
        assert!(text.contains("strata render"), "{text}");
        let args = Args::parse_from(["t", saved.to_str().unwrap(), "--backend", "cpu"]);
        let mut again = Viewer::open(&args.view).unwrap();
        again.render().unwrap();
        assert_eq!((again.image.width, again.image.height), (40, 30));
        // The file holds the camera to f32's precision: near every pixel, not every bit.
        let far = (again.image.pixels.iter().flatten())
            .zip(v.image.pixels.iter().flatten())
            .filter(|(a, b)| a.abs_diff(**b) > 1)
            .count();
        assert!(
            far * 1000 <= 3 * 40 * 30,
            "{far} channels differ by more than 1/255"
        );
        let unmoved = Viewer::open(
            &Args::parse_from([
                "t",
                root,
                "--backend",
                "cpu",
                "--size",
                "40x30",
                "--bounces",
                "1",
            ])
            .view,
        );
        let mut unmoved = unmoved.unwrap();
        unmoved.render().unwrap();
        assert_ne!(
            unmoved.image.pixels, again.image.pixels,
            "the saved camera is the moved one"
        );
    }
}
