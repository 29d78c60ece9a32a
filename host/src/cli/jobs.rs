//! Tiles as jobs for an existing scheduler (docs/jobs.md): `strata render --tile SET/N`
//! writes bands of rows, each with a JSON sidecar saying what it is, all from one backend
//! session; `strata assemble` (assemble.rs) checks that the tiles are one complete,
//! intact set and joins them.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use strata::backend::AnyBackend;
use strata::image_io::{self, Format};
use strata::outputs::OutputSet;

pub use super::assemble::{assemble, scene_hash, sidecar_path, AssembleArgs, Settings, Sidecar};
use super::frames::Pattern;
use super::render::{load_scene, RenderArgs};

/// `--tile SET/N`: the tiles of SET (0-based, ascending, each once) of N bands of rows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tiles {
    pub indices: Vec<u32>,
    pub count: u32,
}

impl Tiles {
    /// "3/64", "0..7/64" (a range with both ends included, as `--frames`), "0,5,9/64".
    fn show(&self) -> String {
        let contiguous = self.indices.windows(2).all(|w| w[1] == w[0] + 1);
        let set = match self.indices.as_slice() {
            [one] => one.to_string(),
            [first, .., last] if contiguous => format!("{first}..{last}"),
            many => many
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(","),
        };
        format!("{set}/{}", self.count)
    }
}

/// clap value parser for `--tile SET/N`: SET is a comma-separated list of tile indices
/// `I` and inclusive ranges `A..B`, each in 0..N and none twice.
pub fn parse_tile(s: &str) -> Result<Tiles, String> {
    let (set, n) = s.rsplit_once('/').ok_or_else(|| {
        format!("{s:?} is not I/N (the I-th of N tiles, 0-based; or A..B/N, or I,J,K/N)")
    })?;
    let number = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|e| format!("{s:?}: {t:?} is not a count ({e})"))
    };
    let count = number(n)?;
    if count == 0 {
        return Err(format!("{s:?}: N must be at least 1"));
    }
    let mut indices = Vec::new();
    for item in set.split(',') {
        let (first, last) = match item.split_once("..") {
            Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
            None => {
                let i = number(item)?;
                (i, i)
            }
        };
        if first > last {
            return Err(format!(
                "{s:?}: {item:?} runs backwards (A..B includes both ends; A <= B)"
            ));
        }
        if last >= count {
            return Err(format!(
                "{s:?}: tile {last} is not in 0..{count} (tiles are 0-based)"
            ));
        }
        indices.extend(first..=last);
    }
    indices.sort_unstable();
    if let Some(w) = indices.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("{s:?}: tile {} is listed twice", w[0]));
    }
    Ok(Tiles { indices, count })
}

/// The rows of tile `index` of `count` in an image `height` rows high:
/// [floor(index * height / count), floor((index + 1) * height / count)).
pub fn rows(index: u32, count: u32, height: u32) -> std::ops::Range<u32> {
    let at = |i: u32| (i as u64 * height as u64 / count as u64) as u32;
    at(index)..at(index + 1)
}

/// Each tile's file: -o itself for one tile, else -o's one `%d` or `%0Nd` replaced by the
/// tile's index. With `--frames K..K` the `%d` is the frame's (one tile only).
fn tile_paths(a: &RenderArgs, tiles: &Tiles, frame: Option<u32>) -> anyhow::Result<Vec<PathBuf>> {
    let pattern = a.output.to_string_lossy().contains('%');
    if let Some(k) = frame {
        if tiles.indices.len() > 1 {
            bail!(
                "--frames {k}..{k} --tile {}: with --frames, -o's %d is the frame number, so \
                 each run renders one tile of the frame; give one tile",
                tiles.show()
            );
        }
        let out = match pattern {
            true => Pattern::parse("-o", &a.output)?.path(k),
            false => a.output.clone(),
        };
        return Ok(vec![out]);
    }
    match (pattern, tiles.indices.as_slice()) {
        (false, [_]) => Ok(vec![a.output.clone()]),
        (false, _) => bail!(
            "--tile {} renders {} tiles: name their files with one %d or %0Nd in -o, \
             replaced by each tile's index (-o tiles/t%04d.pfm)",
            tiles.show(),
            tiles.indices.len()
        ),
        (true, _) => {
            let p = Pattern::parse("-o", &a.output).map_err(|_| {
                anyhow::anyhow!(
                    "-o {}: name each tile's file with one %d or %0Nd, replaced by the \
                     tile's index (-o tiles/t%04d.pfm), and no other %",
                    a.output.display()
                )
            })?;
            Ok(tiles.indices.iter().map(|&i| p.path(i)).collect())
        }
    }
}

