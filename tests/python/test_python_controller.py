"""A lab's own controller: the PI of params/controllers/ch3_rt_pi.yaml written in rclpy replaces the
Rust controller node in a lockstep run of a fault, and the run is bit for bit the in-process
`t2grid sim --controller pi` of the same scenario. A cyclonedds reader (a second, independent DDS
implementation, IDL types written from the .msg files) reads both control-loop topics meanwhile."""

import threading
from dataclasses import dataclass

import yaml
from conftest import ROOT, eth_tx_bytes, wait_for
from t2grid_msgs.msg import ErrorSignals, VoltageCommand

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.internal import InvalidSample
from cyclonedds.idl.types import float64, int32, uint32, uint64
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

SCENARIO = """name: python_controller
description: three-phase fault, closed by a controller written in Python
system: smib
duration_s: 0.5
disturbance_s: [0.2, 0.28]
events:
  - {at_s: 0.2, fault: fault_3ph, on: true}
  - {at_s: 0.28, fault: fault_3ph, on: false}
"""


class PiAxis:
    """The PI law of src/control/pi.rs, operation for operation (so the floats agree exactly)."""

    def __init__(self, kp, ti_s, lo, hi):
        self.kp, self.ti_s, self.lo, self.hi = kp, ti_s, lo, hi
        self.integral = 0.0

    def preset(self, u):
        self.integral = min(max(u, self.lo), self.hi)

    def step(self, e, dt):
        ki = self.kp / self.ti_s
        candidate = self.integral + ki * e * dt
        u = self.kp * e + candidate
        if not ((u > self.hi and e > 0.0) or (u < self.lo and e < 0.0)):
            self.integral = candidate
        return min(max(self.kp * e + self.integral, self.lo), self.hi)


class PythonController:
    """The lockstep contract of msg/ErrorSignals.msg: answer seq k once, repeats from the cache,
    seq 0 presets the integrators to the plant's steady command and echoes it."""

    def __init__(self, node, params, dt):
        args = (params["kp"], params["ti_s"], params["output_min_pu"], params["output_max_pu"])
        self.d, self.q, self.dt = PiAxis(*args), PiAxis(*args), dt
        self.last = None
        self.sent = {}
        self.pub = node.create_publisher(VoltageCommand, "/dfig/rsc/command", 10)
        node.create_subscription(ErrorSignals, "/dfig/rsc/error", self.on_error, 10)

    def on_error(self, e):
        if self.last is not None and self.last.seq == e.seq:
            self.pub.publish(self.last)
            return
        if self.last is not None and e.seq < self.last.seq and e.seq != 0:
            return
        if e.seq == 0:
            self.d.preset(e.d)
            self.q.preset(e.q)
            d, q = e.d, e.q
        else:
            d, q = self.d.step(e.d, self.dt), self.q.step(e.q, self.dt)
        self.last = VoltageCommand(header=e.header, seq=e.seq, d=d, q=q)
        self.sent[e.seq] = (d, q)
        self.pub.publish(self.last)


# The control-loop messages as IDL types (ROS 2's DDS naming: pkg::msg::dds_::Type_).
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class CddsErrorSignals(IdlStruct, typename="t2grid_msgs::msg::dds_::ErrorSignals_"):
    header: Header
    seq: uint64
    d: float64
    q: float64


@dataclass
class CddsVoltageCommand(IdlStruct, typename="t2grid_msgs::msg::dds_::VoltageCommand_"):
    header: Header
    seq: uint64
    d: float64
    q: float64


def test_a_python_controller_closes_the_loop_and_cyclonedds_reads_it(ros, t2grid, domain, tmp_path):
    tx_before = eth_tx_bytes()
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO)
    params = yaml.safe_load((ROOT / "params/controllers/ch3_rt_pi.yaml").read_text())
    params = params["dfig_rsc_controller"]["ros__parameters"]
    plant_params = yaml.safe_load((ROOT / "params/systems/smib.yaml").read_text())["plant"]["ros__parameters"]

    # The second DDS implementation listens first, best effort (it must not slow the loop down).
    dp = DomainParticipant(domain)
    qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10000))
    err_reader = DataReader(dp, Topic(dp, "rt/dfig/rsc/error", CddsErrorSignals), qos=qos)
    cmd_reader = DataReader(dp, Topic(dp, "rt/dfig/rsc/command", CddsVoltageCommand), qos=qos)
    seen = {"error": {}, "command": {}}
    done = threading.Event()

    def drain():
        while not done.is_set():
            # InvalidSample: an instance-state notice (the writer left), not data.
            for s in err_reader.take(N=1000):
                if not isinstance(s, InvalidSample):
                    seen["error"][s.seq] = (s.d, s.q, s.header.stamp.sec, s.header.stamp.nanosec)
            for s in cmd_reader.take(N=1000):
                if not isinstance(s, InvalidSample):
                    seen["command"][s.seq] = (s.d, s.q)
            done.wait(0.005)

    reader = threading.Thread(target=drain, daemon=True)
    reader.start()

    node = ros.node("dfig_rsc_controller")
    errors_seen = {}
    node.create_subscription(ErrorSignals, "/dfig/rsc/error", lambda e: errors_seen.__setitem__(e.seq, (e.d, e.q)), 10)
    controller = PythonController(node, params, plant_params["control_period_s"])

    out = tmp_path / "over_dds"
    plant = t2grid("node", "plant", scenario, "--out", out, log=tmp_path / "plant.log")
    assert plant.wait(timeout=240) == 0, (tmp_path / "plant.log").read_text()
    samples = round(0.5 / plant_params["control_period_s"])
    assert len(controller.sent) == samples + 1  # the handshake and every sample, once each

    reference = tmp_path / "in_process"
    sim = t2grid("sim", scenario, "--controller", "pi", "--no-bag", "--out", reference)
    assert sim.wait(timeout=120) == 0
    ours, theirs = (out / "trace.csv").read_bytes(), (reference / "trace.csv").read_bytes()
    assert ours == theirs, "the run closed by the Python controller differs from t2grid sim --controller pi"

    wait_for(lambda: len(seen["command"]) > samples // 2, 10, "cyclonedds to read the commands")
    done.set()
    reader.join(timeout=5)
    assert len(seen["error"]) > samples // 2, len(seen["error"])
    for seq, (d, q) in seen["command"].items():
        assert controller.sent[seq] == (d, q), seq
    for seq, (d, q, sec, nanosec) in seen["error"].items():
        assert errors_seen[seq] == (d, q), seq
        if seq > 0:
            assert abs(sec + nanosec * 1e-9 - (seq - 1) * plant_params["control_period_s"]) < 1e-6, seq
    assert eth_tx_bytes() - tx_before < 2000, "DDS traffic must stay on loopback"
