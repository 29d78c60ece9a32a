//! Scenes with transparent spheres (docs/spec.md, "Transmission"): the layered backends
//! trace them as a tree (host/src/layered/tree.rs), with the split pipeline's stages and
//! the layer stack; Algorithm 2 follows one ray per pixel and cannot. Rather than render
//! a wrong image, every command refuses what would not render the tree (Algorithm 2, the
//! fused and mega pipelines, forward accumulation, work lists, the peers) and names what
//! works; `--pipeline auto` takes split for such a scene and says so.

use std::path::Path;

#[cfg(feature = "bench")]
use strata::bench::config::Algo;
use strata::scene::Scene;

use strata::backend::{Accumulate, Compact, Pipeline, PipelineChoice};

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
        Algorithm::Recursive | Algorithm::Layered => return Ok(()),
        Algorithm::Naive => {
            "Algorithm 2 follows one ray per pixel and has no tree of reflected and \
             transmitted rays"
        }
    };
    anyhow::bail!(
        "{}: {glass}: --algorithm {}: {why}; render it with --algorithm layered (the \
         default) or recursive",
        path.display(),
        name(algorithm)
    )
}

/// The pipeline a layered render of `scene` takes: `pipeline` as it is for an opaque
/// scene; for one with glass, split (said on stderr where auto chose it), and the fused
/// and mega pipelines, forward accumulation and `--compact on` refused, naming split.
pub fn launch(
    scene: &Scene,
    path: &Path,
    pipeline: PipelineChoice,
    accumulate: Accumulate,
    compact: Compact,
) -> anyhow::Result<PipelineChoice> {
    let Some(glass) = which(scene) else {
        return Ok(pipeline);
    };
    let refused = match (pipeline, accumulate, compact) {
        (PipelineChoice::Given(p @ (Pipeline::Fused | Pipeline::Mega)), _, _) => {
            format!("--pipeline {}", p.name())
        }
        (_, Accumulate::Forward, _) => "--accumulate forward".to_string(),
        (_, _, Compact::On) => "--compact on".to_string(),
        (PipelineChoice::Auto, ..) => {
            eprintln!("strata: --pipeline auto: split (a scene with glass traces its tree with split's stages)");
            return Ok(PipelineChoice::Given(Pipeline::Split));
        }
        _ => return Ok(pipeline),
    };
    anyhow::bail!(
        "{}: {glass}: {refused} does not trace the tree of reflected and transmitted rays; \
         the tree runs with --pipeline split (which auto takes), --accumulate stack and \
         --compact off (the defaults for such a scene)",
        path.display()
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
/// (`rows`: the selected ones): Algorithm 2 is refused, and so is a layered row that
/// would not trace the tree (fused, mega, forward, compacted); so are the peers
/// (`peers`), which are layered renderers like strata's chain.
#[cfg(feature = "bench")]
pub fn refuse_bench(
    scene: &Scene,
    path: &Path,
    rows: &[strata::bench::config::Config],
    peers: bool,
) -> anyhow::Result<()> {
    for row in rows {
        match row.algo {
            Algo::Naive => refuse(scene, path, Algorithm::Naive)?,
            Algo::Layered => {
                launch(
                    scene,
                    path,
                    PipelineChoice::Given(row.pipeline_kind()),
                    row.accumulate_kind(),
                    row.compact_kind(),
                )?;
            }
            _ => {}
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
