//! The `/recorder` node: subscribes to every run topic ([`super::record::TOPICS`]) and writes
//! what arrives into a [`RunBag`]. It first waits until it has matched the publishers of the
//! run (plant, controller, scenario), then announces itself on `/recorder/ready`
//! (transient-local); a plant started with `recorder.wait` holds its first sample until then, so
//! the bag holds the whole run from the handshake on. In `t2grid run` the plant is in the same
//! process and writes what it publishes and receives into the bag itself ([`SharedBag`]); the
//! recorder then takes only the timeline, the wind-speed topic and the parameter events from DDS.

use super::msgs::{
    type_names, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Float64, StringMsg, VoltageCommand,
};
use super::record::{first_of_seq, log_time_ns, RunBag, RunTopic, SharedBag, TOPICS};
use super::scenario_node::PLANT_SILENCE;
use super::topics::{latched_qos, telemetry_qos, topic, wait_for_latched_string};
use super::{spin, RosError};
use crate::bag::{BagError, Metadata};
use crate::scenario::Scenario;
use ros2_client::dds::{Context, Node, Publisher, Subscription};
use ros2_client::parameters::raw::ParameterEvent;
use ros2_client::qos::History;
use serde::de::DeserializeOwned;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where the recorder says it is ready (std_msgs/String: the bag directory).
pub const READY: (&str, &str) = ("/recorder", "ready");

/// The `/recorder` node.
pub struct RecorderNode {
    bag: SharedBag,
    timeline: Subscription<StringMsg>,
    wind: Subscription<Float64>,
    parameter_events: Subscription<ParameterEvent>,
    /// The plant's and controller's topics over DDS; `None` when they are delivered in process.
    run: Option<RunSubscriptions>,
    ready: Publisher<StringMsg>,
    /// The run's end [s], once the timeline has arrived.
    end_s: Option<f64>,
    node: Node,
}

/// What the plant and the controller publish.
struct RunSubscriptions {
    clock: Subscription<Clock>,
    breakers: Subscription<BreakerState>,
    state: Subscription<DfigState>,
    error: Subscription<ErrorSignals>,
    command: Subscription<VoltageCommand>,
    loop_delay: Subscription<Float64>,
    grid_buses: Subscription<BusVoltages>,
    last_seq: [Option<u64>; 2],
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

impl RunSubscriptions {
    fn new(n: &mut Node) -> Result<Self, String> {
        Ok(Self {
            clock: subscribe(n, RunTopic::Clock)?,
            breakers: subscribe(n, RunTopic::Breakers)?,
            state: subscribe(n, RunTopic::DfigState)?,
            error: subscribe(n, RunTopic::Error)?,
            command: subscribe(n, RunTopic::Command)?,
            loop_delay: subscribe(n, RunTopic::LoopDelay)?,
            grid_buses: subscribe(n, RunTopic::GridBuses)?,
            last_seq: [None; 2],
        })
    }

    /// Take and write everything that has arrived; the number of messages.
    fn poll(&mut self, bag: &mut RunBag) -> usize {
        let mut n = take(&self.clock, |m| bag.write(RunTopic::Clock, log_time_ns(m.clock), &m));
        n += take(&self.breakers, |m| bag.write(RunTopic::Breakers, log_time_ns(m.header.stamp), &m));
        n += take(&self.state, |m| bag.write(RunTopic::DfigState, log_time_ns(m.header.stamp), &m));
        let [last_e, last_c] = &mut self.last_seq;
        n += take(&self.error, |m| {
            if first_of_seq(last_e, m.seq) {
                bag.write(RunTopic::Error, log_time_ns(m.header.stamp), &m);
            }
        });
        n += take(&self.command, |m| {
            if first_of_seq(last_c, m.seq) {
                bag.write(RunTopic::Command, log_time_ns(m.header.stamp), &m);
            }
        });
        n += take(&self.loop_delay, |m| bag.write_now(RunTopic::LoopDelay, &m));
        n += take(&self.grid_buses, |m| bag.write(RunTopic::GridBuses, log_time_ns(m.header.stamp), &m));
        n
    }
}

impl RecorderNode {
    /// `/recorder` on `ctx`, writing every run topic that arrives over DDS into the new bag
    /// directory `dir`.
    pub fn new(ctx: &Context, dir: &Path) -> Result<Self, RosError> {
        let bag = RunBag::create(dir, &["dfig"], "dfig/rsc")
            .map_err(|e| RosError { domain_id: ctx.domain_id(), message: e.to_string() })?;
        Self::build(ctx, SharedBag::new(bag), false)
    }

    /// `/recorder` on `ctx` for a plant in this process, which writes its own and the
    /// controller's messages into `bag` itself: over DDS it records the timeline, the wind-speed
    /// topic and the parameter events.
    pub fn in_process(ctx: &Context, bag: SharedBag) -> Result<Self, RosError> {
        Self::build(ctx, bag, true)
    }

