//! `beliefcomp convert` (being written).

/// Arguments of `beliefcomp convert`.
#[derive(clap::Args, Debug)]
pub struct ConvertArgs {}

/// Runs `beliefcomp convert`.
pub fn run(_args: &ConvertArgs) -> anyhow::Result<()> {
    anyhow::bail!("beliefcomp convert is not available yet")
}
