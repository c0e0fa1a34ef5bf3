//! Progress on stderr (indicatif; hidden when stderr is not a terminal or with `--quiet`) and
//! the Ctrl-C / SIGTERM protocol: the first signal finishes the current part and stops, the
//! second aborts the part in progress. Finished parts are kept either way. And the calling
//! thread's CPU clock, for the benchmark's accounting of where host time goes.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Once;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use crate::error::{Error, Result};

/// CPU time the calling thread has used (s); `None` where the platform has no thread clock.
pub(crate) fn thread_cpu_s() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
        // SAFETY: clock_gettime writes the timespec it is given and nothing else.
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
        Some(t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64)
    }
    #[cfg(not(unix))]
    None
}

static SIGNALS: AtomicU8 = AtomicU8::new(0);
static HANDLER: Once = Once::new();

/// Route Ctrl-C and SIGTERM to the stop protocol (idempotent).
pub(crate) fn install_signal_handler() {
    HANDLER.call_once(|| {
        let _ = ctrlc::set_handler(|| {
            let n = SIGNALS.fetch_add(1, Ordering::SeqCst) + 1;
            if n == 1 {
                eprintln!("\nridesweep: stopping after the current part (press Ctrl-C again to abort it)");
            }
        });
    });
}

/// True once a stop was requested: start no new part.
pub(crate) fn stop_requested() -> bool {
    SIGNALS.load(Ordering::SeqCst) >= 1
}

fn abort_requested() -> bool {
    SIGNALS.load(Ordering::SeqCst) >= 2
}

/// A progress bar over scenario-steps.
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    pub(crate) fn new(total_steps: u64, quiet: bool, message: &str) -> Self {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::hidden()
        } else {
            let bar = ProgressBar::new(total_steps);
            let style = ProgressStyle::with_template(
                "{msg} [{elapsed_precise}] [{wide_bar}] {percent:>3}% ({human_pos}/{human_len} steps, eta {eta})",
            )
            .expect("a valid template");
            bar.set_style(style);
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        };
        bar.set_message(message.to_string());
        Progress { bar }
    }

    /// A progress that shows nothing (library use and tests).
    pub fn hidden() -> Self {
        Progress { bar: ProgressBar::hidden() }
    }

    /// Count `steps` scenario-steps; fails when a second signal asked to abort.
    pub(crate) fn advance(&self, steps: u64) -> Result<()> {
        self.bar.inc(steps);
        if abort_requested() {
            return Err(Error::interrupted("interrupted: the part in progress was abandoned"));
        }
        Ok(())
    }

    pub(crate) fn set_message(&self, message: String) {
        self.bar.set_message(message);
    }

    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
