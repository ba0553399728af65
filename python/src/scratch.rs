//! Reusable scratch behind a mutex: taken without waiting when free, otherwise a fresh one is
//! built for the call, so a Python thread never blocks on another's batch.

use std::sync::{Mutex, TryLockError};

/// A cached value of `T` (chain data, a solver) that calls borrow mutably.
#[derive(Debug)]
pub(crate) struct Scratch<T> {
    cell: Mutex<T>,
}

impl<T> Scratch<T> {
    /// Wraps `value`.
    pub(crate) fn new(value: T) -> Self {
        Scratch {
            cell: Mutex::new(value),
        }
    }

    /// Runs `f` on the cached value, or on `fresh()` when it is in use (or poisoned).
    pub(crate) fn with<R>(&self, fresh: impl FnOnce() -> T, f: impl FnOnce(&mut T) -> R) -> R {
        match self.cell.try_lock() {
            Ok(mut guard) => f(&mut guard),
            Err(TryLockError::Poisoned(poisoned)) => f(&mut poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => f(&mut fresh()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Scratch;

    #[test]
    fn a_busy_cell_gives_a_fresh_value() {
        let s = Scratch::new(vec![1.0]);
        let inner = s.with(Vec::new, |outer| {
            outer.push(2.0);
            s.with(|| vec![9.0], |inner| inner.clone())
        });
        assert_eq!(inner, vec![9.0]);
        assert_eq!(s.with(Vec::new, |v| v.clone()), vec![1.0, 2.0]);
    }
}
