use std::path::PathBuf;

#[derive(clap::Args)]
pub struct CompareArgs {
    pub a: PathBuf,
    pub b: PathBuf,
}

pub fn run(_a: CompareArgs) -> anyhow::Result<()> {
    anyhow::bail!("compare: not written yet")
}
