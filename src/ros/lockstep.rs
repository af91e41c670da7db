//! Lockstep over ROS 2: the plant publishes `ErrorSignals` k and waits for `VoltageCommand` k
//! (DESIGN.md §4). The handshake survives DDS discovery: the plant re-publishes a sample until
//! its answer arrives, and a controller answers a repeated `seq` with its cached command without
//! stepping again, so no sample is lost or applied twice. `seq` 0 is the start-up handshake: its
//! `d`, `q` carry the command that holds the plant's initial steady state; the controller presets
//! its integrators to it and echoes it.

use super::msgs::{ErrorSignals, Header, Time, VoltageCommand};
use crate::control::{Controller, Dq};
use crate::sim::{ControlLink, SimError};
use ros2_client::dds::{Publisher, Subscription};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The plant's end of the lockstep link.
pub struct LockstepLink {
    errors: Publisher<ErrorSignals>,
    commands: Subscription<VoltageCommand>,
    /// Give up on a sample after this long [the run stops with a link error].
    pub timeout: Duration,
    /// Give up on the start-up handshake (sample 0: discovery included) after this long.
    pub startup_timeout: Duration,
    /// Re-publish an unanswered sample after this long.
    pub resend: Duration,
}

impl LockstepLink {
    /// A link over a publisher of errors and a subscription to commands.
    pub fn new(errors: Publisher<ErrorSignals>, commands: Subscription<VoltageCommand>) -> Self {
        Self {
            errors,
            commands,
            timeout: Duration::from_secs(10),
            startup_timeout: Duration::from_secs(60),
            resend: Duration::from_millis(200),
        }
    }

    fn round_trip(&mut self, seq: u64, t_s: f64, d: f64, q: f64) -> Result<Dq, SimError> {
        let msg = ErrorSignals { header: Header { stamp: Time::from_secs(t_s), frame_id: String::new() }, seq, d, q };
        let err = |message: String| SimError::Link { time_s: t_s, message };
        let start = Instant::now();
        let mut sent = Instant::now();
        self.errors.publish(msg.clone()).map_err(|e| err(format!("publish: {e:?}")))?;
        loop {
            match self.commands.take().map_err(|e| err(format!("take: {e:?}")))? {
                Some((c, _)) if c.seq == seq => return Ok(Dq { d: c.d, q: c.q }),
                Some(_) => continue, // an answer to an earlier, re-sent sample
                None => {}
            }
            let limit = if seq == 0 { self.startup_timeout } else { self.timeout };
            if start.elapsed() > limit {
                return Err(err(format!("no VoltageCommand for sample {seq} within {limit:?}")));
            }
            if sent.elapsed() > self.resend {
                self.errors.publish(msg.clone()).map_err(|e| err(format!("publish: {e:?}")))?;
                sent = Instant::now();
            }
            std::thread::yield_now();
        }
    }
}

impl ControlLink for LockstepLink {
    fn initialize(&mut self, steady_command: Dq) -> Result<(), SimError> {
        self.round_trip(0, 0.0, steady_command.d, steady_command.q).map(|_| ())
    }

    fn exchange(&mut self, seq: u64, t_s: f64, error: Dq, _dt_s: f64) -> Result<Dq, SimError> {
        self.round_trip(seq, t_s, error.d, error.q)
    }
}

/// Serve a controller on the controller's end of the link until `stop`: answer each sample once,
/// and repeated samples from the cache.
pub fn serve(
    controller: &mut dyn Controller,
    errors: &Subscription<ErrorSignals>,
    commands: &Publisher<VoltageCommand>,
    dt_s: f64,
    stop: &AtomicBool,
) -> Result<(), String> {
    let mut last: Option<VoltageCommand> = None;
    while !stop.load(Ordering::Relaxed) {
        let Some((e, _)) = errors.take().map_err(|e| format!("take: {e:?}"))? else {
            std::thread::yield_now();
            continue;
        };
        let answer = match &last {
            Some(c) if c.seq == e.seq => c.clone(),
            Some(c) if c.seq > e.seq && e.seq != 0 => continue, // stale duplicate
            _ => {
                let out = if e.seq == 0 {
                    controller.initialize(Dq { d: e.d, q: e.q });
                    Dq { d: e.d, q: e.q }
                } else {
                    controller.step(Dq { d: e.d, q: e.q }, dt_s).map_err(|err| format!("sample {}: {err}", e.seq))?
                };
                VoltageCommand { header: e.header.clone(), seq: e.seq, d: out.d, q: out.q }
            }
        };
        commands.publish(answer.clone()).map_err(|e| format!("publish: {e:?}"))?;
        last = Some(answer);
    }
    Ok(())
}
