//! The controller on its own thread, as the thesis's rig had it on its own board (the dSPACE
//! DS1104 beside the RTDS): the plant hands over sample k and steps on while the controller
//! computes; the command is collected when it is due (`command_delay_periods` >= 1: at the next
//! sample). The data flow is that of the single-threaded run, so the trace is the same, bit for
//! bit; the controller's time is hidden behind the plant's steps.
//!
//! A sample period is a few microseconds of wall time, far below what a parked thread takes to
//! wake, so both sides wait by spinning on one atomic each, yield to the scheduler after
//! [`SPINS`] rounds and sleep after [`YIELDS`] more (the other side is busy elsewhere: writing
//! files, a long pause), so that a waiting side does not hold a core.
//!
//! That pays only while both threads have a core each. When another program takes one, every
//! hand-over waits for the scheduler and a run on two threads is tens of times slower than on
//! one. So the link is adaptive ([`with_controller_thread`] with `adaptive`): it times windows
//! of [`WINDOW_SAMPLES`] samples, the controller called on the plant's thread and on its own
//! in turn, keeps the thread only while its windows are measurably faster, and otherwise calls
//! the controller on the plant's thread, the controller thread parked (no core used), trying
//! the thread again after a back-off. Where the controller computes changes no number of the
//! run: only its speed.

use super::{ControlLink, SimError};
use crate::control::{ControlError, Controller, Dq};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};
use std::time::Instant;

/// Spin rounds before a waiting side starts yielding its core.
const SPINS: u32 = 2_000;
/// Yields before a waiting side sleeps [`NAP`] at a time.
const YIELDS: u32 = 2_000;
const NAP: std::time::Duration = std::time::Duration::from_micros(50);

/// Samples in one timed window of an adaptive link (0.1 s simulated at a 100 us period, about
/// a millisecond of wall time): long enough that a clock read per window costs nothing, short
/// enough that a window with a stalled hand-over is left soon.
const WINDOW_SAMPLES: u32 = 1_000;
/// The thread is kept while its windows take less than this share of the last window on the
/// plant's thread: it must measurably help.
const KEEP_BELOW: f64 = 0.95;
/// Samples between two looks at the clock in a window on the controller's thread.
const CHECK_SAMPLES: u32 = 16;
/// Windows on the controller's thread before the plant's thread is timed again (the load of
/// the machine, and the plant's own cost, change during a run).
const RECHECK_WINDOWS: u32 = 64;
/// Windows on the plant's thread after the thread lost, doubled after each further loss up to
/// [`MAX_BACKOFF_WINDOWS`].
const FIRST_BACKOFF_WINDOWS: u32 = 8;
const MAX_BACKOFF_WINDOWS: u32 = 1_024;

/// What a request asks of the controller thread.
const SAMPLE: u8 = 0;
const INITIALIZE: u8 = 1;
/// Let go of the controller and wait, parked, for the next request.
const PARK: u8 = 2;

/// One request and its answer at a time, f64s as bits. The request (written by the plant) and
/// the answer (written by the controller) are on cache lines of their own, so that neither
/// side's writes evict the line the other spins on; the flags that end the run share a line
/// that is written only then, and the failure's lock is taken only after a failure, so a
/// sample moves just the two lines between the cores.
#[derive(Default)]
struct Mailbox {
    request: Request,
    answer: Answer,
    ends: Ends,
    failure: Mutex<Option<ControlError>>,
}

#[derive(Default)]
#[repr(align(128))]
struct Ends {
    /// The plant is done: the controller thread returns.
    stop: AtomicBool,
    /// The controller thread has returned (or panicked): nobody will answer.
    gone: AtomicBool,
}

#[derive(Default)]
#[repr(align(128))]
struct Request {
    /// Number of the last request posted (written after its payload).
    posted: AtomicU64,
    /// [`SAMPLE`], [`INITIALIZE`] (its `d`, `q` the steady command) or [`PARK`].
    kind: AtomicU8,
    error_d: AtomicU64,
    error_q: AtomicU64,
    dt_s: AtomicU64,
}

