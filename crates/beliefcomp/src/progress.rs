//! Progress bars with elapsed time and ETA for the long stages of `solve`
//! and `evaluate` (collection, building the belief MDP, evaluation), drawn on
//! stderr only when it is a terminal and `--quiet` is not given.

use std::io::IsTerminal;

use belief_filter::Controller;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand::RngCore;

/// Whether bars are drawn.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    shown: bool,
}

impl Progress {
    /// Bars on a terminal stderr unless `quiet`.
    pub fn new(quiet: bool) -> Self {
        Self {
            shown: !quiet && std::io::stderr().is_terminal(),
        }
    }

    /// A bar of `len` steps labelled `stage` (hidden when bars are off);
    /// it is cleared when dropped or finished.
    pub fn bar(self, stage: &str, len: usize) -> ProgressBar {
        if !self.shown {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "{prefix:>10} [{bar:30}] {pos}/{len} ({elapsed}, eta {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(stage.to_string());
        bar.enable_steady_tick(std::time::Duration::from_millis(250));
        bar
    }
}

/// A controller that advances `bar` by one when it is dropped: evaluation
/// makes one controller per trial and drops it when the trial ends.
pub struct TrialTicker<K> {
    inner: K,
    bar: ProgressBar,
}

impl<K> TrialTicker<K> {
    /// Wraps `inner`.
    pub fn new(inner: K, bar: &ProgressBar) -> Self {
        Self {
            inner,
            bar: bar.clone(),
        }
    }
}

impl<K> Drop for TrialTicker<K> {
    fn drop(&mut self) {
        self.bar.inc(1);
    }
}

impl<K: Controller<()>> Controller<()> for TrialTicker<K> {
    fn act(&mut self, visible: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        self.inner.act(visible, belief, rng)
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}
