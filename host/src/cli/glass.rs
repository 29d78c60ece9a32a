//! Scenes with transparent spheres (docs/spec.md, "Transmission") are rendered by the
//! f64 recursive reference only: the layered backends (cpu, cuda, wgpu) trace one ray
//! per pixel and bounce, a chain, and Algorithm 2 likewise, so neither can hold the tree
//! of a transparent hit. Rather than render a wrong image, every command that would
//! run them on such a scene refuses it and names what works.

use std::path::Path;

#[cfg(feature = "bench")]
use strata::bench::config::Algo;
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

/// `strata bench`: a scene with glass is benched only by the rows that render it right
/// (`algos`: the selected rows'; the layered ones named first, as what a bench is for),
/// and not by the peers (`peers`), layered renderers too.
#[cfg(feature = "bench")]
pub fn refuse_bench(scene: &Scene, path: &Path, algos: &[Algo], peers: bool) -> anyhow::Result<()> {
    for (algo, algorithm) in [
        (Algo::Layered, Algorithm::Layered),
        (Algo::Naive, Algorithm::Naive),
    ] {
        if algos.contains(&algo) {
            refuse(scene, path, algorithm)?;
        }
    }
    if peers {
        refuse_command(
            scene,
            path,
            "strata bench --peer",
            "times the peers, layered renderers like strata's",
            "bench it with --algorithm recursive and no --peer",
        )?;
    }
    Ok(())
}