#[derive(Default)]
#[repr(align(128))]
struct Answer {
    /// Number of the last request answered (written after the answer).
    answered: AtomicU64,
    /// The controller failed on a request: its error is in [`Mailbox::failure`].
    failed: AtomicBool,
    command_d: AtomicU64,
    command_q: AtomicU64,
}

/// Spin, then yield, until `ready` gives a value; `None` once `give_up` is set.
fn wait_for<T>(mut ready: impl FnMut() -> Option<T>, give_up: &AtomicBool) -> Option<T> {
    let mut rounds = 0;
    loop {
        if let Some(v) = ready() {
            return Some(v);
        }
        if give_up.load(Ordering::Acquire) {
            return ready();
        }
        if rounds < SPINS {
            std::hint::spin_loop();
        } else if rounds < SPINS + YIELDS {
            std::thread::yield_now();
        } else {
            std::thread::sleep(NAP);
        }
        rounds = rounds.saturating_add(1);
    }
}

/// Sets [`Mailbox::gone`] when the controller thread ends, by return or by panic.
struct Gone<'a>(&'a Mailbox);

impl Drop for Gone<'_> {
    fn drop(&mut self) {
        self.0.ends.gone.store(true, Ordering::Release);
    }
}

type Shared<'c> = Mutex<&'c mut dyn Controller>;

fn lock<'s, 'c>(shared: &'s Shared<'c>) -> MutexGuard<'s, &'c mut dyn Controller> {
    shared.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The controller thread: answer each request until the plant stops. It starts parked, without
/// the controller, and holds the controller's lock from its first request to the next
/// [`PARK`], so a sample takes no lock.
fn serve(mailbox: &Mailbox, shared: &Shared<'_>) {
    let _gone = Gone(mailbox);
    let (request, answer, stop) = (&mailbox.request, &mailbox.answer, &mailbox.ends.stop);
    let mut done = 0;
    let mut held = None;
    loop {
        let next = || Some(request.posted.load(Ordering::Acquire)).filter(|&n| n != done);
        let n = if held.is_some() {
            wait_for(next, stop)
        } else {
            loop {
                if let Some(n) = next() {
                    break Some(n);
                }
                if stop.load(Ordering::Acquire) {
                    break None;
                }
                std::thread::park();
            }
        };
        let Some(n) = n else { return };
        let kind = request.kind.load(Ordering::Relaxed);
        if kind == PARK {
            held = None;
        } else {
            let controller = held.get_or_insert_with(|| lock(shared));
            let f = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
            let input = Dq { d: f(&request.error_d), q: f(&request.error_q) };
            let result = if kind == INITIALIZE {
                controller.initialize(input);
                Ok(input)
            } else {
                controller.step(input, f(&request.dt_s))
            };
            match result {
                Ok(c) => {
                    answer.command_d.store(c.d.to_bits(), Ordering::Relaxed);
                    answer.command_q.store(c.q.to_bits(), Ordering::Relaxed);
                }
                Err(e) => {
                    *mailbox.failure.lock().unwrap_or_else(PoisonError::into_inner) = Some(e);
                    answer.failed.store(true, Ordering::Relaxed);
                }
            }
        }
        answer.answered.store(n, Ordering::Release);
        done = n;
    }
}

/// Where the samples of an adaptive link go, and for how many more windows.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stretch {
    /// On the plant's thread; the last of these windows is the reference the thread must beat.
    Local { windows_left: u32 },
    /// On the controller's thread, while its windows beat `reference_s`; `awake` once the
    /// parked thread has answered its first samples.
    Threaded { windows_left: u32, reference_s: f64, awake: bool },
}

/// The adaptive link's clock and decisions ([`WINDOW_SAMPLES`] and the constants beside it).
struct Adaptation {
    /// `Instant::now`, or a test's clock.
    clock: fn() -> Instant,
    /// [`free_core`], or a test's answer.
    free_core: fn() -> bool,
    stretch: Stretch,
    samples_in_window: u32,
    window_started: Instant,
    backoff_windows: u32,
    windows_threaded: u64,
    windows_local: u64,
}

