//! Scenes with transparent spheres (docs/spec.md, "Transmission") are rendered by the
//! f64 recursive reference only: the layered backends (cpu, cuda, wgpu) trace one ray
//! per pixel and bounce, a chain, and Algorithm 2 likewise, so neither can hold the tree
//! of a transparent hit. Rather than render a wrong image, every command that would
//! run them on such a scene refuses it and names what works.

use std::path::Path;

use strata::scene::Scene;

use super::options::name;
use super::render::Algorithm;

/// "sphere[3] has transmission 0.9 (2 spheres transmit)", or None for an opaque scene.
fn which(scene: &Scene) -> Option<String> {
    let (count, first) = scene.glass()?;
    let others = match count {
        1 => String::new(),
        n => format!(" ({n} spheres transmit)"),
    };
    Some(format!(
        "sphere[{first}] has transmission {}{others}",
        scene.spheres[first].transmission
    ))
}

/// Refuses `algorithm` on a scene with glass unless it is the recursive reference.
pub fn refuse(scene: &Scene, path: &Path, algorithm: Algorithm) -> anyhow::Result<()> {
    let Some(glass) = which(scene) else {
        return Ok(());
    };
    let why = match algorithm {
        Algorithm::Recursive => return Ok(()),
        Algorithm::Layered => {
            "the layered backends (cpu, cuda, wgpu) do not render transmission yet and \
             would give a wrong image"
        }
        Algorithm::Naive => {
            "Algorithm 2 follows one ray per pixel and has no tree of reflected and \
             transmitted rays"
        }
    };
    anyhow::bail!(
        "{}: {glass}: --algorithm {}: {why}; render it with --algorithm recursive",
        path.display(),
        name(algorithm)
    )
}

/// Refuses a scene with glass for `command`, which needs the layered backends (`why`:
/// what it would do with them); `instead` names what works.
pub fn refuse_command(
    scene: &Scene,
    path: &Path,
    command: &str,
    why: &str,
    instead: &str,
) -> anyhow::Result<()> {
    match which(scene) {
        None => Ok(()),
        Some(glass) => anyhow::bail!(
            "{}: {glass}: {command} {why}, and they do not render transmission yet; {instead}",
            path.display()
        ),
    }
}
