#[derive(clap::Args)]
pub struct DevicesArgs {}

pub fn run(_a: DevicesArgs) -> anyhow::Result<()> {
    anyhow::bail!("devices: not written yet")
}
