//! The `/recorder` node: subscribes to every run topic ([`super::record::TOPICS`]) and writes
//! what arrives into a [`RunBag`]. It first waits until it has matched the publishers of the
//! run (plant, controller, scenario), then announces itself on `/recorder/ready`
//! (transient-local); a plant started with `recorder.wait` holds its first sample until then, so
//! the bag holds the whole run from the handshake on.

use super::msgs::{
    type_names, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Float64, StringMsg, VoltageCommand,
};
use super::record::{log_time_ns, RunBag, RunTopic, TOPICS};
use super::topics::{latched_qos, telemetry_qos, topic, wait_for_latched_string};
use super::{spin, RosError};
use crate::bag::{BagError, Metadata};
use crate::scenario::Scenario;
use ros2_client::dds::{Context, Node, Publisher, Subscription};
use ros2_client::parameters::raw::ParameterEvent;
use ros2_client::qos::History;
use ros2_client::NodeName;
use serde::de::DeserializeOwned;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where the recorder says it is ready (std_msgs/String: the bag directory).
pub const READY: (&str, &str) = ("/recorder", "ready");

/// The `/recorder` node.
pub struct RecorderNode {
    bag: RunBag,
    timeline: Subscription<StringMsg>,
    clock: Subscription<Clock>,
    breakers: Subscription<BreakerState>,
    state: Subscription<DfigState>,
    error: Subscription<ErrorSignals>,
    command: Subscription<VoltageCommand>,
    loop_delay: Subscription<Float64>,
    wind: Subscription<Float64>,
    parameter_events: Subscription<ParameterEvent>,
    grid_buses: Subscription<BusVoltages>,
    ready: Publisher<StringMsg>,
    last_seq: [Option<u64>; 2],
    /// The run's end [s], once the timeline has arrived, and the last /clock [s].
    end_s: Option<f64>,
    clock_s: f64,
    node: Node,
}

fn subscribe<M: DeserializeOwned + 'static>(node: &mut Node, t: RunTopic) -> Result<Subscription<M>, String> {
    let (name, ty) = TOPICS[t as usize];
    let (ns, base) = name.rsplit_once('/').map(|(a, b)| (if a.is_empty() { "/" } else { a }, b)).unwrap_or(("/", name));
    // Deep reader queues: the recorder must not lose a 10 kHz loop while it writes.
    let latched = matches!(t, RunTopic::Timeline | RunTopic::Breakers);
    let qos = if latched { latched_qos() } else { telemetry_qos().history(History::KeepLast { depth: 10_000 }) };
    let tp = topic(node, ns, base, ty, &qos)?;
    node.create_subscription(&tp, Some(qos)).map_err(|e| format!("subscribing to {name}: {e:?}"))
}

fn take<M>(sub: &Subscription<M>, mut f: impl FnMut(M)) -> usize
where
    M: DeserializeOwned + 'static,
{
    let mut n = 0;
    while let Ok(Some((m, _))) = sub.take() {
        f(m);
        n += 1;
    }
    n
}

