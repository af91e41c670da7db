//! Lockstep over ROS 2: the plant publishes `ErrorSignals` k and waits for `VoltageCommand` k
//! (DESIGN.md §4). The handshake survives DDS discovery: the plant re-publishes a sample until
//! its answer arrives, and a controller answers a repeated `seq` with its cached command without
//! stepping again, so no sample is lost or applied twice. `seq` 0 is the start-up handshake: its
//! `d`, `q` carry the command that holds the plant's initial steady state; the controller presets
//! its integrators to it and echoes it. A controller that stops answering gets `timeout`, then
//! the configured [`Fallback`] applies for the rest of the run, and the run's record says so.

use super::msgs::{ErrorSignals, Float64, Header, Time, VoltageCommand};
use super::record::{first_of_seq, log_time_ns, RunTopic, SharedBag};
use crate::control::{Controller, Dq};
use crate::sim::{ControlLink, Fallback, SimError};
use mio::{Events, Interest, Poll, Token};
use ros2_client::dds::{Publisher, Subscription};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Loop-delay statistics of a realtime run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoopStats {
    /// Measured delays from publishing a sample to receiving its command [s].
    pub delays_s: Vec<f64>,
    /// Samples whose command had not arrived when the next sample was taken (the plant held
    /// the older command).
    pub missed: u64,
    /// Samples taken.
    pub samples: u64,
}

impl LoopStats {
    /// The `q` quantile of the delays [s] (NaN when none was measured).
    pub fn quantile_s(&self, q: f64) -> f64 {
        if self.delays_s.is_empty() {
            return f64::NAN;
        }
        let mut d = self.delays_s.clone();
        d.sort_by(f64::total_cmp);
        d[((d.len() - 1) as f64 * q).round() as usize]
    }
}

/// The plant's end of the lockstep link.
pub struct LockstepLink {
    errors: Publisher<ErrorSignals>,
    commands: Subscription<VoltageCommand>,
    /// Wait this long for a sample's answer, then fall back.
    pub timeout: Duration,
    /// What to do when the controller stops answering.
    pub fallback: Fallback,
    /// Give up on the start-up handshake (sample 0: discovery included) after this long.
    pub startup_timeout: Duration,
    /// Re-publish an unanswered sample after this long.
    pub resend: Duration,
    /// The command in force: the last one received, or the fallback's.
    last: Dq,
    /// Set once the fallback applies: samples are still published, answers no longer awaited.
    fallen_back: bool,
    events: std::collections::VecDeque<String>,
    /// The writer that answered the start-up handshake: the only one whose commands apply.
    controller: Option<ros2_client::Gid>,
    /// Other writers seen on the command topic (each said once).
    strangers: Vec<ros2_client::Gid>,
    /// Realtime mode: never wait; apply the newest command received (zero-order hold).
    realtime: bool,
    /// Sample number of `last`.
    last_seq: u64,
    /// Send times of the recent samples [ns of the system clock, as DDS stamps], by `seq % SENT`.
    sent: [(u64, i64); SENT],
    stats: LoopStats,
    loop_delay: Option<Publisher<Float64>>,
    /// The run's bag when the recorder is in this process: each sample as published, each
    /// command as received (once per seq), each loop delay.
    bag: Option<SharedBag>,
    /// The loop's place among the plant's loops (its topics in the bag).
    loop_ix: usize,
    last_recorded_command: Option<u64>,
    /// The loop's topic namespace (`/dfig/rsc`).
    loop_namespace: String,
}

const SENT: usize = 256;

impl LockstepLink {
    /// A link over a publisher of errors and a subscription to commands.
    pub fn new(errors: Publisher<ErrorSignals>, commands: Subscription<VoltageCommand>) -> Self {
        Self {
            errors,
            commands,
            timeout: Duration::from_secs(1),
            fallback: Fallback::Hold,
            startup_timeout: Duration::from_secs(60),
            resend: Duration::from_millis(200),
            last: Dq::default(),
            fallen_back: false,
            events: Default::default(),
            controller: None,
            strangers: Vec::new(),
            realtime: false,
            last_seq: 0,
            sent: [(u64::MAX, 0); SENT],
            stats: LoopStats::default(),
            loop_delay: None,
            bag: None,
            loop_ix: 0,
            last_recorded_command: None,
            loop_namespace: "LOOP".into(),
        }
    }

    /// The loop's topic namespace (`/dfig/rsc`), for the messages that name its topics.
    pub fn named(mut self, namespace: &str) -> Self {
        self.loop_namespace = namespace.to_string();
        self
    }

    /// Write the messages of the plant's loop `loop_ix` into `bag` as a recorder of them would
    /// (intra-process).
    pub fn recording(mut self, bag: SharedBag, loop_ix: usize) -> Self {
        self.bag = Some(bag);
        self.loop_ix = loop_ix;
        self
    }

    fn record_sample(&self, msg: &ErrorSignals) {
        if let Some(bag) = &self.bag {
            bag.with(|b| b.write(RunTopic::Error(self.loop_ix), log_time_ns(msg.header.stamp), msg));
        }
    }

