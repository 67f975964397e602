//! `beliefcomp check` (being written).

/// Arguments of `beliefcomp check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {}

/// Runs `beliefcomp check`.
pub fn run(_args: &CheckArgs) -> anyhow::Result<()> {
    anyhow::bail!("beliefcomp check is not available yet")
}
