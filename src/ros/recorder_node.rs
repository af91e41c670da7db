//! The `/recorder` node: subscribes to every topic of the run's plant
//! ([`super::record::run_topics`]; a DFIG run's unless told the plant) and writes what arrives
//! into a [`RunBag`]. It first waits until it has matched the publishers of the
//! run (plant, controller, scenario), then announces itself on `/recorder/ready`
//! (transient-local); a plant started with `recorder.wait` holds its first sample until then, so
//! the bag holds the whole run from the handshake on. In `t2grid run` the plant is in the same
//! process and writes what it publishes and receives into the bag itself ([`SharedBag`]); the
//! recorder then takes only the timeline, the wind-speed topic and the parameter events from DDS.

use super::msgs::{
    type_names, BatteryState, BreakerState, BusVoltages, Clock, DfigState, ErrorSignals, Float64, PvState, StringMsg,
    VoltageCommand,
};
use super::record::{first_of_seq, log_time_ns, run_topics, RunBag, RunTopic, SharedBag};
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
    /// The units' inputs (`/dfig/wind_speed`, `/pv/irradiance`) the plant has.
    inputs: Vec<(RunTopic, Subscription<Float64>)>,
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
    dfig_state: Option<Subscription<DfigState>>,
    pv_state: Option<Subscription<PvState>>,
    battery_state: Option<Subscription<BatteryState>>,
    loops: Vec<LoopSubscriptions>,
    grid_buses: Subscription<BusVoltages>,
}

/// What the plant and a controller publish on one loop.
struct LoopSubscriptions {
    /// The loop's place among the plant's loops.
    ix: usize,
    error: Subscription<ErrorSignals>,
    command: Subscription<VoltageCommand>,
    loop_delay: Subscription<Float64>,
    /// The last error and command seq written.
    last_seq: [Option<u64>; 2],
}

/// A run's topics, `(topic, name, type)`.
type Topics = [(RunTopic, String, (&'static str, &'static str))];

fn subscribe<M: DeserializeOwned + 'static>(
    node: &mut Node,
    topics: &Topics,
    t: RunTopic,
) -> Result<Option<Subscription<M>>, String> {
    let Some((_, name, ty)) = topics.iter().find(|(topic, _, _)| *topic == t) else { return Ok(None) };
    let (ns, base) =
        name.rsplit_once('/').map(|(a, b)| (if a.is_empty() { "/" } else { a }, b)).unwrap_or(("/", name.as_str()));
    // Deep reader queues: the recorder must not lose a 10 kHz loop while it writes.
    let latched = matches!(t, RunTopic::Timeline | RunTopic::Breakers);
    let qos = if latched { latched_qos() } else { telemetry_qos().history(History::KeepLast { depth: 10_000 }) };
    let tp = topic(node, ns, base, *ty, &qos)?;
    node.create_subscription(&tp, Some(qos)).map(Some).map_err(|e| format!("subscribing to {name}: {e:?}"))
}

/// [`subscribe`] to a topic every run has.
fn subscribe_always<M: DeserializeOwned + 'static>(
    node: &mut Node,
    topics: &Topics,
    t: RunTopic,
) -> Result<Subscription<M>, String> {
    subscribe(node, topics, t)?.ok_or_else(|| format!("{t:?} is not a topic of this run"))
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
    fn new(n: &mut Node, topics: &Topics) -> Result<Self, String> {
        Ok(Self {
            clock: subscribe_always(n, topics, RunTopic::Clock)?,
            breakers: subscribe_always(n, topics, RunTopic::Breakers)?,
            dfig_state: subscribe(n, topics, RunTopic::DfigState)?,
            pv_state: subscribe(n, topics, RunTopic::PvState)?,
            battery_state: subscribe(n, topics, RunTopic::BatteryState)?,
            loops: topics
                .iter()
                .filter_map(|(t, _, _)| match t {
                    RunTopic::Error(ix) => Some(*ix),
                    _ => None,
                })
                .map(|ix| {
                    Ok(LoopSubscriptions {
                        ix,
                        error: subscribe_always(n, topics, RunTopic::Error(ix))?,
                        command: subscribe_always(n, topics, RunTopic::Command(ix))?,
                        loop_delay: subscribe_always(n, topics, RunTopic::LoopDelay(ix))?,
                        last_seq: [None; 2],
                    })
                })
                .collect::<Result<_, String>>()?,
            grid_buses: subscribe_always(n, topics, RunTopic::GridBuses)?,
        })
    }

    /// Take and write everything that has arrived; the number of messages.
    fn poll(&mut self, bag: &mut RunBag) -> usize {
        let mut n = take(&self.clock, |m| bag.write(RunTopic::Clock, log_time_ns(m.clock), &m));
        n += take(&self.breakers, |m| bag.write(RunTopic::Breakers, log_time_ns(m.header.stamp), &m));
        if let Some(s) = &self.dfig_state {
            n += take(s, |m| bag.write(RunTopic::DfigState, log_time_ns(m.header.stamp), &m));
        }
        if let Some(s) = &self.pv_state {
            n += take(s, |m| bag.write(RunTopic::PvState, log_time_ns(m.header.stamp), &m));
        }
        if let Some(s) = &self.battery_state {
            n += take(s, |m| bag.write(RunTopic::BatteryState, log_time_ns(m.header.stamp), &m));
        }
        for l in &mut self.loops {
            let [last_e, last_c] = &mut l.last_seq;
            n += take(&l.error, |m| {
                if first_of_seq(last_e, m.seq) {
                    bag.write(RunTopic::Error(l.ix), log_time_ns(m.header.stamp), &m);
                }
            });
            n += take(&l.command, |m| {
                if first_of_seq(last_c, m.seq) {
                    bag.write(RunTopic::Command(l.ix), log_time_ns(m.header.stamp), &m);
                }
            });
            n += take(&l.loop_delay, |m| bag.write_now(RunTopic::LoopDelay(l.ix), &m));
        }
        n += take(&self.grid_buses, |m| bag.write(RunTopic::GridBuses, log_time_ns(m.header.stamp), &m));
        n
    }
}

