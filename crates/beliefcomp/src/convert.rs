//! `beliefcomp convert`: between the `.pomdp` text format and saved models.

use std::path::{Path, PathBuf};

use pomdp_model::{format, saved};

/// Arguments of `beliefcomp convert`.
#[derive(clap::Args, Debug)]
pub struct ConvertArgs {
    /// The model to read: `.pomdp`, `.pomdp.gz` or a saved model (recognised by content).
    pub input: PathBuf,
    /// Where to write it. The extension picks the format: `.pomdp` (text),
    /// `.pomdp.gz` (gzip-compressed text) or `.bcpomdp` (saved model).
    pub output: PathBuf,
    /// Write the γ < 1 absorbing form with this discount: every reset goes
    /// to an added zero-reward state `episode-end` instead of b0 (for
    /// solvers that need γ < 1; see `pbvi::absorbing_form`).
    #[arg(long)]
    pub absorbing_discount: Option<f64>,
    /// Refuse an input whose model would need more than this many GiB
    /// (checked from its declared sizes before anything is allocated).
    #[arg(long, default_value_t = crate::memory::DEFAULT_MAX_MEMORY_GB)]
    pub max_memory_gb: f64,
}

/// The output formats, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Output {
    Text,
    Saved,
}

fn output_format(path: &Path) -> anyhow::Result<Output> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".pomdp") || name.ends_with(".pomdp.gz") {
        Ok(Output::Text)
    } else if name.ends_with(&format!(".{}", saved::EXTENSION)) {
        Ok(Output::Saved)
    } else {
        anyhow::bail!(
            "cannot tell the output format of {}: name it *.pomdp, *.pomdp.gz or *.{}",
            path.display(),
            saved::EXTENSION
        )
    }
}

/// Runs `beliefcomp convert`: reads and validates the input, then writes it
/// atomically in the format the output's extension names.
pub fn run(args: &ConvertArgs) -> anyhow::Result<()> {
    let output = output_format(&args.output)?;
    let limits = crate::memory::limits(args.max_memory_gb)?;
    let mut model = pomdp_model::load_with(&args.input, &limits)?;
    if let Some(discount) = args.absorbing_discount {
        model = pbvi::absorbing_form(&model, discount)?;
    }
    match output {
        Output::Text => format::write_pomdp_file(&model, &args.output)?,
        Output::Saved => saved::save(&model, &args.output)?,
    }
    println!(
        "wrote {} ({} states, {} actions, {} observations)",
        args.output.display(),
        model.n_states(),
        model.n_actions(),
        model.n_observations()
    );
    Ok(())
}
