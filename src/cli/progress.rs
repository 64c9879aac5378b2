//! A progress display on stderr (indicatif) for proofs that take longer than a second; only
//! when stderr is a terminal and `-q` is not given.

use clfcert::bnb::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub struct Bar {
    bar: Option<ProgressBar>,
    start: Instant,
    shown: Mutex<bool>,
    done: Arc<AtomicBool>,
}

impl Bar {
    pub fn new(quiet: bool) -> Bar {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
            b.set_style(
                ProgressStyle::with_template("{spinner} {elapsed} {msg}").expect("template"),
            );
            b
        });
        let done = Arc::new(AtomicBool::new(false));
        // Shown after a second even when no phase or level reports in between.
        if let Some(b) = bar.clone() {
            let done = done.clone();
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_secs(1));
                if !done.load(Ordering::SeqCst) {
                    b.set_draw_target(ProgressDrawTarget::stderr());
                    b.enable_steady_tick(Duration::from_millis(120));
                }
            });
        }
        Bar {
            bar,
            start: Instant::now(),
            shown: Mutex::new(false),
            done,
        }
    }

    /// Shows a message once the run has taken more than a second.
    fn say(&self, msg: impl FnOnce() -> String) {
        let Some(b) = &self.bar else { return };
        let mut shown = self.shown.lock().expect("lock");
        if !*shown && self.start.elapsed() > Duration::from_secs(1) {
            b.set_draw_target(ProgressDrawTarget::stderr());
            b.enable_steady_tick(Duration::from_millis(120));
            *shown = true;
        }
        b.set_message(msg());
    }

    /// Names the phase of a run (shown with a spinner once the run passes a second).
    pub fn phase(&self, msg: &str) {
        self.say(|| msg.to_string());
    }

    pub fn finish(&self) {
        self.done.store(true, Ordering::SeqCst);
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// The latest report of any search, under its name (searches run at once take turns).
impl Progress for Bar {
    fn level(&self, judged: usize, frontier: usize) {
        self.level_of("search", judged, frontier)
    }

    fn smt(&self, done: usize, total: usize) {
        self.smt_of("search", done, total)
    }

    fn level_of(&self, what: &str, judged: usize, frontier: usize) {
        self.say(|| format!("{what}: {judged} boxes judged, {frontier} in the next level"));
    }

    fn smt_of(&self, what: &str, done: usize, total: usize) {
        self.say(|| format!("{what}: z3 on the boxes left open, {done} of {total} done"));
    }
}
