//! Cooperative cancellation: a deadline (and a flag) that the long loops of the library check
//! between steps, so that a caller who gave up on a computation (the server's 503 past its
//! timeout) gets its thread back within milliseconds instead of when the work is done.
//!
//! A [`Cancel`] is installed for the current thread by [`within`]; the loops (the engine's step
//! loop, the sampled-data tick loop, the root locus, the adaptive frequency grid, the sweeps'
//! combinations) ask [`requested`] every [`CHECK_EVERY`] steps and stop early when it says
//! so. What a stopped computation returns is meaningless, so it never escapes: [`within`]
//! answers `Err(Cancelled)` whenever the token was cancelled by the time the work returned,
//! whatever the work returned. Outside [`within`] nothing is ever cancelled, and a check costs
//! one thread-local read (no allocation, no lock, no system call unless a deadline is set).
//!
//! Threads a computation starts do not inherit the token by themselves: pass
//! [`current`] to them and call [`within`] there (`Sweep::run` does so for its rayon tasks).
//!
//! ```
//! use flexarm::cancel::{self, Cancel};
//! let token = Cancel::new();
//! // Not cancelled: the work's own answer.
//! assert_eq!(cancel::within(&token, || 42), Ok(42));
//! // Cancelled while it ran: refused, whatever it returned.
//! let r = cancel::within(&token, || {
//!     token.cancel();
//!     assert!(cancel::requested()); // what the loops check
//!     42
//! });
//! assert!(r.is_err());
//! assert!(!cancel::requested()); // outside `within`, never
//! ```

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How many steps (engine intervals, controller ticks) a loop takes between two checks of
/// [`requested`]: about 0.1–1 ms of work in a release build, so a cancelled run stops well
/// within 100 ms, and the check's cost is lost in the steps'.
pub const CHECK_EVERY: usize = 1024;

/// A cancellation token: cancelled when [`Cancel::cancel`] is called on any of its clones, or
/// when its deadline (if it has one) has passed.
#[derive(Clone, Debug, Default)]
pub struct Cancel {
    flag: Arc<AtomicBool>,
    deadline: Option<Instant>,
}

impl Cancel {
    /// A token that is cancelled only by [`Cancel::cancel`].
    pub fn new() -> Self {
        Self::default()
    }

    /// A token that is also cancelled once `deadline` has passed.
    pub fn with_deadline(deadline: Instant) -> Self {
        Self {
            flag: Arc::default(),
            deadline: Some(deadline),
        }
    }

    /// Cancels the token (and every clone of it).
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Whether the token was cancelled or its deadline has passed.
    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed) || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// The answer of [`within`] for work whose token was cancelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the computation was cancelled (its caller gave up or its deadline passed)")]
pub struct Cancelled;

thread_local! {
    static CURRENT: RefCell<Option<Cancel>> = const { RefCell::new(None) };
}

/// Puts the previous token back when [`within`] ends, also by unwinding.
struct Restore(Option<Cancel>);

impl Drop for Restore {
    fn drop(&mut self) {
        let prev = self.0.take();
        CURRENT.with(|c| *c.borrow_mut() = prev);
    }
}

/// Runs `f` with `token` as this thread's token (nested calls restore the outer one).
///
/// # Errors
/// [`Cancelled`] if `token` was cancelled by the time `f` returned: its result, possibly cut
/// short, is dropped.
pub fn within<R>(token: &Cancel, f: impl FnOnce() -> R) -> Result<R, Cancelled> {
    let prev = CURRENT.with(|c| c.replace(Some(token.clone())));
    let _restore = Restore(prev);
    let r = f();
    if token.is_cancelled() {
        Err(Cancelled)
    } else {
        Ok(r)
    }
}

/// Runs `f` under `token` when there is one ([`within`]), else as it is.
///
/// # Errors
/// As [`within`].
pub fn within_opt<R>(token: Option<&Cancel>, f: impl FnOnce() -> R) -> Result<R, Cancelled> {
    match token {
        Some(t) => within(t, f),
        None => Ok(f()),
    }
}