impl Adaptation {
    fn new(Senses { clock, free_core }: Senses) -> Self {
        Self {
            clock,
            free_core,
            // The first window warms the caches, the second is the reference.
            stretch: Stretch::Local { windows_left: 2 },
            samples_in_window: 0,
            window_started: clock(),
            backoff_windows: FIRST_BACKOFF_WINDOWS,
            windows_threaded: 0,
            windows_local: 0,
        }
    }

    /// Count a sample; at the end of a window, where the next one goes. A window on the
    /// controller's thread is also cut short as soon as it has taken longer than the whole window
    /// it must beat (looked at every [`CHECK_SAMPLES`] samples): under load one such window
    /// would cost tens of milliseconds, this way it costs at most about one window.
    fn tick(&mut self) -> Stretch {
        self.samples_in_window += 1;
        let n = self.samples_in_window;
        match self.stretch {
            Stretch::Local { windows_left } => {
                if n < WINDOW_SAMPLES {
                    return self.stretch;
                }
                let window_s = self.restart_window();
                self.windows_local += 1;
                self.stretch = if windows_left > 1 {
                    Stretch::Local { windows_left: windows_left - 1 }
                } else if (self.free_core)() {
                    Stretch::Threaded { windows_left: RECHECK_WINDOWS, reference_s: window_s, awake: false }
                } else {
                    // No core for the thread: as good as lost, and nothing spent finding out.
                    self.lost()
                };
            }
            Stretch::Threaded { awake: false, windows_left, reference_s } => {
                // The first samples wake the parked thread: they are not timed.
                if n == CHECK_SAMPLES {
                    self.restart_window();
                    self.stretch = Stretch::Threaded { windows_left, reference_s, awake: true };
                }
            }
            Stretch::Threaded { awake: true, windows_left, reference_s } => {
                if n < WINDOW_SAMPLES && !n.is_multiple_of(CHECK_SAMPLES) {
                    return self.stretch;
                }
                let elapsed_s = ((self.clock)() - self.window_started).as_secs_f64();
                let losing = elapsed_s >= KEEP_BELOW * reference_s;
                if !losing && n < WINDOW_SAMPLES {
                    return self.stretch;
                }
                self.restart_window();
                self.windows_threaded += 1;
                self.stretch = if losing {
                    self.lost()
                } else {
                    self.backoff_windows = FIRST_BACKOFF_WINDOWS;
                    match windows_left {
                        0 | 1 => Stretch::Local { windows_left: 1 },
                        n => Stretch::Threaded { windows_left: n - 1, reference_s, awake: true },
                    }
                };
            }
        }
        self.stretch
    }

    /// Back to the plant's thread for the back-off, which doubles for the next time.
    fn lost(&mut self) -> Stretch {
        let windows_left = self.backoff_windows;
        self.backoff_windows = (2 * self.backoff_windows).min(MAX_BACKOFF_WINDOWS);
        Stretch::Local { windows_left }
    }

    /// Start a new window; the one that ends [s].
    fn restart_window(&mut self) -> f64 {
        let now = (self.clock)();
        let window_s = (now - self.window_started).as_secs_f64();
        self.window_started = now;
        self.samples_in_window = 0;
        window_s
    }
}

/// How an adaptive run shared its windows between the two places ([`ControllerThread::usage`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ThreadUsage {
    /// Timed windows with the controller on its own thread.
    pub windows_threaded: u64,
    /// Timed windows with the controller on the plant's thread.
    pub windows_local: u64,
}

/// The plant's end of a controller on its own thread (made by [`with_controller_thread`]).
pub struct ControllerThread<'s, 'c> {
    mailbox: &'s Mailbox,
    shared: &'s Shared<'c>,
    worker: &'s std::thread::Thread,
    /// The controller, while the plant's thread calls it (the controller thread parked).
    local: Option<MutexGuard<'s, &'c mut dyn Controller>>,
    /// The controller thread is parked (or about to be): the next request wakes it.
    parked: bool,
    posted: u64,
    /// Simulation time of the request in flight [s], for its error.
    t_s: f64,
    adaptation: Option<Adaptation>,
}

