//! Ctrl-C, SIGTERM and SIGHUP (one handler for all three, installed once by `main`).
//!
//! - By default a signal stops the run at once, *cleanly*: [`crate::io::abandon_all`] waits for
//!   a commit that is renaming files (a few renames, so an output set is never half-replaced),
//!   removes every temporary file, lock file and directory this run created without committing,
//!   says what is on disk (nothing; or the directories holding a complete committed set — a
//!   signal landing just after a commit must not claim the outputs were removed), and the
//!   process exits with [`crate::EXIT_INTERRUPTED`].
//! - Inside a [`Graceful`] scope (the sweep's loop) the first signal only sets a flag that the
//!   loop polls ([`requested`]), so the run can keep what it finished; a second signal stops at
//!   once as above.
//!
//! The handler cannot tell the three signals apart, so all three give the same status.

use std::sync::atomic::{AtomicU32, Ordering};

static SIGNALS: AtomicU32 = AtomicU32::new(0);
static GRACEFUL_DEPTH: AtomicU32 = AtomicU32::new(0);

/// Installs the handler (SIGINT, SIGTERM, SIGHUP through ctrlc's `termination` feature). If it
/// cannot be installed the default actions stay (the process is killed; temporary files are
/// hidden `.name.tmp-PID-N` files then).
pub fn install() {
    if let Err(e) = ctrlc::set_handler(on_signal) {
        crate::console::eprint_line(&format!("warning: cannot handle Ctrl-C: {e}"));
    }
}

fn on_signal() {
    let n = SIGNALS.fetch_add(1, Ordering::SeqCst) + 1;
    if n == 1 && GRACEFUL_DEPTH.load(Ordering::SeqCst) > 0 {
        crate::console::eprint_line(
            "flexarm: stopping after the work in progress (interrupt again to stop at once)",
        );
        return;
    }
    // Held until the process is gone: nothing can stage or commit after the clean-up.
    let (_registry, abandoned) = crate::io::abandon_all();
    crate::console::eprint_line(&abandoned.message());
    std::process::exit(crate::EXIT_INTERRUPTED);
}

/// Whether a signal has arrived (only ever true inside a [`Graceful`] scope: elsewhere the
/// process is gone).
pub fn requested() -> bool {
    SIGNALS.load(Ordering::SeqCst) > 0
}

/// While alive, the first signal sets [`requested`] instead of stopping the process.
#[derive(Debug)]
pub struct Graceful(());

impl Graceful {
    /// Enters the scope.
    pub fn begin() -> Self {
        GRACEFUL_DEPTH.fetch_add(1, Ordering::SeqCst);
        Graceful(())
    }
}

impl Drop for Graceful {
    fn drop(&mut self) {
        GRACEFUL_DEPTH.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The run stopped because of a signal; the message says what it kept. `main` prints it and
/// exits with [`crate::EXIT_INTERRUPTED`].
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}
