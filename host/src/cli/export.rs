//! `strata export SCENE -o scene.txt`: the scene as the peers (bench/peers/) read it.

use std::path::PathBuf;

use anyhow::Context;
use strata::bench::peer_scene;
use strata::scene::gpu::GpuScene;

#[derive(clap::Args)]
pub struct ExportArgs {
    /// Scene file (TOML, docs/spec.md).
    pub scene: PathBuf,
    /// The plain-text scene to write (format: host/src/bench/peer_scene.rs).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Reflections after the primary hit, instead of the scene's max_bounces.
    #[arg(long, allow_negative_numbers = true, value_parser = super::render::bounces_parser())]
    pub bounces: Option<u32>,
}

pub fn run(a: ExportArgs) -> anyhow::Result<()> {
    let inputs = [a.scene.as_path()];
    strata::outputs::check(&[&a.output], &inputs)?;
    let (scene, bounces) = super::render::load_scene(&a.scene, a.bounces)?;
    super::glass::refuse_command(
        &scene,
        &a.scene,
        "strata export",
        "writes the scene for the peers, which are layered renderers like strata's",
        "nothing but strata render --algorithm recursive renders it",
    )?;
    let text = peer_scene::text(&GpuScene::new(&scene, bounces));
    strata::outputs::write_file(&a.output, &inputs, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", a.output.display()))?;
    Ok(())
}
