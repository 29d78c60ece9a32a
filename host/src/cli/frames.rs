//! `strata render --frames A..B`: one image per frame of the scene's camera path
//! (`[[camera.key]]`, docs/spec.md), rendered in one session whose camera is updated in
//! place between frames (docs/jobs.md "Frames as jobs").

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use std::sync::Arc;

use strata::backend::{devices, AnyBackend};
use strata::image_io::{Format, Outputs, Rendered};
use strata::scene::{self, gpu::GpuScene, path::with_camera};

use super::render::{Algorithm, RenderArgs};

/// `--frames A..B` (both ends included) or `--frames K` (= K..K).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frames {
    pub first: u32,
    pub last: u32,
}

/// clap value parser for `--frames`.
pub fn parse_frames(s: &str) -> Result<Frames, String> {
    let number = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|e| format!("{s:?}: {t:?} is not a frame number ({e})"))
    };
    let (first, last) = match s.split_once("..") {
        Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
        None => {
            let k = number(s)?;
            (k, k)
        }
    };
    if first > last {
        return Err(format!(
            "{s:?}: the first frame is after the last (A..B includes both; K..K is one frame)"
        ));
    }
    Ok(Frames { first, last })
}

/// A frame file name: `path` with its one `%d` or `%0Nd` (N a digit 1..9) replaced by the
/// frame number, zero-padded to N digits.
#[derive(Clone, Debug)]
pub struct Pattern {
    before: String,
    width: usize,
    after: String,
}

impl Pattern {
    pub fn parse(option: &str, path: &Path) -> anyhow::Result<Pattern> {
        let s = path
            .to_str()
            .with_context(|| format!("{option} {}: not UTF-8", path.display()))?;
        let hint = "with --frames, name one file per frame with one %d or %0Nd (out_%04d.png)";
        let Some(at) = s.find('%') else {
            bail!("{option} {s}: {hint}");
        };
        let rest = &s[at + 1..];
        let (width, len) = match rest.as_bytes() {
            [b'd', ..] => (0, 1),
            [b'0', n @ b'1'..=b'9', b'd', ..] => ((n - b'0') as usize, 3),
            _ => bail!("{option} {s}: {hint}"),
        };
        let after = &rest[len..];
        if after.contains('%') {
            bail!("{option} {s}: more than one %; {hint}");
        }
        Ok(Pattern {
            before: s[..at].to_string(),
            width,
            after: after.to_string(),
        })
    }

    pub fn path(&self, frame: u32) -> PathBuf {
        PathBuf::from(format!(
            "{}{frame:0w$}{}",
            self.before,
            self.after,
            w = self.width
        ))
    }
}

