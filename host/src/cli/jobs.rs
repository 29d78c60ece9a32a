//! Tiles as jobs for an existing scheduler (docs/jobs.md): `strata render --tile I/N`
//! writes one band of rows and a JSON sidecar saying what it is; `strata assemble` checks
//! that the tiles are one complete, intact set and joins them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use strata::backend::AnyBackend;
use strata::image_io::{self, Format, Image, Outputs};

use super::render::{load_scene, RenderArgs};

/// `--tile I/N`: the I-th (0-based) of N bands of rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    pub index: u32,
    pub count: u32,
}

/// clap value parser for `--tile I/N` (0 <= I < N).
pub fn parse_tile(s: &str) -> Result<Tile, String> {
    let (i, n) = s
        .split_once('/')
        .ok_or_else(|| format!("{s:?} is not I/N (the I-th of N tiles, 0-based)"))?;
    let number = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|e| format!("{s:?}: {t:?} is not a count ({e})"))
    };
    let (index, count) = (number(i)?, number(n)?);
    if count == 0 {
        return Err(format!("{s:?}: N must be at least 1"));
    }
    if index >= count {
        return Err(format!(
            "{s:?}: I must be in 0..{count} (tiles are 0-based)"
        ));
    }
    Ok(Tile { index, count })
}

/// The rows of tile `index` of `count` in an image `height` rows high:
/// [floor(index * height / count), floor((index + 1) * height / count)).
pub fn rows(index: u32, count: u32, height: u32) -> std::ops::Range<u32> {
    let at = |i: u32| (i as u64 * height as u64 / count as u64) as u32;
    at(index)..at(index + 1)
}

/// What a tile's sidecar (`TILE.json`) records: enough for `assemble` to tell tiles of one
/// render from any other, and a tile file from a damaged one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// The format's version (this is 1).
    pub strata_tile: u32,
    /// The scene file as given (for messages; the hash is what is compared).
    pub scene: String,
    /// CRC-32 of the scene file's bytes, and their length.
    pub scene_crc32: u32,
    pub scene_bytes: u64,
    pub settings: Settings,
    /// The frame of the scene's camera path (`--frames K..K --tile I/N`); absent for the
    /// scene's `[camera]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<u32>,
    /// This tile's index, the number of tiles, the whole image's size, this tile's rows.
    pub tile: u32,
    pub tiles: u32,
    pub width: u32,
    pub height: u32,
    pub rows: [u32; 2],
    /// Length and CRC-32 of the tile's PFM file.
    pub data_bytes: u64,
    pub data_crc32: u32,
}

/// The settings that change the pixels: tiles rendered with other settings do not join.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Settings {
    pub backend: String,
    pub algorithm: String,
    pub layout: String,
    pub pipeline: String,
    pub intersect: String,
    /// The resolved `--precision` (f32 or f64); absent in sidecars written before it.
    #[serde(default = "f32_name")]
    pub precision: String,
    pub bounces: u32,
    /// `--accumulate` as rendered (stack or forward); sidecars from before it was
    /// recorded were rendered with the stack.
    #[serde(default = "stack")]
    pub accumulate: String,
    /// Layers traced after the bounce cut-off (`--tolerance`); 0 in sidecars from before it.
    #[serde(default)]
    pub layers: u32,
}

fn stack() -> String {
    "stack".into()
}

fn f32_name() -> String {
    "f32".into()
}

