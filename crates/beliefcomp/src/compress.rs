//! `beliefcomp compress` (being written).

/// Arguments of `beliefcomp compress`.
#[derive(clap::Args, Debug)]
pub struct CompressArgs {}

/// Runs `beliefcomp compress`.
pub fn run(_args: &CompressArgs) -> anyhow::Result<()> {
    anyhow::bail!("beliefcomp compress is not available yet")
}