impl RecorderNode {
    /// `/recorder` on `ctx`, writing every topic of a run of `units` and loops `loops` that
    /// arrives over DDS into the new bag directory `dir`.
    pub fn new(ctx: &Context, dir: &Path, units: &[&str], loops: &[&str]) -> Result<Self, RosError> {
        let bag = RunBag::create(dir, units, loops)
            .map_err(|e| RosError { domain_id: ctx.domain_id(), message: e.to_string() })?;
        Self::build(ctx, SharedBag::new(bag), false, &run_topics(units, loops))
    }

    /// `/recorder` on `ctx` for a plant of `units` and loops `loops` in this process, which
    /// writes its own and the controllers' messages into `bag` itself: over DDS it records the
    /// timeline, the units' input topics and the parameter events.
    pub fn in_process(ctx: &Context, bag: SharedBag, units: &[&str], loops: &[&str]) -> Result<Self, RosError> {
        Self::build(ctx, bag, true, &run_topics(units, loops))
    }

    fn build(ctx: &Context, bag: SharedBag, plant_in_process: bool, topics: &Topics) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let name = super::naming::node_name("recorder").map_err(err)?;
        let mut node = ctx.new_node(name, Default::default()).map_err(|e| err(format!("creating /recorder: {e:?}")))?;
        let n = &mut node;
        let mut inputs = Vec::new();
        for t in [RunTopic::WindSpeed, RunTopic::Irradiance] {
            if let Some(s) = subscribe(n, topics, t).map_err(err)? {
                inputs.push((t, s));
            }
        }
        let mut r = Self {
            timeline: subscribe_always(n, topics, RunTopic::Timeline).map_err(err)?,
            inputs,
            parameter_events: subscribe_always(n, topics, RunTopic::ParameterEvents).map_err(err)?,
            run: if plant_in_process { None } else { Some(RunSubscriptions::new(n, topics).map_err(err)?) },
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
            let mut counts = vec![("the timeline", self.timeline.get_publisher_count(node))];
            if let Some(run) = &self.run {
                counts.push(("/clock", run.clock.get_publisher_count(node)));
                for l in &run.loops {
                    counts.push(("a loop's errors", l.error.get_publisher_count(node)));
                    counts.push(("a loop's commands", l.command.get_publisher_count(node)));
                }
                let states = [
                    run.dfig_state.as_ref().map(|s| ("/dfig/state", s.get_publisher_count(node))),
                    run.pv_state.as_ref().map(|s| ("/pv/state", s.get_publisher_count(node))),
                    run.battery_state.as_ref().map(|s| ("/battery/state", s.get_publisher_count(node))),
                ];
                counts.extend(states.into_iter().flatten());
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
        let (timeline, inputs, events, run, end_s) =
            (&self.timeline, &self.inputs, &self.parameter_events, &mut self.run, &mut self.end_s);
        self.bag
            .with(|bag| {
                let mut n = take(timeline, |m| {
                    *end_s =
                        Scenario::from_yaml_str(&m.data, Path::new("/scenario/timeline")).ok().map(|s| s.duration_s);
                    bag.write(RunTopic::Timeline, 0, &m)
                });
                n += run.as_mut().map_or(0, |r| r.poll(bag));
                for (t, s) in inputs {
                    n += take(s, |m| bag.write_now(*t, &m));
                }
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
