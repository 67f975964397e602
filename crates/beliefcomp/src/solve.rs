//! `beliefcomp solve` (being written).

/// Arguments of `beliefcomp solve`.
#[derive(clap::Args, Debug)]
pub struct SolveArgs {}

/// Runs `beliefcomp solve`.
pub fn run(_args: &SolveArgs) -> anyhow::Result<()> {
    anyhow::bail!("beliefcomp solve is not available yet")
}
