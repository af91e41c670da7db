//! The `/scenario` node: owns what happens in a run. It publishes the scenario file's text on
//! `/scenario/timeline` (std_msgs/String, transient-local, so a plant that starts later still
//! gets it), follows the plant's `/clock`, logs each event to /rosout as the run passes it, and
//! ends when the run has reached the scenario's duration.
//!
//! The plant applies the timed events itself, at the exact network step: that keeps a run over
//! DDS identical to the in-process one, whichever process the scenario node runs in.

use super::msgs::{type_names, Clock, StringMsg};
use super::topics::{latched_qos, telemetry_qos, topic, wait_for_latched_string};
use super::{spin, RosError};
use crate::params::{ParamMap, ParamValue};
use crate::scenario::Scenario;
use ros2_client::dds::{Context, Node, NodeLoggingHandle, Publisher, Subscription};
use ros2_client::log::LogLevel;
use ros2_client::rosout;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Where the plant finds the scenario.
pub const TIMELINE: (&str, &str) = ("/scenario", "timeline");

/// The `/scenario` node.
pub struct ScenarioNode {
    scenario: Scenario,
    text: String,
    timeline: Publisher<StringMsg>,
    clock: Subscription<Clock>,
    logger: NodeLoggingHandle,
    _node: Node,
}

impl ScenarioNode {
    /// `/scenario` on `ctx` for `scenario`, whose file text is `text`.
    pub fn new(ctx: &Context, scenario: Scenario, text: String) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let mut params = ParamMap::default();
        params.set("scenario", ParamValue::String(scenario.name.clone()));
        params.set("system", ParamValue::String(scenario.system.clone()));
        params.set("duration_s", ParamValue::Double(scenario.duration_s));
        let fixed = params.clone();
        let options = super::params::declare(
            &params,
            Box::new(move |name, value| {
                if fixed.get(name) == Some(&value) {
                    Ok(())
                } else {
                    Err(format!("{name} is fixed by the scenario file; start /scenario with another file"))
                }
            }),
        );
        let name = super::naming::node_name("scenario").map_err(err)?;
        let mut node = ctx.new_node(name, options).map_err(|e| err(format!("creating /scenario: {e:?}")))?;
        let t = topic(&mut node, TIMELINE.0, TIMELINE.1, type_names::STRING, &latched_qos()).map_err(err)?;
        let timeline = node.create_publisher(&t, None).map_err(|e| err(format!("/scenario/timeline: {e:?}")))?;
        let c = topic(&mut node, "/", "clock", type_names::CLOCK, &telemetry_qos()).map_err(err)?;
        let clock = node.create_subscription(&c, None).map_err(|e| err(format!("/clock: {e:?}")))?;
        let logger = node.logging_handle();
        spin::start(ctx, &mut node).map_err(err)?;
        Ok(Self { scenario, text, timeline, clock, logger, _node: node })
    }

    /// Publish the timeline, then follow the run until it reaches the scenario's duration or
    /// `stop` is set. A plant whose /clock falls silent for [`PLANT_SILENCE`] after it started
    /// has ended or failed: the error says when.
    pub fn conduct(&self, stop: &AtomicBool) -> Result<(), String> {
        self.timeline.publish(StringMsg { data: self.text.clone() }).map_err(|e| format!("publish: {e:?}"))?;
        rosout!(self.logger, LogLevel::Info, "scenario {}: {}", self.scenario.name, self.scenario.description);
        let mut next = 0;
        let events = &self.scenario.events;
        let mut heard: Option<(f64, Instant)> = None;
        while !stop.load(Ordering::Relaxed) {
            let mut t_s = None;
            while let Ok(Some((c, _))) = self.clock.take() {
                t_s = Some(c.clock.as_secs());
            }
            let Some(t) = t_s else {
                if let Some((t, at)) = heard.filter(|(_, at)| at.elapsed() > PLANT_SILENCE) {
                    let what = format!(
                        "the plant's /clock stopped at t = {t} s ({:.0} s ago): the plant ended or failed before the scenario's {} s",
                        at.elapsed().as_secs_f64(),
                        self.scenario.duration_s
                    );
                    rosout!(self.logger, LogLevel::Error, "{what}");
                    return Err(what);
                }
                std::thread::sleep(Duration::from_millis(1));
                continue;
            };
            heard = Some((t, Instant::now()));
            while next < events.len() && events[next].at_s <= t {
                rosout!(self.logger, LogLevel::Info, "t = {} s: {}", events[next].at_s, events[next].action);
                next += 1;
            }
            if t >= self.scenario.duration_s - 1e-6 {
                rosout!(self.logger, LogLevel::Info, "scenario {} done at t = {t} s", self.scenario.name);
                return Ok(());
            }
        }
        Ok(())
    }
}

/// How long a plant's /clock may fall silent before the nodes that follow it (the scenario, an
/// out-of-process recorder) take the plant to have ended. A lockstep plant waiting for a lost
/// controller falls back after `lockstep.timeout_s` (1 s); a realtime one publishes at the
/// telemetry rate.
pub const PLANT_SILENCE: Duration = Duration::from_secs(10);

/// The plant's side: wait up to `timeout` for a `/scenario` node's timeline.
pub fn receive_timeline(node: &mut Node, timeout: Duration) -> Result<Scenario, String> {
    let text = wait_for_latched_string(node, TIMELINE, timeout)?.ok_or_else(|| {
        format!(
            "no /scenario node published /scenario/timeline within {timeout:?}: start `t2grid node scenario SCENARIO`"
        )
    })?;
    Scenario::from_yaml_str(&text, Path::new("/scenario/timeline")).map_err(|e| e.to_string())
}
