//! Progress on stderr for long commands: drawn only when stderr is a terminal (indicatif
//! draws nothing elsewhere), so logs and pipes get the result lines and nothing else.
//!
//! A render's bar counts the work its driver reports as done; until the first report it
//! is a spinner with the elapsed time, so the setup before the first tile (the scene's
//! upload, a hierarchy's build) never reads as a finished bar. `check` and `stress` show
//! an [`Activity`]: what runs now, how many steps are done, the time so far.

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

const TICK: Duration = Duration::from_millis(200);

fn spinner_style() -> ProgressStyle {
    ProgressStyle::with_template("{msg} {spinner} {elapsed}").expect("valid template")
}

fn bar_style() -> ProgressStyle {
    ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed} (eta {eta})")
        .expect("valid template")
        .progress_chars("=> ")
}

/// A spinner for `what`, None when stderr is not a terminal; work that reports `(done,
/// total)` through [`update`] turns it into a bar.
pub fn start(what: &str) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::no_length().with_style(spinner_style());
    bar.set_message(what.to_string());
    bar.enable_steady_tick(TICK);
    Some(bar)
}

/// `done` of `total` steps are finished: the first report turns the spinner into a bar
/// (its estimate starting then, not at the setup before it).
pub fn update(bar: &Option<ProgressBar>, done: u64, total: u64) {
    let Some(bar) = bar else { return };
    if total == 0 {
        return;
    }
    if bar.length() != Some(total) {
        bar.set_style(bar_style());
        bar.set_length(total);
        bar.reset_eta();
    }
    bar.set_position(done.min(total));
}

/// The activity shown while `check` or `stress` runs (one at a time in a process, so
/// that [`say`] can move it out of the way of the lines printed under it).
static ACTIVE: Mutex<Option<ProgressBar>> = Mutex::new(None);

/// What a long command is doing, shown until dropped: with `total` a bar of steps, else
/// a spinner with the steps done.
pub struct Activity;

impl Activity {
    pub fn start(what: &str, total: Option<u64>) -> Activity {
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let template = match total {
            Some(_) => "{prefix} [{bar:30}] {pos}/{len} {elapsed}: {msg}",
            None => "{prefix} {spinner} {pos} done, {elapsed}: {msg}",
        };
        let bar = ProgressBar::with_draw_target(total, target).with_style(
            ProgressStyle::with_template(template)
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_prefix(what.to_string());
        bar.enable_steady_tick(TICK);
        *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar);
        Activity
    }
}

impl Drop for Activity {
    fn drop(&mut self) {
        if let Some(bar) = ACTIVE.lock().unwrap_or_else(|e| e.into_inner()).take() {
            bar.finish_and_clear();
        }
    }
}

fn with_active(f: impl FnOnce(&ProgressBar)) {
    if let Some(bar) = ACTIVE.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
        f(bar);
    }
}

/// The step now running.
pub fn doing(what: &str) {
    with_active(|bar| bar.set_message(what.to_string()));
}

/// One step finished.
pub fn step() {
    with_active(|bar| bar.inc(1));
}

/// Runs `print` (a line to stdout) with the activity's line cleared, then redraws it.
pub fn say(print: impl FnOnce()) {
    let bar = ACTIVE.lock().unwrap_or_else(|e| e.into_inner()).clone();
    match bar {
        Some(bar) => bar.suspend(print),
        None => print(),
    }
}