/// Where a tile's sidecar lives: the tile's file name with `.json` appended.
pub fn sidecar_path(tile: &Path) -> PathBuf {
    let mut s = tile.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// `strata render SCENE --tile I/N -o TILE.pfm`.
pub fn render_tile(a: &RenderArgs, tile: Tile) -> anyhow::Result<()> {
    render_tile_of_frame(a, tile, None)
}

/// [`render_tile`] of `frame` of the scene's camera path (`--frames K..K --tile I/N`), the
/// tile written to `output`.
pub fn render_tile_of_frame(
    a: &RenderArgs,
    tile: Tile,
    frame: Option<(u32, &Path)>,
) -> anyhow::Result<()> {
    let output = frame.map_or(a.output.as_path(), |(_, out)| out);
    if a.algorithm != super::render::Algorithm::Layered {
        bail!("--tile renders with --algorithm layered only");
    }
    if a.devices.is_some() {
        bail!("--devices renders whole images: it does not combine with --tile");
    }
    if a.float_out.is_some() {
        bail!("--tile writes the tile's floats to -o; --float-out applies to `strata assemble`");
    }
    if Format::from_extension(output)? != Format::Pfm {
        bail!(
            "--tile: {}: a tile is written as PFM; name a .pfm file",
            output.display()
        );
    }
    super::options::check(a.algorithm, a.backend, a.layout.as_slice())?;
    let accumulate = super::render::accumulate_for(a.pipeline, a.accumulate, a.compact())?;
    let scene_bytes =
        std::fs::read(&a.scene).with_context(|| format!("cannot read {}", a.scene.display()))?;
    let (scene, bounces) = load_scene(&a.scene, a.bounces)?;
    let scene = match frame {
        Some((k, _)) => {
            let (_, path) = strata::scene::load_with_path(&a.scene)?;
            let camera = path.camera_at(k, &a.scene.display().to_string())?;
            strata::scene::path::with_camera(&scene, camera)
        }
        None => scene,
    };
    if tile.count > scene.height {
        bail!(
            "--tile {}/{}: {} tiles of an image {} rows high; at most {} (a tile is at least one row)",
            tile.index,
            tile.count,
            tile.count,
            scene.height,
            scene.height
        );
    }
    let sidecar = sidecar_path(output);
    let pending = Outputs::prepare(&[(output, None)], &[a.scene.as_path()])?;

    let layout = a.layout.unwrap_or_default();
    let (mut b, chose) = AnyBackend::open_for(a.backend, layout, scene.spheres.len())?;
    if let Some(chose) = chose {
        eprintln!("strata: {chose}");
    }
    let layout = layout.resolve(b.kind(), scene.spheres.len());
    let chose = b.set_pipeline_for(a.pipeline, scene.spheres.len(), scene.lights.len())?;
    super::render::say_pipeline(chose);
    let (pipeline, _) = a.pipeline.on(&b, scene.spheres.len(), scene.lights.len());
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
    let band = rows(tile.index, tile.count, scene.height);
    let bar = super::progress::start(
        &format!(
            "rendering tile {}/{} of {}{}",
            tile.index,
            tile.count,
            a.scene.display(),
            frame.map_or(String::new(), |(k, _)| format!(", frame {k}"))
        ),
        Some(0),
    );
    let progress = |done: u64, total: u64| {
        if let Some(bar) = &bar {
            bar.set_length(total);
            bar.set_position(done);
        }
    };
    let start = Instant::now();
    let rendered = b.render_rows_progress(&gpu, band.clone(), &progress);
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let (image, _) = rendered?;
    let elapsed = start.elapsed();

    // The bytes commit writes, encoded once more for their checksum.
    let mut data = Vec::new();
    image_io::encode_pfm(&image, &mut data)?;
    let record = Sidecar {
        strata_tile: 1,
        scene: a.scene.display().to_string(),
        scene_crc32: crc32fast::hash(&scene_bytes),
        scene_bytes: scene_bytes.len() as u64,
        settings: Settings {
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
        },
        frame: frame.map(|(k, _)| k),
        tile: tile.index,
        tiles: tile.count,
        width: scene.width,
        height: scene.height,
        rows: [band.start, band.end],
        data_bytes: data.len() as u64,
        data_crc32: crc32fast::hash(&data),
    };
    // The tile first, then its sidecar: a sidecar never describes data not yet written, and
    // a stale one no longer matches the checksum of the new data.
    pending.commit(&image)?;
    let json = serde_json::to_vec_pretty(&record)?;
    image_io::write_atomic(&sidecar, |w| w.write_all(&json))?;
    eprintln!(
        "{}: tile {}/{} (rows {}..{} of {}x{}) on {}: {:.1} ms -> {}, {}",
        a.scene.display(),
        tile.index,
        tile.count,
        band.start,
        band.end,
        scene.width,
        scene.height,
        b.describe(),
        elapsed.as_secs_f64() * 1e3,
        output.display(),
        sidecar.display()
    );
    Ok(())
}

#[derive(clap::Args)]
pub struct AssembleArgs {
    /// The tiles (the .pfm files `strata render --tile` wrote; each with its .json sidecar).
    #[arg(required = true)]
    pub tiles: Vec<PathBuf>,
    /// The whole image: .png (8-bit) or .pfm (float).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the unclamped linear image to this .pfm file.
    #[arg(long)]
    pub float_out: Option<PathBuf>,
}

/// One tile, read and checked against its own sidecar.
fn read_tile(path: &Path) -> anyhow::Result<(Sidecar, Image)> {
    let side = sidecar_path(path);
    let json = std::fs::read(&side).with_context(|| {
        format!(
            "tile {}: cannot read its sidecar {} (is it a `strata render --tile` output?)",
            path.display(),
            side.display()
        )
    })?;
    let record: Sidecar = serde_json::from_slice(&json).with_context(|| {
        format!(
            "tile {}: its sidecar {} is not a strata tile record",
            path.display(),
            side.display()
        )
    })?;
    if record.strata_tile != 1 {
        bail!(
            "tile {}: sidecar format version {} (this strata reads 1)",
            path.display(),
            record.strata_tile
        );
    }
    let data =
        std::fs::read(path).with_context(|| format!("tile {}: cannot read it", path.display()))?;
    if data.len() as u64 != record.data_bytes {
        bail!(
            "tile {}: {} bytes, its sidecar records {}: truncated or replaced; render it again",
            path.display(),
            data.len(),
            record.data_bytes
        );
    }
    if crc32fast::hash(&data) != record.data_crc32 {
        bail!(
            "tile {}: its data does not match the checksum in {}: corrupted; render it again",
            path.display(),
            side.display()
        );
    }
    let expect = rows(record.tile, record.tiles.max(1), record.height);
    if record.tiles == 0 || record.tile >= record.tiles || [expect.start, expect.end] != record.rows
    {
        bail!(
            "tile {}: its sidecar's tile {}/{} and rows {:?} do not agree",
            path.display(),
            record.tile,
            record.tiles,
            record.rows
        );
    }
    let image =
        image_io::decode_pfm(&data).map_err(|e| anyhow::anyhow!("tile {}: {e}", path.display()))?;
    if image.width != record.width || image.height != expect.end - expect.start {
        bail!(
            "tile {}: {}x{} pixels, its sidecar says {}x{}",
            path.display(),
            image.width,
            image.height,
            record.width,
            expect.end - expect.start
        );
    }
    Ok((record, image))
}

/// `strata assemble TILE... -o OUT`.
pub fn assemble(a: AssembleArgs) -> anyhow::Result<()> {
    let mut outputs = vec![(a.output.as_path(), None)];
    if let Some(pfm) = &a.float_out {
        if Format::from_extension(pfm)? != Format::Pfm {
            bail!(
                "--float-out {}: the float image is written as PFM; name a .pfm file",
                pfm.display()
            );
        }
        outputs.push((pfm.as_path(), None));
    }
    let sidecars: Vec<PathBuf> = a.tiles.iter().map(|t| sidecar_path(t)).collect();
    let inputs: Vec<&Path> = a
        .tiles
        .iter()
        .chain(&sidecars)
        .map(PathBuf::as_path)
        .collect();
    let pending = Outputs::prepare(&outputs, &inputs)?;

    let mut first: Option<(PathBuf, Sidecar)> = None;
    let mut by_index: BTreeMap<u32, (PathBuf, Image)> = BTreeMap::new();
    for path in &a.tiles {
        let (record, image) = read_tile(path)?;
        if let Some((first_path, f)) = &first {
            let differs = |what: &str, this: String, that: String| {
                anyhow::anyhow!(
                    "tile {}: {what} {this}, but {} has {that}: not tiles of one render",
                    path.display(),
                    first_path.display()
                )
            };
            if (record.scene_crc32, record.scene_bytes) != (f.scene_crc32, f.scene_bytes) {
                return Err(differs(
                    "is of another scene file:",
                    format!("{} (crc32 {:08x})", record.scene, record.scene_crc32),
                    format!("{} (crc32 {:08x})", f.scene, f.scene_crc32),
                ));
            }
            if record.frame != f.frame {
                let show = |frame: Option<u32>| {
                    frame.map_or("the scene's [camera]".to_string(), |k| format!("frame {k}"))
                };
                return Err(differs("is of", show(record.frame), show(f.frame)));
            }
            if record.settings != f.settings {
                return Err(differs(
                    "has settings",
                    format!("{:?}", record.settings),
                    format!("{:?}", f.settings),
                ));
            }
            if record.tiles != f.tiles {
                return Err(differs(
                    "is one of",
                    format!("{} tiles", record.tiles),
                    format!("{}", f.tiles),
                ));
            }
            if (record.width, record.height) != (f.width, f.height) {
                return Err(differs(
                    "is of an image",
                    format!("{}x{}", record.width, record.height),
                    format!("{}x{}", f.width, f.height),
                ));
            }
        } else {
            first = Some((path.clone(), record.clone()));
        }
        if let Some((other, _)) = by_index.get(&record.tile) {
            bail!(
                "tile {}/{} is given twice: {} and {}",
                record.tile,
                record.tiles,
                other.display(),
                path.display()
            );
        }
        by_index.insert(record.tile, (path.clone(), image));
    }
    let (_, f) = first.expect("clap requires one tile");
    let missing: Vec<String> = (0..f.tiles)
        .filter(|i| !by_index.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        bail!(
            "tile{} {} of {} missing (have {} of {})",
            if missing.len() == 1 { "" } else { "s" },
            missing.join(", "),
            f.tiles,
            by_index.len(),
            f.tiles
        );
    }
    let mut image = Image::new(f.width, f.height);
    for (index, (_, tile)) in &by_index {
        let band = rows(*index, f.tiles, f.height);
        let start = (band.start * f.width) as usize;
        image.pixels[start..start + tile.pixels.len()].copy_from_slice(&tile.pixels);
    }
    pending.commit(&image)?;
    let mut written = a.output.display().to_string();
    if let Some(pfm) = &a.float_out {
        written += &format!(", {}", pfm.display());
    }
    eprintln!(
        "{}: {} tiles, {}x{} -> {written}",
        f.scene, f.tiles, f.width, f.height
    );
    Ok(())
}
