//! The rows `strata bench --json` writes and `strata report` reads: one JSON object per
//! configuration (and per point of a sweep), the file a JSON array of them.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::{Config, ErrorStats, Summary};

/// The machine a row was measured on.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Machine {
    /// The GPU (or wgpu adapter) of the row's backend, as it describes itself; None for
    /// CPU rows.
    pub card: Option<String>,
    /// The GPU driver, where the backend reports one.
    pub driver: Option<String>,
    /// Logical CPU cores strata may use.
    pub cores: usize,
    /// The CPU model (Linux: /proc/cpuinfo).
    pub cpu: Option<String>,
    /// The GPU's FP32 rate (GFLOP/s, an FMA counted as 2) and memory bandwidth (GB/s),
    /// measured in the same run (bench/peers/cuda/floor.cu, `strata bench --floor`).
    #[serde(default)]
    pub fp32_gflops: Option<f64>,
    #[serde(default)]
    pub bandwidth_gbs: Option<f64>,
}

impl Machine {
    /// The host's CPU, without a card.
    pub fn host() -> Machine {
        let cpu = std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        });
        Machine {
            card: None,
            driver: None,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cpu,
            fp32_gflops: None,
            bandwidth_gbs: None,
        }
    }
}

/// Which sweep a row belongs to, and its point on it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// "bounces", "resolution" (value: the width) or "spheres".
    pub kind: String,
    pub value: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneInfo {
    pub width: u32,
    pub height: u32,
    pub spheres: usize,
    pub lights: usize,
}

/// Speedup over the sequential reference of the same run: its median wall time over this
/// row's median wall (or device) time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Speedup {
    pub wall: Option<f64>,
    pub device: Option<f64>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The scene's name (its file stem, or the sweep's generated scene).
    pub scene: String,
    pub scene_info: SceneInfo,
    /// [`Config::name`] (a peer: its own name).
    pub config: String,
    /// The configuration's parts; None for a peer.
    pub config_detail: Option<Config>,
    /// A program other than strata (bench/peers/).
    pub peer: bool,
    /// Timed renders, after `warmup` untimed ones.
    pub renders: usize,
    pub warmup: usize,
    pub device_ms: Option<Summary>,
    pub wall_ms: Option<Summary>,
    /// Device time per stage, where the backend measures it.
    #[serde(default)]
    pub stages_ms: BTreeMap<String, Summary>,
    pub speedup: Speedup,
    /// None where there was no reference to compare with (see `note`).
    pub error: Option<ErrorStats>,
    /// What `error` is measured against.
    pub error_against: Option<String>,
    pub machine: Machine,
    pub sweep: Option<Sweep>,
    /// Sphere tests and shadow tests of one frame (the floor), where counted.
    #[serde(default)]
    pub counts: Option<super::run::Counts>,
    /// A scene with glass: the rays of the last render at each depth of its tree.
    #[serde(default)]
    pub tree_rays: Option<Vec<u64>>,
    /// Anything the figures need to be read with (a skipped reference, fewer renders).
    pub note: Option<String>,
}

/// `rows` with each configuration of a scene (and sweep point) once: where several bench
/// steps measured the same one (paper51's table and its savings steps, say), the row of
/// the most renders stays, in the place of the first. Returns the rows and how many were
/// left out.
pub fn merge_repeats(rows: Vec<Row>) -> (Vec<Row>, usize) {
    let key = |r: &Row| {
        (
            r.scene.clone(),
            r.config.clone(),
            r.sweep.as_ref().map(|s| (s.kind.clone(), s.value)),
            (
                r.scene_info.width,
                r.scene_info.height,
                r.scene_info.spheres,
            ),
        )
    };
    let mut kept: Vec<Row> = Vec::with_capacity(rows.len());
    let mut at = std::collections::HashMap::new();
    let mut left_out = 0;
    for r in rows {
        match at.entry(key(&r)) {
            std::collections::hash_map::Entry::Occupied(e) => {
                left_out += 1;
                let k: &mut Row = &mut kept[*e.get()];
                if r.renders > k.renders {
                    *k = r;
                }
            }
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(kept.len());
                kept.push(r);
            }
        }
    }
    (kept, left_out)
}

/// Writes `rows` to `path` as a JSON array, atomically (temp file + rename), through the
/// output guard: `path` is none of `inputs`.
pub fn write(path: &Path, rows: &[Row], inputs: &[&Path]) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(rows)?;
    crate::outputs::write_file(path, inputs, |w| {
        w.write_all(text.as_bytes())?;
        w.write_all(b"\n")
    })
    .with_context(|| format!("writing {}", path.display()))
}

/// The rows of one file written by [`write`].
pub fn read(path: &Path) -> anyhow::Result<Vec<Row>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{}: not a strata bench JSON file", path.display()))
}

/// The distinct machines of `rows` as markdown list items: one per host (its CPU), with
/// the GPU its rows ran on as each backend and peer describes it, so a host whose rows
/// name its card in several ways is still listed once.
pub fn machines(rows: &[Row]) -> Vec<String> {
    let mut hosts: BTreeMap<(String, usize), BTreeSet<String>> = BTreeMap::new();
    for r in rows {
        let m = &r.machine;
        let cards = hosts
            .entry((m.cpu.clone().unwrap_or_else(|| "unknown".into()), m.cores))
            .or_default();
        if let Some(card) = &m.card {
            let driver = m
                .driver
                .as_deref()
                .map(|d| format!(", driver {d}"))
                .unwrap_or_default();
            cards.insert(format!("{card}{driver}"));
        }
    }
    hosts
        .into_iter()
        .map(|((cpu, cores), cards)| {
            let mut item = format!("- CPU: {cpu} ({cores} cores)");
            if cards.is_empty() {
                item.push_str(", no GPU");
            } else {
                item.push_str(", with the GPU as each backend and peer names it:");
                for card in cards {
                    item.push_str(&format!("\n  - {card}"));
                }
            }
            item
        })
        .collect()
}
