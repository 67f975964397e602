//! Progress bars for the long stages (drawn only on a terminal).

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps labelled `stage`, with elapsed time and ETA.
pub fn bar(stage: &str, len: u64) -> ProgressBar {
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix:>14} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(stage.to_string());
    // One policy evaluation can take minutes: keep the clock moving.
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    bar
}
