//! `classifier file` (stub: filled in by its issue).

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`classifier file` is not implemented yet")
}