    fn record_command(&mut self, c: &VoltageCommand) {
        if let Some(bag) = &self.bag {
            if first_of_seq(&mut self.last_recorded_command, c.seq) {
                bag.with(|b| b.write(RunTopic::Command(self.loop_ix), log_time_ns(c.header.stamp), c));
            }
        }
    }

    /// Realtime mode: samples are published without waiting, the newest command received is
    /// applied (zero-order hold), and each measured loop delay is published on `loop_delay` [s].
    pub fn realtime(mut self, loop_delay: Publisher<Float64>) -> Self {
        self.realtime = true;
        self.loop_delay = Some(loop_delay);
        self
    }

    /// The loop-delay statistics (realtime mode).
    pub fn stats(&self) -> &LoopStats {
        &self.stats
    }

    /// True for a command of the controller that answered the start-up handshake (the first
    /// answer to sample 0 names it). Another writer's commands are dropped, and the first of
    /// each is recorded as an event: two controllers answering one plant would mix their loops.
    fn is_our_controllers(&mut self, c: &VoltageCommand, info: &ros2_client::MessageInfo) -> bool {
        let writer = info.publisher_gid();
        match self.controller {
            None if c.seq == 0 => {
                self.controller = Some(writer);
                true
            }
            None => false,
            Some(ours) if ours == writer => true,
            Some(_) => {
                if !self.strangers.contains(&writer) {
                    self.strangers.push(writer);
                    self.events.push_back(format!(
                        "a second writer on {}/command ({writer:?}) ignored: the plant takes commands only from the controller that answered its start-up handshake",
                        self.loop_namespace
                    ));
                }
                false
            }
        }
    }

    /// Realtime: take what has arrived, publish sample `seq`, hold the newest command.
    fn publish_and_hold(&mut self, msg: ErrorSignals) -> Result<Dq, SimError> {
        let seq = msg.seq;
        self.take_commands().map_err(|message| SimError::Link { time_s: msg.header.stamp.as_secs(), message })?;
        if self.last_seq + 1 < seq && seq > 1 {
            self.stats.missed += 1;
        }
        self.stats.samples += 1;
        self.sent[seq as usize % SENT] = (seq, system_ns());
        // A slow controller must not stop a realtime plant: a full queue only loses this sample.
        let _ = self.errors.publish(msg);
        Ok(self.last)
    }

    /// Realtime: take every command that has arrived, timing each against its sample.
    fn take_commands(&mut self) -> Result<(), String> {
        while let Some((c, info)) = self.commands.take().map_err(|e| format!("take: {e:?}"))? {
            if !self.is_our_controllers(&c, &info) {
                continue;
            }
            let (sent_seq, at_ns) = self.sent[c.seq as usize % SENT];
            if sent_seq == c.seq {
                // RustDDS stamps each sample on reception: the delay does not include our polling.
                let received_ns = info.received_timestamp().map_or_else(system_ns, |t| t.to_nanos());
                let delay = (received_ns - at_ns) as f64 * 1e-9;
                self.stats.delays_s.push(delay);
                if let Some(p) = &self.loop_delay {
                    let _ = p.publish(Float64 { data: delay });
                }
                if let Some(bag) = &self.bag {
                    bag.with(|b| b.write_now(RunTopic::LoopDelay(self.loop_ix), &Float64 { data: delay }));
                }
            }
            self.record_command(&c);
            if c.seq > self.last_seq {
                self.last_seq = c.seq;
                self.last = Dq { d: c.d, q: c.q };
            }
        }
        Ok(())
    }

    /// With this timeout and fallback.
    pub fn with_fallback(mut self, timeout: Duration, fallback: Fallback) -> Self {
        self.timeout = timeout;
        self.fallback = fallback;
        self
    }

    fn fall_back(&mut self, seq: u64, t_s: f64, publish_error: Option<String>) -> Result<Dq, SimError> {
        let mut why = format!("no VoltageCommand for sample {seq} within {:?}", self.timeout);
        if let Some(e) = publish_error {
            why += &format!("; the sample could not be published: {e}");
        }
        self.fallen_back = true;
        let (command, what) = match self.fallback {
            Fallback::Hold => (self.last, "holding the last command"),
            Fallback::Zero => (Dq::default(), "applying a zero command"),
            Fallback::Trip => return Err(SimError::Tripped { time_s: t_s, reason: format!("{why}: fallback trip") }),
        };
        self.events
            .push_back(format!("controller lost ({why}): fallback {}, {what} from now on", self.fallback.name()));
        self.last = command;
        Ok(command)
    }

