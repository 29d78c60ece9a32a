use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CheckArgs {
    pub scene: PathBuf,
}

pub fn run(_a: CheckArgs) -> anyhow::Result<()> {
    anyhow::bail!("check: not written yet")
}
