//! The worker threads of the batched calls.
//!
//! Batches of states (the functions of [`crate::batch`]) run on one pool of worker threads
//! per process. Its size is, in order of precedence:
//!
//! 1. the last [`set_num_threads`] call,
//! 2. the environment variable `ROBODYN_NUM_THREADS` (a positive integer), read once, at
//!    the first batched call or the first [`num_threads`] call,
//! 3. the number of cores the process may run on
//!    ([`std::thread::available_parallelism`]), read once.
//!
//! With one thread, batches run on the calling thread and no pool is started. Every row of
//! a batch is computed by the same kernel on the same group of rows whatever the number of
//! threads, so results are bitwise identical for every thread count.
//!
//! Threads do not survive `fork`: a child process inherits the parent's memory, including
//! the bookkeeping of its pool, but none of its threads. The pool therefore remembers the
//! process that started it, and a batched call in a child (a `multiprocessing` worker with
//! the `fork` start method, say) starts a pool of its own; the parent's is left untouched.
//!
//! Without the `parallel` cargo feature (on by default), rayon is not a dependency and
//! batches always run on the calling thread: [`num_threads`] is then 1.
//!
//! ```
//! robodyn::threads::set_num_threads(1).unwrap();
//! assert_eq!(robodyn::threads::num_threads().unwrap(), 1);
//! ```

use crate::error::{Error, Result};
use std::sync::{Mutex, MutexGuard};

/// The environment variable that sets the number of threads when [`set_num_threads`] has
/// not been called.
pub const ENV_VAR: &str = "ROBODYN_NUM_THREADS";

#[cfg(feature = "parallel")]
type Pool = std::sync::Arc<rayon::ThreadPool>;

struct State {
    /// Set by [`set_num_threads`].
    requested: Option<usize>,
    /// `ROBODYN_NUM_THREADS`, once read: `Ok(None)` when unset or empty.
    env: Option<std::result::Result<Option<usize>, String>>,
    /// The pool and the process that started it.
    #[cfg(feature = "parallel")]
    pool: Option<(u32, Pool)>,
}

static STATE: Mutex<State> = Mutex::new(State {
    requested: None,
    env: None,
    #[cfg(feature = "parallel")]
    pool: None,
});

/// The state, locked. The lock is only ever held for a few instructions (never while a
/// pool starts or runs), so a `fork` from another thread cannot leave it locked in the
/// child in practice; a panic while it was held leaves nothing half-written.
fn state() -> MutexGuard<'static, State> {
    STATE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn parse_env(value: &str) -> std::result::Result<Option<usize>, String> {
    let value = value.trim();
    if value.is_empty() {
        return Ok(None);
    }
    match value.parse::<usize>() {
        Ok(n) if n > 0 => Ok(Some(n)),
        _ => Err(value.to_string()),
    }
}

/// The number of cores the process may run on, read once (the standard library asks the
/// operating system, and the cgroup limits on Linux, at every call).
fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The number of threads asked for (by call, environment or core count).
fn configured(state: &mut State) -> Result<usize> {
    if let Some(n) = state.requested {
        return Ok(n);
    }
    let env = state
        .env
        .get_or_insert_with(|| match std::env::var(ENV_VAR) {
            Ok(v) => parse_env(&v),
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(std::env::VarError::NotUnicode(v)) => Err(v.to_string_lossy().into_owned()),
        });
    match env {
        Ok(Some(n)) => Ok(*n),
        Ok(None) => Ok(cores()),
        Err(value) => Err(Error::invalid(
            ENV_VAR,
            "a positive integer number of threads (or unset)",
            format!("{value:?}"),
        )),
    }
}