impl ControllerThread<'_, '_> {
    /// How the run's windows were shared, for an adaptive link; `None` for one that always
    /// uses the thread.
    pub fn usage(&self) -> Option<ThreadUsage> {
        self.adaptation
            .as_ref()
            .map(|a| ThreadUsage { windows_threaded: a.windows_threaded, windows_local: a.windows_local })
    }

    fn post(&mut self, kind: u8, input: Dq, dt_s: f64, t_s: f64) {
        let r = &self.mailbox.request;
        r.kind.store(kind, Ordering::Relaxed);
        r.error_d.store(input.d.to_bits(), Ordering::Relaxed);
        r.error_q.store(input.q.to_bits(), Ordering::Relaxed);
        r.dt_s.store(dt_s.to_bits(), Ordering::Relaxed);
        self.posted += 1;
        self.t_s = t_s;
        r.posted.store(self.posted, Ordering::Release);
    }

    fn answer(&mut self) -> Result<Dq, SimError> {
        let (m, n) = (self.mailbox, self.posted);
        let a = &m.answer;
        let answered = wait_for(|| (a.answered.load(Ordering::Acquire) == n).then_some(()), &m.ends.gone);
        if answered.is_none() {
            let message = "the controller thread ended without answering (it panicked)".to_string();
            return Err(SimError::Link { time_s: self.t_s, message });
        }
        if a.failed.load(Ordering::Relaxed) {
            if let Some(source) = m.failure.lock().unwrap_or_else(PoisonError::into_inner).take() {
                return Err(SimError::Control { time_s: self.t_s, source });
            }
        }
        let f = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
        Ok(Dq { d: f(&a.command_d), q: f(&a.command_q) })
    }

    /// Take the controller onto the plant's thread (nothing is in flight).
    fn come_home(&mut self) -> Result<(), SimError> {
        if self.local.is_none() {
            self.post(PARK, Dq::default(), 0.0, self.t_s);
            self.answer()?;
            self.parked = true;
            self.local = Some(lock(self.shared));
        }
        Ok(())
    }

    /// Hand a request to the controller thread, waking it if it is parked.
    fn post_away(&mut self, kind: u8, input: Dq, dt_s: f64, t_s: f64) {
        self.local = None;
        self.post(kind, input, dt_s, t_s);
        if self.parked {
            self.parked = false;
            self.worker.unpark();
        }
    }
}

impl ControlLink for ControllerThread<'_, '_> {
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError> {
        if let Some(local) = self.local.as_mut() {
            local.initialize(steady_command);
            return Ok(());
        }
        self.post_away(INITIALIZE, steady_command, 0.0, 0.0);
        self.answer().map(|_| ())
    }

    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError> {
        match self.send(seq, t_s, error, dt_s)? {
            Some(command) => Ok(command),
            None => self.receive(),
        }
    }

