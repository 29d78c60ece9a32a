//! Peers: programs other than strata (bench/peers/) rendering the same scene, timed by
//! themselves and checked by strata. `--peer NAME=CMD` runs
//!
//! ```text
//! sh -c 'CMD "$@"' peer SCENE.txt OUT.pfm OUT.json RENDERS WARMUP
//! ```
//!
//! where SCENE.txt is [`super::peer_scene`]'s text; the peer writes its image of the
//! scene as PFM and `{"device": "...", "device_ms": [..], "wall_ms": [..]}` (one time per
//! timed render; either list may be empty) as JSON. Before it is timed, each peer renders
//! once (RENDERS 1, WARMUP 0) and its image must match the f64 reference.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::Context;
use serde::Deserialize;

use crate::image_io::{self, Image};

#[derive(Clone, Debug, PartialEq)]
pub struct PeerSpec {
    pub name: String,
    pub cmd: String,
}

impl std::str::FromStr for PeerSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.split_once('=') {
            Some((name, cmd)) if !name.is_empty() && !cmd.trim().is_empty() => Ok(PeerSpec {
                name: name.to_string(),
                cmd: cmd.to_string(),
            }),
            _ => Err(format!("{s:?}: expected NAME=COMMAND")),
        }
    }
}

#[derive(Debug, Deserialize)]
pub struct PeerTimes {
    /// The device the peer ran on, as it names it.
    #[serde(default)]
    pub device: Option<String>,
    #[serde(default)]
    pub device_ms: Vec<f64>,
    #[serde(default)]
    pub wall_ms: Vec<f64>,
}

pub struct PeerOutput {
    pub image: Image,
    pub times: PeerTimes,
}

/// Runs `peer` on `scene_txt`, its files in `dir`.
pub fn run(
    peer: &PeerSpec,
    scene_txt: &Path,
    dir: &Path,
    renders: usize,
    warmup: usize,
) -> anyhow::Result<PeerOutput> {
    let pfm: PathBuf = dir.join(format!("{}.pfm", peer.name));
    let json: PathBuf = dir.join(format!("{}.json", peer.name));
    let _ = std::fs::remove_file(&pfm);
    let _ = std::fs::remove_file(&json);
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("{} \"$@\"", peer.cmd))
        .arg("peer")
        .arg(scene_txt)
        .arg(&pfm)
        .arg(&json)
        .arg(renders.to_string())
        .arg(warmup.to_string())
        .output()
        .with_context(|| format!("peer {}: starting sh", peer.name))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let tail: String = err
            .lines()
            .rev()
            .take(8)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("\n");
        anyhow::bail!("peer {} failed ({}): {tail}", peer.name, out.status);
    }
    let image = image_io::read(&pfm).with_context(|| format!("peer {}: its image", peer.name))?;
    let text = std::fs::read_to_string(&json)
        .with_context(|| format!("peer {}: reading {}", peer.name, json.display()))?;
    let times: PeerTimes = serde_json::from_str(&text).with_context(|| {
        format!(
            "peer {}: {} is not the times JSON",
            peer.name,
            json.display()
        )
    })?;
    Ok(PeerOutput { image, times })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_need_a_name_and_a_command() {
        let p: PeerSpec = "cuda-mk=./megakernel --fast".parse().unwrap();
        assert_eq!(
            (p.name.as_str(), p.cmd.as_str()),
            ("cuda-mk", "./megakernel --fast")
        );
        assert!("nocommand".parse::<PeerSpec>().is_err());
        assert!("=cmd".parse::<PeerSpec>().is_err());
        assert!("x= ".parse::<PeerSpec>().is_err());
    }
}