/// Sets the number of threads of the batched calls in this process (`n = 1`: on the
/// calling thread). Overrides `ROBODYN_NUM_THREADS`. The pool is restarted at the next
/// batched call; a batch running meanwhile finishes on the old one.
pub fn set_num_threads(n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::invalid("n", "a positive number of threads", n));
    }
    let mut s = state();
    s.requested = Some(n);
    #[cfg(feature = "parallel")]
    {
        if matches!(&s.pool, Some((_, pool)) if pool.current_num_threads() != n) {
            // Dropped outside the lock: its threads are told to stop.
            let old = s.pool.take();
            drop(s);
            drop(old);
        }
    }
    Ok(())
}

/// The number of threads the next batched call will use: 1 without the `parallel`
/// feature. An error if `ROBODYN_NUM_THREADS` is set to anything but a positive integer
/// and [`set_num_threads`] has not been called.
pub fn num_threads() -> Result<usize> {
    let n = configured(&mut state())?;
    Ok(if cfg!(feature = "parallel") { n } else { 1 })
}

/// The pool of this process, started if needed; `None` for one thread (or when no
/// thread can be started: then batches run on the calling thread).
#[cfg(feature = "parallel")]
fn pool() -> Option<Pool> {
    let pid = std::process::id();
    let n = {
        let mut s = state();
        let n = configured(&mut s).unwrap_or(1);
        match s.pool.take() {
            Some((owner, pool)) if owner == pid => {
                if pool.current_num_threads() == n {
                    s.pool = Some((owner, pool.clone()));
                    return Some(pool);
                }
                drop(s);
                drop(pool);
            }
            // Inherited through fork: its threads are not in this process, and its
            // bookkeeping may be mid-update. Never touch it again.
            Some(inherited) => std::mem::forget(inherited),
            None => {}
        }
        n
    };
    if n <= 1 {
        return None;
    }
    let pool = std::sync::Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .thread_name(|i| format!("robodyn-{i}"))
            .build()
            .ok()?,
    );
    let mut s = state();
    match &s.pool {
        // Another thread started one meanwhile: use it, drop ours.
        Some((owner, other)) if *owner == pid && other.current_num_threads() == n => {
            Some(other.clone())
        }
        _ => {
            s.pool = Some((pid, pool.clone()));
            Some(pool)
        }
    }
}

/// Checks the thread configuration (an invalid `ROBODYN_NUM_THREADS`), so that batches
/// can report it before they start.
pub(crate) fn check() -> Result<()> {
    num_threads().map(|_| ())
}

/// Runs `work(state, (c, chunk))` on each chunk `c` of `chunk` values of `out` (the last
/// may be shorter), on the pool when `serial` is false and the pool has more than one
/// thread, else on the calling thread. Each thread makes its `state` with `init`; chunks
/// are handed out in runs of at least `min_run`. Returns the first error.
pub(crate) fn try_for_each_chunk<S, E, I, F>(
    out: &mut [f64],
    chunk: usize,
    serial: bool,
    min_run: usize,
    init: I,
    work: F,
) -> std::result::Result<(), E>
where
    E: Send,
    I: Fn() -> S + Sync + Send,
    F: Fn(&mut S, (usize, &mut [f64])) -> std::result::Result<(), E> + Sync + Send,
{
    #[cfg(feature = "parallel")]
    if !serial {
        if let Some(pool) = pool() {
            use rayon::prelude::*;
            let chunks = out.len().div_ceil(chunk.max(1));
            let run = (chunks / (pool.current_num_threads() * 8)).max(min_run);
            return pool.install(|| {
                out.par_chunks_mut(chunk)
                    .enumerate()
                    .with_min_len(run)
                    .try_for_each_init(&init, &work)
            });
        }
    }
    let _ = (serial, min_run);
    let mut s = init();
    out.chunks_mut(chunk)
        .enumerate()
        .try_for_each(|x| work(&mut s, x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn env_values() {
        assert_eq!(parse_env(""), Ok(None));
        assert_eq!(parse_env(" 3 "), Ok(Some(3)));
        assert!(parse_env("0").is_err());
        assert!(parse_env("-2").is_err());
        assert!(parse_env("many").is_err());
    }
}
