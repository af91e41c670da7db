//! A controller node (`/dfig_rsc_controller` ...): one converter loop's controller behind its
//! error/command topics, every parameter of its file a live ROS 2 parameter.

use super::lockstep::serve;
use super::params::{declare, Apply};
use super::topics::ControlLoop;
use super::{spin, RosError};
use crate::control::{Controller, DqController};
use crate::params::ParamMap;
use ros2_client::dds::{Context, Node, NodeLoggingHandle, Publisher, Subscription};
use ros2_client::log::LogLevel;
use ros2_client::rosout;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, OnceLock};

use super::msgs::{ErrorSignals, VoltageCommand};

/// A controller node, ready to serve its loop.
pub struct ControllerNode {
    controller: Arc<Mutex<DqController>>,
    errors: Subscription<ErrorSignals>,
    commands: Publisher<VoltageCommand>,
    logger: NodeLoggingHandle,
    _node: Node,
}

/// Apply a parameter set to the shared controller; log accepted changes to /rosout.
fn applier(controller: Arc<Mutex<DqController>>, logger: Arc<OnceLock<NodeLoggingHandle>>) -> Apply {
    Box::new(move |name, value| {
        let mut c = controller.lock().map_err(|_| "the controller lock is poisoned".to_string())?;
        if c.parameters().get(name) == Some(&value) {
            return Ok(());
        }
        let before = c.parameters().get(name).map(|v| v.to_string()).unwrap_or_default();
        c.set_parameter(name, value.clone()).map_err(|e| e.to_string())?;
        if let Some(l) = logger.get() {
            rosout!(*l, LogLevel::Info, "{name} = {value} (was {before}); in force from the next sample");
        }
        Ok(())
    })
}

impl ControllerNode {
    /// The node `name` (e.g. `dfig_rsc_controller`) on `ctx`, serving `control_loop`.
    pub fn new(
        ctx: &Context,
        name: &str,
        control_loop: &ControlLoop,
        controller: DqController,
    ) -> Result<Self, RosError> {
        let err = |message: String| RosError { domain_id: ctx.domain_id(), message };
        let params: ParamMap = controller.parameters().clone();
        let controller = Arc::new(Mutex::new(controller));
        let logger_cell = Arc::new(OnceLock::new());
        let options = declare(&params, applier(controller.clone(), logger_cell.clone()));
        let node_name = super::naming::node_name(name).map_err(err)?;
        let mut node = ctx.new_node(node_name, options).map_err(|e| err(format!("creating node {name}: {e:?}")))?;
        let (errors, commands) = control_loop.controller_end(&mut node).map_err(err)?;
        let logger = node.logging_handle();
        let _ = logger_cell.set(node.logging_handle());
        spin::start(ctx, &mut node).map_err(err)?;
        Ok(Self { controller, errors, commands, logger, _node: node })
    }

    /// Answer the plant's samples until `stop` (or a failure).
    pub fn serve(&mut self, control_period_s: f64, stop: &AtomicBool) -> Result<(), String> {
        rosout!(self.logger, LogLevel::Info, "serving a {} controller", self.controller.lock().unwrap().kind().name());
        let controller: &Mutex<dyn Controller> = &*self.controller;
        let result = serve(controller, &mut self.errors, &self.commands, control_period_s, stop);
        if let Err(e) = &result {
            rosout!(self.logger, LogLevel::Error, "stopped: {e}");
        }
        result
    }

    /// The controller, shared with the parameter services.
    pub fn controller(&self) -> &Arc<Mutex<DqController>> {
        &self.controller
    }
}
