//! Stopping a reader from outside: the service parses an upload under a cancel flag (set when
//! the request's time limit passes or the client goes away), and the readers' loops over
//! tokens and lines ask [`cancelled`] every few thousand steps. The flag belongs to the
//! thread running [`with_flag`], so readers keep their signatures and a reader called without
//! one (the CLI, tests, fuzzing) is never cancelled.

use std::cell::RefCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    static FLAG: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// How many tokens or lines a reader handles between two looks at the flag.
pub(crate) const EVERY: usize = 4096;

/// Runs `f` with `flag` as this thread's cancel flag (the previous one comes back after).
pub fn with_flag<T>(flag: Arc<AtomicBool>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Arc<AtomicBool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let prev = self.0.take();
            FLAG.with(|f| *f.borrow_mut() = prev);
        }
    }
    let _restore = Restore(FLAG.with(|f| f.borrow_mut().replace(flag)));
    f()
}

/// Whether this thread's cancel flag is set.
pub fn cancelled() -> bool {
    FLAG.with(|f| {
        f.borrow()
            .as_ref()
            .is_some_and(|a| a.load(Ordering::Relaxed))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flag_is_seen_inside_only_and_restored_after() {
        assert!(!cancelled());
        let flag = Arc::new(AtomicBool::new(false));
        with_flag(flag.clone(), || {
            assert!(!cancelled());
            flag.store(true, Ordering::Relaxed);
            assert!(cancelled());
            with_flag(Arc::new(AtomicBool::new(false)), || assert!(!cancelled()));
            assert!(cancelled());
        });
        assert!(!cancelled());
    }
}