/// `strata render SCENE --frames A..B -o out_%04d.png`.
pub fn render_frames(a: &RenderArgs, frames: Frames) -> anyhow::Result<()> {
    if let Some(tiles) = &a.tile {
        if frames.first != frames.last {
            bail!(
                "--tile renders one frame's tile: give one frame, --frames K..K (not {}..{})",
                frames.first,
                frames.last
            );
        }
        // A tile's name may carry the frame number too (f%04d_t3.pfm).
        return super::jobs::render_tiles(a, tiles, Some(frames.first));
    }
    if a.algorithm != Algorithm::Layered {
        bail!("--frames renders with --algorithm layered only");
    }
    super::options::check(a.algorithm, a.backend, a.layout.as_slice())?;
    if a.plan {
        bail!("--plan prints the plan of one render; use it without --frames");
    }
    let accumulate = super::render::accumulate_for(a.pipeline, a.accumulate, a.compact())?;
    let mut how = super::render::Layered::of(a, a.layout.unwrap_or_default(), accumulate);
    let output = Pattern::parse("-o", &a.output)?;
    // Refuses a bad extension before any render.
    let png_only =
        Format::from_extension(&output.path(frames.first))? == Format::Png && a.float_out.is_none();
    let float_out = match &a.float_out {
        Some(pfm) => {
            let pattern = Pattern::parse("--float-out", pfm)?;
            super::check_float_out(&pattern.path(frames.first))?;
            Some(pattern)
        }
        None => None,
    };
    let (scene, path) = scene::load_with_path(&a.scene)?;
    super::glass::refuse(&scene, &a.scene, a.algorithm)?;
    how.pipeline = super::glass::launch(&scene, &a.scene, a.pipeline, accumulate, a.compact())?;
    let bounces = a.bounces.unwrap_or(scene.max_bounces);
    let file = a.scene.display().to_string();
    // Every frame's camera before the first render: a bad frame fails now, not hours in.
    let cameras = (frames.first..=frames.last)
        .map(|f| path.camera_at(f, &file).map(|c| (f, c)))
        .collect::<Result<Vec<_>, _>>()?;

    // Every frame's outputs checked before the first render: none may be the scene, none
    // unwritable, no two frames one file (a frame that fails must not follow others
    // already written).
    let all_outputs: Vec<std::path::PathBuf> = cameras
        .iter()
        .flat_map(|&(frame, _)| {
            std::iter::once(output.path(frame)).chain(float_out.as_ref().map(|p| p.path(frame)))
        })
        .collect();
    let all: Vec<&std::path::Path> = all_outputs.iter().map(|p| p.as_path()).collect();
    strata::outputs::check(&all, &[a.scene.as_path()])?;

    // Renders, writes and logs every frame, each rendered by `render`.
    let frame_loop = |render: &mut dyn FnMut(&GpuScene) -> anyhow::Result<Rendered>| {
        for &(frame, camera) in &cameras {
            let out = output.path(frame);
            let pfm = float_out.as_ref().map(|p| p.path(frame));
            let mut outputs = vec![(out.as_path(), None)];
            if let Some(pfm) = &pfm {
                outputs.push((pfm.as_path(), None));
            }
            // Each frame is one transaction of its own (spec.md "Output").
            let pending = Outputs::prepare(&outputs, &[a.scene.as_path()])?;
            let gpu = super::render::planned_scene(&with_camera(&scene, camera), bounces, &how);
            let t = Instant::now();
            match render(&gpu)? {
                Rendered::Float(image) => pending.commit(&image)?,
                Rendered::Rgb8(image) => pending.commit_rgb8(&image)?,
            }
            let mut written = out.display().to_string();
            if let Some(pfm) = &pfm {
                written += &format!(", {}", pfm.display());
            }
            eprintln!(
                "{file}: frame {frame}: {:.1} ms -> {written}",
                t.elapsed().as_secs_f64() * 1e3
            );
        }
        anyhow::Ok(())
    };
    let start = Instant::now();
    let on = match &a.devices {
        // Every device opened once, its session updated frame to frame.
        Some(list) => {
            let plan = super::multi_device::plan(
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
            let open = |i: usize| {
                let mut b = devices::open(a.backend, plan.layout, plan.ordinals[i])?;
                let chose =
                    b.set_pipeline_for(how.pipeline, scene.spheres.len(), scene.lights.len())?;
                if i == 0 {
                    super::render::say_pipeline(chose);
                }
                b.set_compact(a.compact());
                b.set_accumulate(how.accumulate);
                Ok(b)
            };
            devices::with_pool(&plan.labels, open, |pool| {
                frame_loop(&mut |gpu| {
                    let scene = Arc::new(gpu.clone());
                    Ok(pool.render(&scene, plan.band_rows, png_only, &|_, _| {})?.0)
                })
            })??;
            super::multi_device::describe(&plan, scene.height)
        }
        None => {
            let (mut b, chose) =
                AnyBackend::open_for(a.backend, a.layout.unwrap_or_default(), scene.spheres.len())?;
            if let Some(chose) = chose {
                eprintln!("strata: {chose}");
            }
            super::render::say_pipeline(b.set_pipeline_for(
                how.pipeline,
                scene.spheres.len(),
                scene.lights.len(),
            )?);
            b.set_compact(a.compact());
            b.set_accumulate(how.accumulate);
            frame_loop(&mut |gpu| {
                Ok(if png_only {
                    Rendered::Rgb8(b.render_rgb8_progress(gpu, &|_, _| {})?.0)
                } else {
                    Rendered::Float(b.render_progress(gpu, &|_, _| {})?.0)
                })
            })?;
            b.describe()
        }
    };
    eprintln!(
        "{file}: frames {}..{} ({}x{}, {}) on {on}: {:.1} ms",
        frames.first,
        frames.last,
        scene.width,
        scene.height,
        super::plural(bounces as usize, "bounce"),
        start.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_names_and_ranges() {
        let p = Pattern::parse("-o", Path::new("out/f_%04d.png")).unwrap();
        assert_eq!(p.path(7), PathBuf::from("out/f_0007.png"));
        assert_eq!(p.path(123456), PathBuf::from("out/f_123456.png"));
        let p = Pattern::parse("-o", Path::new("f%d.pfm")).unwrap();
        assert_eq!(p.path(12), PathBuf::from("f12.pfm"));
        for bad in [
            "out.png",
            "f_%s.png",
            "f_%4d.png",
            "%d_%d.png",
            "f_%00d.png",
        ] {
            assert!(Pattern::parse("-o", Path::new(bad)).is_err(), "{bad}");
        }
        assert_eq!(parse_frames("3..5"), Ok(Frames { first: 3, last: 5 }));
        assert_eq!(parse_frames("4"), Ok(Frames { first: 4, last: 4 }));
        assert_eq!(parse_frames("4..=4"), Ok(Frames { first: 4, last: 4 }));
        for bad in ["5..3", "a..b", "-1..2", "1..", ""] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }
}
