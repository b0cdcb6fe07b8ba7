//! The progress bar of long commands (`robodyn generate`): drawn on standard error when it is a
//! terminal, absent when standard error is redirected or with `--quiet`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use robodyn_codegen::progress::Stage;
use std::io::IsTerminal;

/// True when a bar should be drawn: not `quiet` and standard error is a terminal.
pub fn visible(quiet: bool, stderr_is_terminal: bool) -> bool {
    !quiet && stderr_is_terminal
}

/// A bar over the stages of generating `model`, or `None` when it would not be visible.
pub fn generation_bar(model: &str, quiet: bool) -> Option<ProgressBar> {
    if !visible(quiet, std::io::stderr().is_terminal()) {
        return None;
    }
    let bar =
        ProgressBar::with_draw_target(Some(Stage::ALL.len() as u64), ProgressDrawTarget::stderr());
    // the template is a constant: it parses, else the bar falls back to indicatif's default
    if let Ok(style) =
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(format!("generating {model}"));
    Some(bar)
}

/// Moves `bar` to the start of `stage`.
pub fn enter(bar: &ProgressBar, stage: Stage) {
    bar.set_position(stage.position() as u64);
    bar.set_message(stage.label());
}

#[cfg(test)]
mod tests {
    use super::visible;

    #[test]
    fn drawn_only_on_a_terminal_without_quiet() {
        assert!(visible(false, true));
        assert!(!visible(true, true));
        assert!(!visible(false, false));
        assert!(!visible(true, false));
    }
}