/// `strata render SCENE --tile SET/N -o t%04d.pfm`, of `frame` of the scene's camera path
/// (`--frames K..K --tile I/N`) when given. Every tile's file is checked before the first
/// render; the backend is opened once for all the tiles; each tile and its sidecar are
/// written as soon as the tile is rendered.
pub fn render_tiles(a: &RenderArgs, tiles: &Tiles, frame: Option<u32>) -> anyhow::Result<()> {
    if a.algorithm != super::render::Algorithm::Layered {
        bail!("--tile renders with --algorithm layered only");
    }
    if a.devices.is_some() {
        bail!("--devices renders whole images: it does not combine with --tile");
    }
    if a.float_out.is_some() {
        bail!("--tile writes the tile's floats to -o; --float-out applies to `strata assemble`");
    }
    let outputs = tile_paths(a, tiles, frame)?;
    for output in &outputs {
        if Format::from_extension(output)? != Format::Pfm {
            bail!(
                "--tile: {}: a tile is written as PFM; name a .pfm file",
                output.display()
            );
        }
    }
    super::options::check(a.algorithm, a.backend, a.layout.as_slice())?;
    let accumulate = super::render::accumulate_for(a.pipeline, a.accumulate, a.compact())?;
    let scene_bytes =
        std::fs::read(&a.scene).with_context(|| format!("cannot read {}", a.scene.display()))?;
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    super::glass::refuse(&scene, &a.scene, a.algorithm)?;
    let pipeline = super::glass::launch(&scene, &a.scene, a.pipeline, accumulate, a.compact())?;
    let scene = match frame {
        Some(k) => {
            let (_, path) = strata::scene::load_with_path(&a.scene)?;
            let camera = path.camera_at(k, &a.scene.display().to_string())?;
            strata::scene::path::with_camera(&scene, camera)
        }
        None => scene,
    };
    if tiles.count > scene.height {
        bail!(
            "--tile {}: {} of an image {} high; at most {} (a tile is at least one row)",
            tiles.show(),
            super::plural(tiles.count as usize, "tile"),
            super::plural(scene.height as usize, "row"),
            scene.height
        );
    }
    // Each tile and its sidecar are one transaction: both checked (neither may be the
    // scene), written to temporaries and renamed only once both are complete. Every
    // tile's pair is checked now (and let go: a set of many tiles would hold too many
    // temporary files) so that a bad path fails before the first render.
    let prepare =
        |out: &Path| OutputSet::prepare(&[out, sidecar_path(out).as_path()], &[a.scene.as_path()]);
    for out in &outputs {
        drop(prepare(out)?);
    }

    let layout = a.layout.unwrap_or_default();
    let (mut b, chose) = AnyBackend::open_for(a.backend, layout, scene.spheres.len())?;
    if let Some(chose) = chose {
        eprintln!("strata: {chose}");
    }
    let layout = layout.resolve(b.kind(), scene.spheres.len());
    let chose = b.set_pipeline_for(pipeline, scene.spheres.len(), scene.lights.len())?;
    super::render::say_pipeline(chose);
    let (pipeline, _) = pipeline.on(&b, scene.spheres.len(), scene.lights.len());
    b.set_accumulate(accumulate);
    // Compaction leaves every pixel as it is: tiles with and without it join.
    b.set_compact(a.compact());
    let precision = a.precision().resolve(&scene, bounces);
    let how = super::render::Layered {
        print_plan: a.plan,
        say_memory: a.accumulate.is_some(),
        ..super::render::Layered::of(a, layout.into(), accumulate)
    };
    let gpu = super::render::planned_scene(&scene, bounces, &how);
    if a.plan {
        eprint!("{}", super::render::plan_for(&gpu, &b, &how));
    }
    let start = Instant::now();
    for (&index, output) in tiles.indices.iter().zip(&outputs) {
        let pending = prepare(output)?;
        let band = rows(index, tiles.count, scene.height);
        let bar = super::progress::start(&format!(
            "rendering tile {index}/{} of {}{}",
            tiles.count,
            a.scene.display(),
            frame.map_or(String::new(), |k| format!(", frame {k}"))
        ));
        let progress = |done: u64, total: u64| super::progress::update(&bar, done, total);
        let t = Instant::now();
        let rendered = b.render_rows_progress(&gpu, band.clone(), &progress);
        if let Some(bar) = &bar {
            bar.finish_and_clear();
        }
        let (image, _) = rendered?;
        let elapsed = t.elapsed();

        let mut data = Vec::new();
        image_io::encode_pfm(&image, &mut data)?;
        let settings = Settings {
            backend: format!("{:?}", b.kind()).to_lowercase(),
            algorithm: "layered".into(),
            layout: layout.name().into(),
            pipeline: pipeline.name().into(),
            intersect: a.intersect.name().into(),
            precision: precision.name().into(),
            bounces,
            accumulate: b
                .accumulate_chosen()
                .map_or(accumulate, |(chosen, _)| chosen)
                .name()
                .into(),
            layers: gpu.traced_layers(),
        };
        let record = Sidecar {
            strata_tile: 1,
            strata_version: env!("CARGO_PKG_VERSION").into(),
            scene: a.scene.display().to_string(),
            scene_crc32: crc32fast::hash(&scene_bytes),
            scene_bytes: scene_bytes.len() as u64,
            scene_hash: scene_hash(&scene, &settings),
            settings,
            frame,
            tile: index,
            tiles: tiles.count,
            width: scene.width,
            height: scene.height,
            rows: [band.start, band.end],
            data_bytes: data.len() as u64,
            data_crc32: crc32fast::hash(&data),
        };
        let json = serde_json::to_vec_pretty(&record)?;
        let parts = [data.as_slice(), json.as_slice()];
        pending.commit_with(|i, path, w| {
            w.write_all(parts[i]).map_err(strata::outputs::io_err(path))
        })?;
        eprintln!(
            "{}: tile {index}/{} (rows {}..{} of {}x{}) on {}: {:.1} ms -> {}, {}",
            a.scene.display(),
            tiles.count,
            band.start,
            band.end,
            scene.width,
            scene.height,
            b.describe(),
            elapsed.as_secs_f64() * 1e3,
            output.display(),
            sidecar_path(output).display()
        );
    }
    if tiles.indices.len() > 1 {
        eprintln!(
            "{}: tiles {} in one session: {:.1} ms",
            a.scene.display(),
            tiles.show(),
            start.elapsed().as_secs_f64() * 1e3
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_sets() {
        let t = |s| parse_tile(s).map(|t| (t.indices, t.count));
        assert_eq!(t("3/64"), Ok((vec![3], 64)));
        assert_eq!(t("0..3/64"), Ok((vec![0, 1, 2, 3], 64)));
        assert_eq!(t("0..=1/2"), Ok((vec![0, 1], 2)));
        assert_eq!(t("9,0,5/64"), Ok((vec![0, 5, 9], 64)));
        assert_eq!(t("0..1,7/8"), Ok((vec![0, 1, 7], 8)));
        for bad in [
            "3/2", "0/0", "a/b", "1", "-1/2", "2/2", "0..8/8", "3..1/8", "1,1/4", "0..2,2/4",
            ",/4", "/4",
        ] {
            assert!(parse_tile(bad).is_err(), "{bad}");
        }
        let show = |s| parse_tile(s).unwrap().show();
        assert_eq!(show("0..7/64"), "0..7/64");
        assert_eq!(show("5,0,9/64"), "0,5,9/64");
        assert_eq!(show("3/4"), "3/4");
    }
}
