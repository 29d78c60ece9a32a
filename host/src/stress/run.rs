//! Running the suite: each scene once through the f64 reference, then on each backend
//! and intersect formulation, one row per criterion.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::backend::{AnyBackend, Intersect, Precision};
use crate::conditioning;
use crate::image_io::Image;
use crate::reference::recursive;
use crate::scene::{self, gpu::GpuScene, Scene};

use super::criteria::{self, Criterion, Limit, Measure, PrimaryHits};

/// A scene file of the suite with the criteria and limits its header declares.
pub struct SceneFile {
    pub name: String,
    pub path: PathBuf,
    pub scene: Scene,
    pub criteria: Vec<Criterion>,
    pub limits: Vec<Limit>,
}

/// Every `*.toml` of `dir`, by name.
pub fn load_dir(dir: &Path) -> anyhow::Result<Vec<SceneFile>> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        anyhow::bail!("{}: no stress scenes (*.toml) in it", dir.display());
    }
    paths.iter().map(|p| load_file(p)).collect()
}

pub fn load_file(path: &Path) -> anyhow::Result<SceneFile> {
    let text =
        std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    load_text(path, &text)
}

/// The suite built into the binary: the scenes of [`super::suite::cases`], the same text
/// as scenes/stress/ (a test keeps the two equal), so `strata stress` runs from any
/// directory. Each one's path is `stress:NAME.toml`, which no file has.
pub fn builtin() -> anyhow::Result<Vec<SceneFile>> {
    super::suite::cases()
        .iter()
        .map(|case| {
            let path = PathBuf::from(format!("stress:{}.toml", case.name));
            load_text(&path, &super::suite::file_text(case))
        })
        .collect()
}

/// A suite scene of `text`, named by `path`'s stem.
pub fn load_text(path: &Path, text: &str) -> anyhow::Result<SceneFile> {
    let (criteria, limits) =
        criteria::parse_header(text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if criteria.is_empty() {
        anyhow::bail!("{}: declares no `# criterion:` line", path.display());
    }
    let scene = scene::parse(text, &path.display().to_string())?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(SceneFile {
        name,
        path: path.to_path_buf(),
        scene,
        criteria,
        limits,
    })
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Pass,
    Fail,
    /// Fails, as a documented limit says.
    Limit,
    /// The backend does not give this figure (hit ids on a GPU backend).
    #[serde(rename = "n/a")]
    NotApplicable,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "FAIL",
            Status::Limit => "limit",
            Status::NotApplicable => "n/a",
        }
    }
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct Row {
    pub scene: String,
    pub backend: String,
    /// f32, f64, or auto=f32 / auto=f64 (what `auto` chose).
    pub precision: String,
    pub intersect: &'static str,
    pub criterion: &'static str,
    pub measured: Option<f64>,
    pub threshold: Option<f64>,
    pub status: Status,
    /// The limit's reason, or why the figure is missing.
    pub note: String,
    /// Wall time of the backend's render, milliseconds.
    pub time_ms: f64,
}

/// What every backend is measured against, computed once per scene.
pub struct Reference {
    pub image: Image,
    pub hits: PrimaryHits,
    /// Fraction beyond 1/255 of the reference rendered with the camera moved one f32 ulp
    /// (chaotic scenes only).
    pub ulp_outside: Option<f64>,
}

impl Reference {
    pub fn new(file: &SceneFile) -> Reference {
        let s = &file.scene;
        let image = recursive::render(s, s.max_bounces);
        let ulp_outside = file
            .criteria
            .iter()
            .any(|c| c.measure == Measure::Chaos)
            .then(|| {
                let moved = conditioning::perturbed_reference(s, s.max_bounces);
                1.0 - criteria::within_1(&moved, &image)
            });
        Reference {
            hits: criteria::reference_hits(s),
            image,
            ulp_outside,
        }
    }
}

/// A backend of the run, by its `--backend` name.
pub struct Runner {
    pub name: &'static str,
    pub backend: AnyBackend,
}

/// The rows of `file` on `runner` with formulation `intersect` in `precision` (`auto`
/// resolved for the scene: the limits of the precision it chose apply).
pub fn run(
    file: &SceneFile,
    reference: &Reference,
    runner: &mut Runner,
    intersect: Intersect,
    precision: Precision,
) -> Vec<Row> {
    let bounces = file.scene.max_bounces;
    let resolved = precision.resolve(&file.scene, bounces);
    let gpu = resolved.apply(
        &file.scene,
        intersect.apply(GpuScene::new(&file.scene, bounces)),
    );
    let precision_name = match precision {
        Precision::Auto => format!("auto={}", resolved.name()),
        p => p.name().to_string(),
    };
    let start = Instant::now();
    let rendered = runner.backend.render(&gpu);
    let time_ms = start.elapsed().as_secs_f64() * 1e3;
    let hits = (runner.name == "cpu").then(|| criteria::stage_hits(&gpu));
    let row = |c: &Criterion| Row {
        scene: file.name.clone(),
        backend: runner.name.into(),
        precision: precision_name.clone(),
        intersect: intersect.name(),
        criterion: c.measure.name(),
        measured: None,
        threshold: Some(c.threshold),
        status: Status::Fail,
        note: String::new(),
        time_ms,
    };
    let image = match rendered {
        Ok(image) => image,
        Err(e) => {
            return file
                .criteria
                .iter()
                .map(|c| Row {
                    note: format!("render failed: {e}"),
                    ..row(c)
                })
                .collect()
        }
    };
    file.criteria
        .iter()
        .map(|c| {
            let mut r = row(c);
            let figure = match c.measure {
                Measure::NanInf => Some(criteria::non_finite(&image) as f64),
                Measure::Within1 => Some(criteria::within_1(&image, &reference.image)),
                Measure::HitMask => hits
                    .as_ref()
                    .map(|h| criteria::hit_mask_agreement(h, &reference.hits)),
                Measure::Acne => hits.as_ref().map(|h| criteria::acne(h, &reference.hits)),
                Measure::Chaos => {
                    let outside = 1.0 - criteria::within_1(&image, &reference.image);
                    r.threshold = reference.ulp_outside.map(|u| c.threshold * u + 0.01);
                    Some(outside)
                }
            };
            let Some(figure) = figure else {
                r.status = Status::NotApplicable;
                r.note = "this backend gives no hit ids (CPU stage path only)".into();
                return r;
            };
            r.measured = Some(figure);
            let threshold = r.threshold.unwrap_or(c.threshold);
            let limit = file
                .limits
                .iter()
                .find(|l| l.applies(runner.name, resolved.name(), intersect.name(), c.measure));
            r.status = match (c.holds(figure, threshold), limit) {
                (true, None) => Status::Pass,
                (true, Some(_)) => {
                    r.note = "passes: its declared limit is no longer reached".into();
                    Status::Pass
                }
                (false, Some(l)) => {
                    r.note = l.reason.clone();
                    Status::Limit
                }
                (false, None) => Status::Fail,
            };
            r
        })
        .collect()
}