impl RecorderNode {
    /// `/recorder` on `ctx`, writing into the new bag directory `dir`.
    pub fn new(ctx: &Context, dir: &Path) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let bag = RunBag::create(dir).map_err(|e| err(e.to_string()))?;
        let name = NodeName::new("/", "recorder").map_err(|e| err(format!("{e:?}")))?;
        let mut node = ctx.new_node(name, Default::default()).map_err(|e| err(format!("creating /recorder: {e:?}")))?;
        let n = &mut node;
        let mut r = Self {
            timeline: subscribe(n, RunTopic::Timeline).map_err(err)?,
            clock: subscribe(n, RunTopic::Clock).map_err(err)?,
            breakers: subscribe(n, RunTopic::Breakers).map_err(err)?,
            state: subscribe(n, RunTopic::DfigState).map_err(err)?,
            error: subscribe(n, RunTopic::Error).map_err(err)?,
            command: subscribe(n, RunTopic::Command).map_err(err)?,
            loop_delay: subscribe(n, RunTopic::LoopDelay).map_err(err)?,
            wind: subscribe(n, RunTopic::WindSpeed).map_err(err)?,
            parameter_events: subscribe(n, RunTopic::ParameterEvents).map_err(err)?,
            grid_buses: subscribe(n, RunTopic::GridBuses).map_err(err)?,
            ready: {
                let t = topic(n, READY.0, READY.1, type_names::STRING, &latched_qos()).map_err(err)?;
                n.create_publisher(&t, None).map_err(|e| err(format!("/recorder/ready: {e:?}")))?
            },
            bag,
            last_seq: [None; 2],
            end_s: None,
            clock_s: 0.0,
            node,
        };
        spin::start(&mut r.node).map_err(err)?;
        Ok(r)
    }

    /// Wait until the publishers of the run are matched (at most `timeout`), then announce
    /// `/recorder/ready`.
    pub fn wait_ready(&mut self, timeout: Duration, stop: &AtomicBool) -> Result<(), String> {
        let start = Instant::now();
        loop {
            let node = &self.node;
            let counts = [
                ("/scenario/timeline", self.timeline.get_publisher_count(node)),
                ("/clock", self.clock.get_publisher_count(node)),
                ("/dfig/state", self.state.get_publisher_count(node)),
                ("/dfig/rsc/error", self.error.get_publisher_count(node)),
                ("/dfig/rsc/command", self.command.get_publisher_count(node)),
            ];
            if counts.iter().all(|(_, n)| *n > 0) {
                break;
            }
            if start.elapsed() > timeout || stop.load(Ordering::Relaxed) {
                let missing: Vec<&str> = counts.iter().filter(|(_, n)| *n == 0).map(|(t, _)| *t).collect();
                return Err(format!("no publisher of {} within {timeout:?}", missing.join(", ")));
            }
            self.poll();
            std::thread::sleep(Duration::from_millis(5));
        }
        // Our readers see the writers; give the writers a moment to see our readers (../ROS2.md).
        let settle = Instant::now();
        while settle.elapsed() < Duration::from_millis(300) {
            self.poll();
            std::thread::sleep(Duration::from_millis(2));
        }
        let dir = self.bag.dir().display().to_string();
        self.ready.publish(StringMsg { data: dir }).map_err(|e| format!("/recorder/ready: {e:?}"))
    }

    /// Take and write everything that has arrived; the number of messages.
    pub fn poll(&mut self) -> usize {
        let bag = &mut self.bag;
        let (end_s, clock_s) = (&mut self.end_s, &mut self.clock_s);
        let mut n = take(&self.timeline, |m| {
            *end_s = Scenario::from_yaml_str(&m.data, Path::new("/scenario/timeline")).ok().map(|s| s.duration_s);
            bag.write(RunTopic::Timeline, 0, &m)
        });
        n += take(&self.clock, |m| {
            *clock_s = m.clock.as_secs();
            bag.write(RunTopic::Clock, log_time_ns(m.clock), &m)
        });
        n += take(&self.breakers, |m| bag.write(RunTopic::Breakers, log_time_ns(m.header.stamp), &m));
        n += take(&self.state, |m| bag.write(RunTopic::DfigState, log_time_ns(m.header.stamp), &m));
        // The plant re-sends an unanswered sample and the controller answers repeats again:
        // each seq is recorded once, as the in-process path does.
        let [last_e, last_c] = &mut self.last_seq;
        n += take(&self.error, |m| {
            if last_e.is_none_or(|l| m.seq > l) {
                *last_e = Some(m.seq);
                bag.write(RunTopic::Error, log_time_ns(m.header.stamp), &m);
            }
        });
        n += take(&self.command, |m| {
            if last_c.is_none_or(|l| m.seq > l) {
                *last_c = Some(m.seq);
                bag.write(RunTopic::Command, log_time_ns(m.header.stamp), &m);
            }
        });
        n += take(&self.loop_delay, |m| bag.write_now(RunTopic::LoopDelay, &m));
        n += take(&self.wind, |m| bag.write_now(RunTopic::WindSpeed, &m));
        n += take(&self.parameter_events, |m| bag.write_now(RunTopic::ParameterEvents, &m));
        n += take(&self.grid_buses, |m| bag.write(RunTopic::GridBuses, log_time_ns(m.header.stamp), &m));
        n
    }

    /// Record until the run's /clock reaches the end of its timeline (or `stop`), then until
    /// nothing has arrived for 300 ms; close the bag.
    pub fn record(mut self, stop: &AtomicBool) -> Result<Metadata, BagError> {
        while !stop.load(Ordering::Relaxed) && !self.end_s.is_some_and(|end| self.clock_s >= end - 1e-6) {
            if self.poll() == 0 {
                std::thread::sleep(Duration::from_micros(200));
            }
        }
        let mut quiet = Instant::now();
        while quiet.elapsed() < Duration::from_millis(300) {
            if self.poll() > 0 {
                quiet = Instant::now();
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        self.bag.finish()
    }
}

/// The plant's side: wait up to `timeout` for a recorder's `/recorder/ready`.
pub fn wait_for_recorder(node: &mut Node, timeout: Duration) -> Result<String, String> {
    wait_for_latched_string(node, READY, timeout)?
        .ok_or_else(|| format!("no /recorder announced itself on /recorder/ready within {timeout:?}"))
}