/// This thread's token, if [`within`] installed one: for the threads a computation starts.
pub fn current() -> Option<Cancel> {
    CURRENT.with(|c| c.borrow().clone())
}

/// Whether this thread's computation should stop: its token is cancelled. Always `false`
/// outside [`within`].
#[inline]
pub fn requested() -> bool {
    CURRENT.with(|c| c.borrow().as_ref().is_some_and(Cancel::is_cancelled))
}

/// [`requested`] as an error, for the end of a computation whose loops may have stopped early.
///
/// # Errors
/// [`Cancelled`] when this thread's token is cancelled.
pub fn check() -> Result<(), Cancelled> {
    if requested() {
        Err(Cancelled)
    } else {
        Ok(())
    }
}

/// [`requested`], asked only at every [`CHECK_EVERY`]-th step `k` (the loops' form): in the
/// step loop only a mask and a compare; the check itself is out of line and marked cold, so
/// the loop's registers and bounds checks stay as they were.
#[inline(always)]
pub fn requested_at(k: usize) -> bool {
    k % CHECK_EVERY == CHECK_EVERY - 1 && requested_cold()
}

#[cold]
#[inline(never)]
fn requested_cold() -> bool {
    requested()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_deadline_cancels_and_nesting_restores() {
        let outer = Cancel::new();
        let past = Cancel::with_deadline(Instant::now() - Duration::from_millis(1));
        let r = within(&outer, || {
            let inner = within(&past, requested);
            assert_eq!(inner, Err(Cancelled));
            requested()
        });
        assert_eq!(r, Ok(false));
        assert!(current().is_none());
        assert!(!requested_at(CHECK_EVERY - 1));
    }

    /// The run layer refuses a cancelled run itself rather than return what its loop
    /// computed before it stopped, and [`within`] refuses it again.
    #[test]
    fn a_cancelled_run_is_refused() {
        let text = "[simulation]\nduration_s = 1000.0\n"; // 10⁶ steps
        let s = crate::scenario::Scenario::from_toml_str(text, "long.toml").unwrap();
        let t = Cancel::new();
        t.cancel();
        let mut inner = None;
        let r = within(&t, || inner = crate::run::simulate(&s).err());
        assert_eq!(r, Err(Cancelled));
        assert!(
            matches!(inner, Some(crate::Error::Cancelled(Cancelled))),
            "{inner:?}"
        );
        // Without a token the same run is simulated.
        assert!(crate::run::simulate(&s).is_ok());
    }

    /// `Sweep::run` carries the token into its rayon tasks: a cancelled sweep is refused.
    #[test]
    fn a_cancelled_sweep_is_refused() {
        use crate::sweep::{Shard, Sweep, SweepSpec};
        let text = "base = \"b.toml\"\n[vary]\n\"arm.mass_kg\" = [0.3, 0.6, 0.9, 1.2]\n";
        let spec = SweepSpec::from_toml_str(text, "sweep.toml").unwrap();
        let sweep = Sweep::new(spec, "", "b.toml").unwrap();
        assert_eq!(sweep.run(Shard::WHOLE).unwrap().len(), 4);
        let t = Cancel::new();
        t.cancel();
        let mut inner = None;
        let r = within(&t, || {
            inner = Some(sweep.run(Shard::WHOLE).map(|rows| rows.len()))
        });
        assert_eq!(r, Err(Cancelled));
        assert!(
            matches!(inner, Some(Err(crate::Error::Cancelled(Cancelled)))),
            "{inner:?}"
        );
    }

    #[test]
    fn the_token_is_restored_after_a_panic() {
        let t = Cancel::new();
        t.cancel();
        let caught = std::panic::catch_unwind(|| within(&t, || panic!("boom")));
        assert!(caught.is_err());
        assert!(!requested());
    }
}