    fn round_trip(&mut self, seq: u64, t_s: f64, d: f64, q: f64) -> Result<Dq, SimError> {
        let msg = ErrorSignals { header: Header { stamp: Time::from_secs(t_s), frame_id: String::new() }, seq, d, q };
        let err = |message: String| SimError::Link { time_s: t_s, message };
        self.record_sample(&msg);
        if self.realtime && seq > 0 {
            return self.publish_and_hold(msg);
        }
        let start = Instant::now();
        let mut sent = Instant::now();
        if self.fallen_back {
            // Nobody answers: a reliable writer may report its queue full, which no longer matters.
            let _ = self.errors.publish(msg);
            return Ok(self.last);
        }
        // A publish that fails (a slow reliable reader filled the writer's queue) is retried at
        // the resend interval like a lost sample; the fallback's record names a persistent failure.
        let mut publish_error = self.errors.publish(msg.clone()).err().map(|e| format!("{e:?}"));
        loop {
            match self.commands.take().map_err(|e| err(format!("take: {e:?}")))? {
                Some((c, info)) if !self.is_our_controllers(&c, &info) => continue,
                Some((c, _)) if c.seq == seq => {
                    self.record_command(&c);
                    self.last = Dq { d: c.d, q: c.q };
                    return Ok(self.last);
                }
                Some((c, _)) => {
                    // An answer to an earlier, re-sent sample.
                    self.record_command(&c);
                    continue;
                }
                None => {}
            }
            if seq == 0 && start.elapsed() > self.startup_timeout {
                return Err(err(format!(
                    "no controller answered the start-up handshake within {:?}. Is a controller node running on ROS_DOMAIN_ID {}, on this machine if ROS_AUTOMATIC_DISCOVERY_RANGE is LOCALHOST? Does it subscribe {ns}/error and publish {ns}/command reliable, volatile, keep-last (a best-effort publisher, such as rclpy's qos_profile_sensor_data, never reaches the plant's reliable reader)?",
                    self.startup_timeout,
                    crate::ros::domain_id_from_env(),
                    ns = self.loop_namespace
                )));
            }
            if seq > 0 && start.elapsed() > self.timeout {
                return self.fall_back(seq, t_s, publish_error);
            }
            if sent.elapsed() > self.resend || (publish_error.is_some() && sent.elapsed() > self.resend / 20) {
                publish_error = self.errors.publish(msg.clone()).err().map(|e| format!("{e:?}"));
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

    fn idle(&mut self) {
        if self.realtime {
            let _ = self.take_commands();
        }
    }

    fn take_event(&mut self) -> Option<String> {
        self.events.pop_front()
    }

    fn deadlines(&self) -> Option<(u64, u64)> {
        self.realtime.then_some((self.stats.missed, self.stats.samples))
    }
}

/// The system clock [ns since the Unix epoch]: the clock RustDDS stamps receptions with.
fn system_ns() -> i64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64)
}

/// The longest wait from an answer to the next sample after which the controller still polls
/// for the following one (yielding) rather than block on the reader. A lockstep plant sends
/// its next sample within the round trip (about 120 us at 10 kHz): polling answers it at once,
/// where a wake-up would add to every exchange. A realtime plant sends one a control period
/// apart (1 ms at 1 kHz): a thread that blocks between them is woken ahead of busy ones when a
/// sample arrives, where a polling one queues behind CPU-bound processes for their time slice
/// at every yield (on a loaded machine: loop delays of milliseconds, an unstable rotor-current
/// loop), and it leaves the cores to the plant and the DDS threads.
const POLLING_GAP: Duration = Duration::from_micros(300);
/// Longest block on the reader, so that `stop` is seen.
const BLOCK_AT_MOST: Duration = Duration::from_millis(10);

/// Serve a controller on the controller's end of the link until `stop`: answer each sample once,
/// and repeated samples from the cache. The controller is locked for each sample only, so its
/// parameters can change between samples (`ros2 param set`): the next sample uses them.
pub fn serve(
    controller: &Mutex<dyn Controller>,
    errors: &mut Subscription<ErrorSignals>,
    commands: &Publisher<VoltageCommand>,
    dt_s: f64,
    stop: &AtomicBool,
) -> Result<(), String> {
    let mut poll = Poll::new().map_err(|e| format!("a poll for the error samples: {e}"))?;
    poll.registry()
        .register(errors, Token(0), Interest::READABLE)
        .map_err(|e| format!("registering the error samples' reader: {e}"))?;
    let mut events = Events::with_capacity(4);
    let mut last: Option<VoltageCommand> = None;
    let (mut idle_since, mut poll_for) = (Instant::now(), POLLING_GAP);
    while !stop.load(Ordering::Relaxed) {
        let Some((e, _)) = errors.take().map_err(|e| format!("take: {e:?}"))? else {
            if idle_since.elapsed() < poll_for {
                std::thread::yield_now();
            } else {
                match poll.poll(&mut events, Some(BLOCK_AT_MOST)) {
                    Err(e) if e.kind() != std::io::ErrorKind::Interrupted => return Err(format!("poll: {e}")),
                    _ => {}
                }
            }
            continue;
        };
        poll_for = if idle_since.elapsed() <= POLLING_GAP { POLLING_GAP } else { Duration::ZERO };
        idle_since = Instant::now();
        let answer = match &last {
            Some(c) if c.seq == e.seq => c.clone(),
            Some(c) if c.seq > e.seq && e.seq != 0 => continue, // stale duplicate
            _ => {
                let mut controller = controller.lock().map_err(|_| "the controller lock is poisoned".to_string())?;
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
