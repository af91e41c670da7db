//! Independent runs in parallel: one pool of worker threads (`--jobs N`, by default one per
//! core) for every command that runs several scenarios, controllers, sweep points or GA
//! individuals. Each run is computed exactly as it is alone and the results come back in the
//! order of the inputs, so what a command writes does not depend on the number of jobs.

use super::ControllerPlacement;
use rayon::prelude::*;
use thiserror::Error;

/// The pool could not be made.
#[derive(Debug, Error)]
pub enum JobsError {
    /// `--jobs 0`.
    #[error("--jobs 0: at least one job is needed")]
    Zero,
    /// The operating system refused the threads.
    #[error("starting {threads} worker threads")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// What the pool said.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
}

/// A pool of worker threads for independent runs.
pub struct Jobs {
    pool: rayon::ThreadPool,
    threads: usize,
}

impl Jobs {
    /// A pool of `threads` workers; `None`: one per core this process may use.
    pub fn new(threads: Option<usize>) -> Result<Self, JobsError> {
        let threads = match threads {
            Some(0) => return Err(JobsError::Zero),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("run-{i}"))
            .build()
            .map_err(|source| JobsError::Threads { threads, source })?;
        Ok(Self { pool, threads })
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// `f` of every item, run on the pool, in the order of `items`.
    pub fn map<T: Sync, R: Send>(&self, items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> Vec<R> {
        self.pool.install(|| items.par_iter().map(f).collect())
    }

    /// Run `f` with this pool as the one its parallel iterators use (sweeps, the GA).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// Where the controller of each of `runs` runs on this pool computes: on its own (adaptive)
    /// thread only when the runs going on at once leave a core free.
    pub fn placement(&self, runs: usize) -> ControllerPlacement {
        ControllerPlacement::for_run(runs.min(self.threads))
    }
}
