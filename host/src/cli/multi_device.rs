//! `strata render --devices all|0,2,3`: one render on several devices of one backend
//! (strata::backend::devices; docs/jobs.md "Several devices in one render").

use std::time::Instant;

use anyhow::bail;
use strata::backend::devices::{self, DeviceList};
use strata::backend::{choose_layout, BackendKind, Layout, LayoutChoice};
use strata::image_io::{Format, Outputs, Rendered};

use super::plural;
use super::render::{load_scene, Algorithm, RenderArgs};

/// The devices `--devices list` takes on `backend`, the layout for a scene of `spheres`
/// spheres (auto resolved, with why) and the band height for an image `height` rows high.
pub struct Plan {
    pub ordinals: Vec<usize>,
    pub labels: Vec<String>,
    pub layout: Layout,
    pub chose: Option<String>,
    pub band_rows: u32,
}

pub fn plan(
    backend: BackendKind,
    list: &DeviceList,
    layout: Option<LayoutChoice>,
    band_rows: Option<u32>,
    spheres: usize,
    height: u32,
) -> anyhow::Result<Plan> {
    let ordinals = devices::resolve(backend, list)?;
    let labels = ordinals
        .iter()
        .map(|&n| devices::label(backend, n))
        .collect();
    let (layout, chose) = match layout.unwrap_or_default() {
        LayoutChoice::Auto => {
            let (l, why) = choose_layout(backend, spheres);
            (l, Some(format!("--layout auto: {} ({why})", l.name())))
        }
        LayoutChoice::Given(l) => (l, None),
    };
    let band_rows = band_rows
        .unwrap_or_else(|| devices::default_band_rows(height, ordinals.len()))
        .min(height);
    Ok(Plan {
        ordinals,
        labels,
        layout,
        chose,
        band_rows,
    })
}

/// "cuda[0], cuda[1]: bands of 64 rows (128 bands)".
pub fn describe(plan: &Plan, height: u32) -> String {
    format!(
        "{}: bands of {} (of {})",
        plan.labels.join(", "),
        plural(plan.band_rows as usize, "row"),
        plural(devices::bands(height, plan.band_rows) as usize, "band")
    )
}

pub fn render_devices(a: &RenderArgs, list: &DeviceList) -> anyhow::Result<()> {
    if a.tile.is_some() {
        bail!("--devices renders whole images: it does not combine with --tile");
    }
    if a.algorithm != Algorithm::Layered {
        bail!("--devices renders with --algorithm layered only");
    }
    super::options::check(a.algorithm, a.backend, a.layout.as_slice())?;
    if a.plan {
        bail!("--plan prints the plan of one device's render; use it without --devices");
    }
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    super::glass::refuse(&scene, &a.scene, a.algorithm)?;
    let accumulate = super::render::accumulate_for(a.pipeline, a.accumulate, a.compact())?;
    let pipeline = super::glass::launch(&scene, &a.scene, a.pipeline, accumulate, a.compact())?;
    let mut outputs = vec![(a.output.as_path(), None)];
    if let Some(pfm) = &a.float_out {
        super::check_float_out(pfm)?;
        outputs.push((pfm.as_path(), None));
    }
    let pending = Outputs::prepare(&outputs, &[a.scene.as_path()])?;
    let plan = plan(
        a.backend,
        list,
        a.layout,
        a.band_rows,
        scene.spheres.len(),
        scene.height,
    )?;
    if let Some(chose) = &plan.chose {
        eprintln!("strata: {chose}");
    }
    let how = super::render::Layered {
        pipeline,
        ..super::render::Layered::of(a, plan.layout.into(), accumulate)
    };
    let gpu = super::render::planned_scene(&scene, bounces, &how);
    let rgb8 = a.float_out.is_none() && Format::from_extension(&a.output)? == Format::Png;
    let bar = super::progress::start(&format!(
        "rendering {} on {}",
        a.scene.display(),
        plan.labels.join(", ")
    ));
    let progress = |done: u64, total: u64| super::progress::update(&bar, done, total);
    let open = |i: usize| {
        let mut b = devices::open(a.backend, plan.layout, plan.ordinals[i])?;
        let chose = b.set_pipeline_for(pipeline, scene.spheres.len(), scene.lights.len())?;
        if i == 0 {
            super::render::say_pipeline(chose);
        }
        b.set_compact(a.compact());
        b.set_accumulate(how.accumulate);
        Ok(b)
    };
    let start = Instant::now();
    let rendered = devices::render(&plan.labels, open, &gpu, plan.band_rows, rgb8, &progress);
    let elapsed = start.elapsed();
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let (image, shares) = rendered?;
    match &image {
        Rendered::Float(image) => pending.commit(image)?,
        Rendered::Rgb8(image) => pending.commit_rgb8(image)?,
    }
    let mut written = a.output.display().to_string();
    if let Some(pfm) = &a.float_out {
        written += &format!(", {}", pfm.display());
    }
    eprintln!(
        "{}: {}x{}, {}, layered on {}: {:.1} ms -> {written}",
        a.scene.display(),
        scene.width,
        scene.height,
        plural(bounces as usize, "bounce"),
        describe(&plan, scene.height),
        elapsed.as_secs_f64() * 1e3,
    );
    for s in &shares {
        eprintln!(
            "  {}: {}, {}, {:.1} ms busy ({})",
            s.label,
            plural(s.bands as usize, "band"),
            plural(s.rows as usize, "row"),
            s.busy.as_secs_f64() * 1e3,
            s.describe
        );
    }
    Ok(())
}
