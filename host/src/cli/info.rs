use std::path::PathBuf;

#[derive(clap::Args)]
pub struct InfoArgs {
    pub scene: PathBuf,
}

pub fn run(_a: InfoArgs) -> anyhow::Result<()> {
    anyhow::bail!("info: not written yet")
}
