//! `beliefcomp check`: parse and validate a model, then summarise it.

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::Context;
use pomdp_model::{Pomdp, saved};

/// Arguments of `beliefcomp check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// A `.pomdp` file, a gzip-compressed `.pomdp.gz` file or a saved model
    /// (recognised by content, whatever the extension).
    pub file: PathBuf,
    /// Print one JSON object instead of the text summary.
    #[arg(long)]
    pub json: bool,
    /// Refuse a file whose model would need more than this many GiB
    /// (checked from its declared sizes before anything is allocated).
    #[arg(long, default_value_t = crate::memory::DEFAULT_MAX_MEMORY_GB)]
    pub max_memory_gb: f64,
}

/// Runs `beliefcomp check`: exits with an error (file:line:column: message
/// for a malformed `.pomdp`) when the model does not parse or validate.
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    let limits = crate::memory::limits(args.max_memory_gb)?;
    let kind = input_kind(&args.file)?;
    let model = pomdp_model::load_with(&args.file, &limits)?;
    let summary = Summary::of(&model, kind);
    if args.json {
        println!("{}", summary.to_json(&args.file));
    } else {
        print!("{}", summary.to_text(&model, &args.file));
    }
    Ok(())
}

/// What kind of file a path holds, from its first bytes.
fn input_kind(path: &Path) -> anyhow::Result<&'static str> {
    let mut head = Vec::with_capacity(saved::MAGIC.len());
    std::fs::File::open(path)
        .and_then(|f| f.take(saved::MAGIC.len() as u64).read_to_end(&mut head))
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(if saved::is_saved_model(&head) {
        "saved model"
    } else if head.starts_with(&[0x1f, 0x8b]) {
        "gzip-compressed .pomdp"
    } else {
        ".pomdp"
    })
}

/// The numbers `check` reports.
struct Summary {
    kind: &'static str,
    states: usize,
    actions: usize,
    observations: usize,
    discount: f64,
    start_support: usize,
    transition_nonzeros: Vec<usize>,
    observation_nonzeros: Vec<usize>,
}

impl Summary {
    fn of(model: &Pomdp, kind: &'static str) -> Self {
        let na = model.n_actions();
        Self {
            kind,
            states: model.n_states(),
            actions: na,
            observations: model.n_observations(),
            discount: model.discount(),
            start_support: model.initial_belief().iter().filter(|&&p| p > 0.0).count(),
            transition_nonzeros: (0..na).map(|a| model.transition(a).nnz()).collect(),
            observation_nonzeros: (0..na).map(|a| model.observation(a).nnz()).collect(),
        }
    }

    fn to_json(&self, file: &Path) -> serde_json::Value {
        serde_json::json!({
            "file": file.display().to_string(),
            "format": self.kind,
            "states": self.states,
            "actions": self.actions,
            "observations": self.observations,
            "discount": self.discount,
            "start_support": self.start_support,
            "transition_nonzeros": self.transition_nonzeros,
            "observation_nonzeros": self.observation_nonzeros,
        })
    }

    fn to_text(&self, model: &Pomdp, file: &Path) -> String {
        let named = |names: Option<&[String]>| if names.is_some() { " (named)" } else { "" };
        let mut out = format!("{}: valid {}\n", file.display(), self.kind);
        out += &format!(
            "  states        {}{}\n",
            self.states,
            named(model.states().names())
        );
        out += &format!(
            "  actions       {}{}\n",
            self.actions,
            named(model.actions().names())
        );
        out += &format!(
            "  observations  {}{}\n",
            self.observations,
            named(model.observations().names())
        );
        out += &format!("  discount      {}\n", self.discount);
        out += &format!(
            "  start         support of {} of {} states\n",
            self.start_support, self.states
        );
        out += "  non-zeros per action (T, O):\n";
        let labels: Vec<String> = (0..self.actions)
            .map(|a| model.actions().describe(a))
            .collect();
        let width = labels.iter().map(String::len).max().unwrap_or(0);
        for (a, label) in labels.iter().enumerate() {
            out += &format!(
                "    {label:<width$}  {:>10}  {:>10}\n",
                self.transition_nonzeros[a], self.observation_nonzeros[a]
            );
        }
        out
    }
}