    fn send(&mut self, _seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Option<Dq>, SimError> {
        if let Some(Stretch::Local { .. }) = self.adaptation.as_mut().map(Adaptation::tick) {
            self.come_home()?;
            let local = self.local.as_mut().expect("the controller is on the plant's thread");
            return local.step(error, dt_s).map(Some).map_err(|source| SimError::Control { time_s: t_s, source });
        }
        self.post_away(SAMPLE, error, dt_s, t_s);
        Ok(None)
    }

    fn receive(&mut self) -> Result<Dq, SimError> {
        self.answer()
    }
}

/// Run `f` with `controller` behind a link to a thread of its own; the thread ends when `f`
/// returns. With `adaptive` the link calls the controller on the plant's thread whenever that
/// is the faster place (the module's doc); without, every sample goes to the thread. A panic of
/// the controller on its thread is the run's error, not a hang.
pub fn with_controller_thread<R>(
    controller: &mut dyn Controller,
    adaptive: bool,
    f: impl FnOnce(&mut ControllerThread<'_, '_>) -> Result<R, SimError>,
) -> Result<R, SimError> {
    clocked(controller, adaptive.then_some(Senses { clock: Instant::now, free_core }), f)
}

/// True when fewer tasks are runnable on this machine than it has cores (Linux's /proc/stat
/// `procs_running`, which counts the plant's own thread): a controller thread would find a core
/// of its own. Where that cannot be read, true: the timed windows decide alone.
fn free_core() -> bool {
    let Ok(stat) = std::fs::read_to_string("/proc/stat") else { return true };
    let running = stat.lines().find_map(|l| l.strip_prefix("procs_running ")?.trim().parse::<usize>().ok());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    running.is_none_or(|r| r < cores)
}

/// What an adaptive link reads of the world: the time, and whether a core is free.
#[derive(Clone, Copy)]
struct Senses {
    clock: fn() -> Instant,
    free_core: fn() -> bool,
}

/// [`with_controller_thread`], adaptive when it has `senses`.
fn clocked<R>(
    controller: &mut dyn Controller,
    senses: Option<Senses>,
    f: impl FnOnce(&mut ControllerThread<'_, '_>) -> Result<R, SimError>,
) -> Result<R, SimError> {
    let adaptive = senses.is_some();
    let mailbox = Mailbox::default();
    let shared: Shared<'_> = Mutex::new(controller);
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("controller".into())
            .spawn_scoped(scope, || serve(&mailbox, &shared))
            .map_err(|e| SimError::Link { time_s: 0.0, message: format!("starting the controller thread: {e}") })?;
        let mut link = ControllerThread {
            mailbox: &mailbox,
            shared: &shared,
            worker: worker.thread(),
            local: adaptive.then(|| lock(&shared)),
            parked: true,
            posted: 0,
            t_s: 0.0,
            adaptation: senses.map(Adaptation::new),
        };
        let result = f(&mut link);
        drop(link);
        mailbox.ends.stop.store(true, Ordering::Release);
        worker.thread().unpark();
        // A panic in the controller has already been reported to `f` as an error.
        let _ = worker.join();
        result
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControllerKind, DqController};
    use crate::params::{ParamMap, ParamValue};
    use std::time::Duration;

    /// A clock the test moves: nanoseconds since `START`.
    static NOW_NS: AtomicU64 = AtomicU64::new(0);
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();

    fn test_clock() -> Instant {
        *START.get_or_init(Instant::now) + Duration::from_nanos(NOW_NS.load(Ordering::Relaxed))
    }

    fn pi() -> DqController {
        let mut map = ParamMap::default();
        map.set("controller_type", ParamValue::String("pi".into()));
        map.set("kp", ParamValue::Double(1.387));
        map.set("ti_s", ParamValue::Double(0.028));
        DqController::from_params(map).unwrap()
    }

    #[test]
    fn the_adaptive_link_moves_the_controller_both_ways_and_every_command_is_the_direct_one() {
        let (mut away, mut direct) = (pi(), pi());
        assert_eq!(away.kind(), ControllerKind::Pi);
        let samples = 60 * WINDOW_SAMPLES as u64;
        let usage = clocked(&mut away, Some(Senses { clock: test_clock, free_core: || true }), |link| {
            link.initialize(Dq { d: 0.1, q: -0.2 })?;
            direct.initialize(Dq { d: 0.1, q: -0.2 });
            for k in 1..=samples {
                let local = link.local.is_some();
                // A sample costs 1 us on the plant's thread; on the controller's, 0.5 us in
                // the first stretches and 3 us from the 20th window on: the link must take the
                // thread, then give it up.
                let window = k / u64::from(WINDOW_SAMPLES);
                let cost_ns = if local {
                    1_000
                } else if window < 20 {
                    500
                } else {
                    3_000
                };
                NOW_NS.fetch_add(cost_ns, Ordering::Relaxed);
                let error = Dq { d: (k as f64 * 1e-3).sin(), q: (k as f64 * 7e-4).cos() };
                let got = link.exchange(k, k as f64 * 1e-4, error, 1e-4)?;
                assert_eq!(got, direct.step(error, 1e-4).unwrap(), "sample {k}");
            }
            Ok(link.usage().unwrap())
        })
        .unwrap();
        assert!(usage.windows_threaded >= 10, "{usage:?}");
        assert!(usage.windows_local >= 30, "{usage:?}");
    }
}
