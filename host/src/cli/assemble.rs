//! `strata assemble`: a tile's sidecar (what `strata render --tile` records beside each
//! tile), and the check that tiles are one complete, intact set of one render before they
//! are joined (docs/jobs.md).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use strata::image_io::{self, Image, Outputs};

use super::jobs::rows;

/// What a tile's sidecar (`TILE.json`) records: enough for `assemble` to tell tiles of one
/// render from any other, and a tile file from a damaged one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// The format's version (this is 1).
    pub strata_tile: u32,
    /// The strata that rendered it; absent in sidecars of strata before it was recorded.
    #[serde(default)]
    pub strata_version: String,
    /// The scene file as given (for messages; the hash is what is compared).
    pub scene: String,
    /// CRC-32 of the scene file's bytes, and their length.
    pub scene_crc32: u32,
    pub scene_bytes: u64,
    /// [`scene_hash`] of the scene as rendered and the settings: what `assemble` compares
    /// to tell tiles of one render from tiles of another scene or option set. Absent in
    /// sidecars of strata before it was recorded (their scene files' checksums are
    /// compared instead).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub scene_hash: String,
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
/// (`--compact` and `--specialise` leave every pixel as it is; `--tolerance` acts through
/// `layers`.)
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

impl Settings {
    /// Each setting that differs from `other`'s, in words: "--bounces 2 against 8".
    pub fn differences(&self, other: &Settings) -> Vec<String> {
        let fields = |s: &Settings| {
            [
                ("--backend", s.backend.clone()),
                ("--algorithm", s.algorithm.clone()),
                ("--layout", s.layout.clone()),
                ("--pipeline", s.pipeline.clone()),
                ("--intersect", s.intersect.clone()),
                ("--precision", s.precision.clone()),
                ("--bounces", s.bounces.to_string()),
                ("--accumulate", s.accumulate.clone()),
                (
                    "layers traced (the bounce cut-off of --tolerance)",
                    s.layers.to_string(),
                ),
            ]
        };
        fields(self)
            .into_iter()
            .zip(fields(other))
            .filter(|(a, b)| a.1 != b.1)
            .map(|((name, this), (_, that))| format!("{name} {this} against {that}"))
            .collect()
    }
}

/// The identity of the image a tile is part of, "crc32:xxxxxxxx": CRC-32 of the scene as
/// loaded and resolved (defaults filled in, the frame's camera in place), in Rust's exact
/// `Debug` form, and of the settings that change its pixels. Formatting and comments of
/// the scene file do not enter it; every value of the scene does. A checksum against
/// mix-ups, not against forgery.
pub fn scene_hash(scene: &strata::scene::Scene, settings: &Settings) -> String {
    struct Feed(crc32fast::Hasher);
    impl std::fmt::Write for Feed {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    let mut feed = Feed(crc32fast::Hasher::new());
    std::fmt::write(&mut feed, format_args!("{scene:?}\n{settings:?}")).expect("a hash feed");
    format!("crc32:{:08x}", feed.0.finalize())
}

/// Where a tile's sidecar lives: the tile's file name with `.json` appended.
pub fn sidecar_path(tile: &Path) -> PathBuf {
    let mut s = tile.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

#[derive(clap::Args)]
pub struct AssembleArgs {
    /// The tiles (the .pfm files `strata render --tile` wrote; each with its .json sidecar).
    #[arg(required = true)]
    pub tiles: Vec<PathBuf>,
    /// The whole image: .png (8-bit), .pfm or .exr (float).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also write the unclamped linear image to this .pfm or .exr file.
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

/// How `record` (of the tile at `path`) differs from `first` (of the tile at
/// `first_path`) in what makes them tiles of one render, in words; None when they agree.
fn mismatch(path: &Path, record: &Sidecar, first_path: &Path, first: &Sidecar) -> Option<String> {
    let (this, that) = (path.display(), first_path.display());
    let frame =
        |frame: Option<u32>| frame.map_or("the scene's [camera]".into(), |k| format!("frame {k}"));
    let same_file =
        (record.scene_crc32, record.scene_bytes) == (first.scene_crc32, first.scene_bytes);
    let why = if record.frame != first.frame {
        format!(
            "is of {}, but {that} has {}",
            frame(record.frame),
            frame(first.frame)
        )
    } else if record.settings != first.settings {
        format!(
            "was rendered with other settings than {that}: {}",
            record.settings.differences(&first.settings).join(", ")
        )
    } else if record.strata_version != first.strata_version {
        let v = |s: &str| match s {
            "" => "a strata that did not record its version".to_string(),
            s => format!("strata {s}"),
        };
        format!(
            "was rendered by {}, but {that} by {}",
            v(&record.strata_version),
            v(&first.strata_version)
        )
    } else if record.scene_hash != first.scene_hash || (record.scene_hash.is_empty() && !same_file)
    {
        format!(
            "is of another scene than {that}: {} (scene hash {}, file crc32 {:08x}, {} bytes) \
             against {} (scene hash {}, file crc32 {:08x}, {} bytes)",
            record.scene,
            show_hash(&record.scene_hash),
            record.scene_crc32,
            record.scene_bytes,
            first.scene,
            show_hash(&first.scene_hash),
            first.scene_crc32,
            first.scene_bytes
        )
    } else if record.tiles != first.tiles {
        format!(
            "is one of {} tiles, but {that} of {}",
            record.tiles, first.tiles
        )
    } else if (record.width, record.height) != (first.width, first.height) {
        format!(
            "is of an image {}x{}, but {that} of {}x{}",
            record.width, record.height, first.width, first.height
        )
    } else {
        return None;
    };
    Some(format!("tile {this} {why}: not tiles of one render"))
}

fn show_hash(hash: &str) -> &str {
    if hash.is_empty() {
        "not recorded"
    } else {
        hash
    }
}

/// `strata assemble TILE... -o OUT`.
pub fn assemble(a: AssembleArgs) -> anyhow::Result<()> {
    let mut outputs = vec![(a.output.as_path(), None)];
    if let Some(pfm) = &a.float_out {
        super::check_float_out(pfm)?;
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
        match &first {
            Some((first_path, f)) => {
                if let Some(why) = mismatch(path, &record, first_path, f) {
                    bail!(why);
                }
            }
            None => first = Some((path.clone(), record.clone())),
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
        "{}: {}, {}x{} -> {written}",
        f.scene,
        super::plural(f.tiles as usize, "tile"),
        f.width,
        f.height
    );
    Ok(())
}