    fn build(ctx: &Context, bag: SharedBag, plant_in_process: bool) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let name = super::naming::node_name("recorder").map_err(err)?;
        let mut node = ctx.new_node(name, Default::default()).map_err(|e| err(format!("creating /recorder: {e:?}")))?;
        let n = &mut node;
        let mut r = Self {
            timeline: subscribe(n, RunTopic::Timeline).map_err(err)?,
            wind: subscribe(n, RunTopic::WindSpeed).map_err(err)?,
            parameter_events: subscribe(n, RunTopic::ParameterEvents).map_err(err)?,
            run: if plant_in_process { None } else { Some(RunSubscriptions::new(n).map_err(err)?) },
            ready: {
                let t = topic(n, READY.0, READY.1, type_names::STRING, &latched_qos()).map_err(err)?;
                n.create_publisher(&t, None).map_err(|e| err(format!("/recorder/ready: {e:?}")))?
            },
            bag,
            end_s: None,
            node,
        };
        spin::start(ctx, &mut r.node).map_err(err)?;
        Ok(r)
    }

    /// Wait until the publishers of the run are matched (at most `timeout`), then announce
    /// `/recorder/ready`.
    pub fn wait_ready(&mut self, timeout: Duration, stop: &AtomicBool) -> Result<(), String> {
        let start = Instant::now();
        loop {
            let node = &self.node;
            let mut counts = vec![("/scenario/timeline", self.timeline.get_publisher_count(node))];
            if let Some(run) = &self.run {
                counts.extend([
                    ("/clock", run.clock.get_publisher_count(node)),
                    ("/dfig/state", run.state.get_publisher_count(node)),
                    ("/dfig/rsc/error", run.error.get_publisher_count(node)),
                    ("/dfig/rsc/command", run.command.get_publisher_count(node)),
                ]);
            }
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
        let dir = self.bag.with(|b| b.dir().display().to_string()).unwrap_or_default();
        self.ready.publish(StringMsg { data: dir }).map_err(|e| format!("/recorder/ready: {e:?}"))
    }

    /// Take and write everything that has arrived; the number of messages.
    pub fn poll(&mut self) -> usize {
        let (timeline, wind, events, run, end_s) =
            (&self.timeline, &self.wind, &self.parameter_events, &mut self.run, &mut self.end_s);
        self.bag
            .with(|bag| {
                let mut n = take(timeline, |m| {
                    *end_s =
                        Scenario::from_yaml_str(&m.data, Path::new("/scenario/timeline")).ok().map(|s| s.duration_s);
                    bag.write(RunTopic::Timeline, 0, &m)
                });
                n += run.as_mut().map_or(0, |r| r.poll(bag));
                n += take(wind, |m| bag.write_now(RunTopic::WindSpeed, &m));
                n + take(events, |m| bag.write_now(RunTopic::ParameterEvents, &m))
            })
            .unwrap_or(0)
    }

    /// Record until the run's /clock reaches the end of its timeline (or `stop`), then until
    /// nothing has arrived for 300 ms; close the bag.
    pub fn record(mut self, stop: &AtomicBool) -> Result<Recorded, BagError> {
        let clock_s = |r: &Self| r.bag.with(|b| b.clock_s()).unwrap_or(0.0);
        // Over DDS the 10 kHz loop arrives here; in process only occasional messages do, and
        // waking less often leaves the cores to the loop.
        let idle = if self.run.is_some() { Duration::from_micros(200) } else { Duration::from_millis(5) };
        let (mut last_clock, mut clock_moved) = (clock_s(&self), Instant::now());
        let mut plant_silent = None;
        while !stop.load(Ordering::Relaxed) {
            let now = clock_s(&self);
            if self.end_s.is_some_and(|end| now >= end - 1e-6) {
                break;
            }
            if self.poll() == 0 {
                std::thread::sleep(idle);
            }
            // Out of process, a plant whose /clock stopped has ended or failed: close the bag.
            if now != last_clock {
                (last_clock, clock_moved) = (now, Instant::now());
            } else if self.run.is_some() && now > 0.0 && clock_moved.elapsed() > PLANT_SILENCE {
                plant_silent = Some(now);
                break;
            }
        }
        let mut quiet = Instant::now();
        while quiet.elapsed() < Duration::from_millis(300) {
            if self.poll() > 0 {
                quiet = Instant::now();
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(Recorded { metadata: self.bag.finish()?, plant_silent_at_s: plant_silent })
    }
}

/// What [`RecorderNode::record`] wrote.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// The bag's metadata.
    pub metadata: Metadata,
    /// The plant's last /clock time [s] when its /clock fell silent before the run's end (the
    /// plant ended or failed), `None` when the run ended or the recorder was stopped.
    pub plant_silent_at_s: Option<f64>,
}

/// The plant's side: wait up to `timeout` for a recorder's `/recorder/ready`.
pub fn wait_for_recorder(node: &mut Node, timeout: Duration) -> Result<String, String> {
    wait_for_latched_string(node, READY, timeout)?
        .ok_or_else(|| format!("no /recorder announced itself on /recorder/ready within {timeout:?}"))
}
