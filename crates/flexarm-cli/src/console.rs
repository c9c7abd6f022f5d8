//! The console: everything a subcommand prints goes through [`print`] (or the `outln!`/`out!`
//! macros), and every message for the user on stderr through [`eprint_line`].
//!
//! The contract (docs/reliability.md):
//! - a closed pipe on stdout (`flexarm params | head -c1`) is the reader's choice to stop: the
//!   rest of the report is dropped quietly and the run ends as if it had been printed (status 0
//!   unless something else failed);
//! - any other write error on stdout (`> /dev/full`) is a [`ConsoleError`], returned, so that
//!   `main` prints one message and exits non-zero — never a panic as `println!` would;
//! - stderr is best effort: a message that cannot be written is dropped.

use std::fmt;
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once stdout's reader has gone away; everything printed afterwards is dropped.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writing the report to standard output failed (other than by a closed pipe).
#[derive(Debug)]
pub struct ConsoleError(std::io::Error);

impl fmt::Display for ConsoleError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot write to standard output: {}", self.0)
    }
}

// No `source`: the message already carries the I/O error, and `{:#}` would repeat it.
impl std::error::Error for ConsoleError {}

/// Writes `text` to stdout as it is (no newline added) and flushes it.
///
/// # Errors
/// A write error other than a broken pipe; after a broken pipe, nothing more is written and
/// every call succeeds.
pub fn print(text: &str) -> Result<(), ConsoleError> {
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(ConsoleError(e)),
    }
}

/// Writes one line to stderr, best effort (`eprintln!` would panic if stderr is closed or full).
pub fn eprint_line(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// `println!` through [`print`], for functions returning `anyhow::Result`.
#[macro_export]
macro_rules! outln {
    () => {
        $crate::console::print("\n")?
    };
    ($($t:tt)*) => {
        $crate::console::print(&format!("{}\n", format_args!($($t)*)))?
    };
}

/// `print!` through [`print`], for functions returning `anyhow::Result`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::console::print(&format!($($t)*))?
    };
}
