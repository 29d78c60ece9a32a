use std::path::PathBuf;

#[derive(clap::Args)]
pub struct BenchArgs {
    pub scene: PathBuf,
}

pub fn run(_a: BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("bench: not written yet")
}
