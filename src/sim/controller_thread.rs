//! The controller on its own thread, as the thesis's rig had it on its own board (the dSPACE
//! DS1104 beside the RTDS): the plant hands over sample k and steps on while the controller
//! computes; the command is collected when it is due (`command_delay_periods` >= 1: at the next
//! sample). The data flow is that of the single-threaded run, so the trace is the same, bit for
//! bit; the controller's time is hidden behind the plant's steps.
//!
//! A sample period is a few microseconds of wall time, far below what a parked thread takes to
//! wake, so both sides wait by spinning on one atomic each, yield to the scheduler after
//! [`SPINS`] rounds (a machine with fewer free cores than threads still progresses) and sleep
//! after [`YIELDS`] more (the other side is busy elsewhere: writing files, a long pause), so
//! that a waiting side does not hold a core.

use super::{ControlLink, SimError};
use crate::control::{ControlError, Controller, Dq};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};

/// Spin rounds before a waiting side starts yielding its core.
const SPINS: u32 = 2_000;
/// Yields before a waiting side sleeps [`NAP`] at a time.
const YIELDS: u32 = 2_000;
const NAP: std::time::Duration = std::time::Duration::from_micros(50);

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
    /// An initialization (its `d`, `q` the steady command) or a sample.
    initialize: AtomicBool,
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

/// The controller thread: answer each request until the plant stops.
fn serve(mailbox: &Mailbox, controller: &mut dyn Controller) {
    let _gone = Gone(mailbox);
    let (request, answer) = (&mailbox.request, &mailbox.answer);
    let mut done = 0;
    while let Some(n) =
        wait_for(|| Some(request.posted.load(Ordering::Acquire)).filter(|&n| n != done), &mailbox.ends.stop)
    {
        let f = |a: &AtomicU64| f64::from_bits(a.load(Ordering::Relaxed));
        let input = Dq { d: f(&request.error_d), q: f(&request.error_q) };
        let result = if request.initialize.load(Ordering::Relaxed) {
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
        answer.answered.store(n, Ordering::Release);
        done = n;
    }
}

/// The plant's end of a controller on its own thread (made by [`with_controller_thread`]).
pub struct ControllerThread<'a> {
    mailbox: &'a Mailbox,
    posted: u64,
    /// Simulation time of the request in flight [s], for its error.
    t_s: f64,
}

impl ControllerThread<'_> {
    fn post(&mut self, initialize: bool, input: Dq, dt_s: f64, t_s: f64) {
        let r = &self.mailbox.request;
        r.initialize.store(initialize, Ordering::Relaxed);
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
}

impl ControlLink for ControllerThread<'_> {
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError> {
        self.post(true, steady_command, 0.0, 0.0);
        self.answer().map(|_| ())
    }

    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Dq, SimError> {
        self.send(seq, t_s, error, dt_s)?;
        self.receive()
    }

    fn send(&mut self, _seq: u64, t_s: f64, error: Dq, dt_s: f64) -> Result<Option<Dq>, SimError> {
        self.post(false, error, dt_s, t_s);
        Ok(None)
    }

    fn receive(&mut self) -> Result<Dq, SimError> {
        self.answer()
    }
}

/// Run `f` with `controller` on its own thread behind the link it is given; the thread ends
/// when `f` returns. A panic of the controller is the run's error, not a hang.
pub fn with_controller_thread<R>(
    controller: &mut dyn Controller,
    f: impl FnOnce(&mut ControllerThread<'_>) -> Result<R, SimError>,
) -> Result<R, SimError> {
    let mailbox = Mailbox::default();
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .name("controller".into())
            .spawn_scoped(scope, || serve(&mailbox, controller))
            .map_err(|e| SimError::Link { time_s: 0.0, message: format!("starting the controller thread: {e}") })?;
        let result = f(&mut ControllerThread { mailbox: &mailbox, posted: 0, t_s: 0.0 });
        mailbox.ends.stop.store(true, Ordering::Release);
        // A panic in the controller has already been reported to `f` as an error.
        let _ = worker.join();
        result
    })
}
