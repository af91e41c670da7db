"""A lab's view of a running t2grid: `t2grid run --realtime` with the type-2 controller, and rclpy
(Fast DDS) doing what `ros2 node/topic/service/param` do - see the graph, echo every topic, set
parameters, call /plant/set_breaker, publish a wind step. The recorded trace must show it all."""

import time

from conftest import eth_tx_bytes, read_csv, wait_for, wait_future
from rcl_interfaces.msg import Log, ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String
from t2grid_msgs.msg import BreakerState, DfigState, ErrorSignals, VoltageCommand
from t2grid_msgs.srv import SetBreaker

SCENARIO = """name: rclpy_live_run
description: steady operation at 12 m/s, driven by hand from rclpy
system: smib
duration_s: {duration}
events: []
"""


class Latest:
    """Keeps every message of a subscription."""

    def __init__(self, node, ty, topic, qos=10):
        self.msgs = []
        self.node = node
        self.sub = node.create_subscription(ty, topic, self.msgs.append, qos)

    def close(self):
        self.node.destroy_subscription(self.sub)

    @property
    def last(self):
        return self.msgs[-1] if self.msgs else None


def set_param(client, name, value):
    result = wait_future(client.set_parameters([Parameter(name, value=value)]), 10, f"set {name}")
    return result.results[0]


def test_rclpy_sees_drives_and_tunes_a_realtime_run(ros, t2grid, tmp_path):
    tx_before = eth_tx_bytes()
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO.format(duration=16.0))
    out = tmp_path / "run"
    # A 1 kHz control loop: at the default 10 kHz a realtime loop over DDS on two cores, with
    # rclpy echoing every topic beside it, holds stale commands too often (docs/performance.md).
    # Telemetry at 250 Hz and the control loop's echo ended once seen: a Python executor taking
    # every 1 kHz topic needs a core of its own, which two cores cannot spare beside the loop.
    run = t2grid("run", scenario, "--controller", "it2", "--realtime", "-p", "control_period_s:=1e-3",
                 "-p", "telemetry_rate_hz:=250", "--out", out, "--bag", tmp_path / "bag", log=tmp_path / "run.log")
    node = ros.node("t2grid_lab")

    # The graph, as `ros2 node list`, `ros2 topic list -t`, `ros2 service list -t` show it.
    def graph_ready():
        names = {n for n, _ in node.get_node_names_and_namespaces()}
        topics = dict(node.get_topic_names_and_types())
        services = dict(node.get_service_names_and_types())
        return {"plant", "dfig_rsc_controller", "scenario"} <= names and "/dfig/state" in topics and (
            "/plant/set_breaker" in services and "/dfig_rsc_controller/set_parameters" in services
        )

    wait_for(graph_ready, 30, "the t2grid nodes in the ROS graph")
    topics = dict(node.get_topic_names_and_types())
    # ros2-client's spinner also reads /clock as builtin_interfaces/Time (its sim-time source), so
    # the graph lists that type beside ours (docs/ros2.md, known issue).
    assert "rosgraph_msgs/msg/Clock" in topics["/clock"]
    assert topics["/dfig/rsc/error"] == ["t2grid_msgs/msg/ErrorSignals"]
    assert topics["/dfig/rsc/command"] == ["t2grid_msgs/msg/VoltageCommand"]
    assert topics["/dfig/state"] == ["t2grid_msgs/msg/DfigState"]
    assert topics["/plant/breakers"] == ["t2grid_msgs/msg/BreakerState"]
    assert dict(node.get_service_names_and_types())["/plant/set_breaker"] == ["t2grid_msgs/srv/SetBreaker"]

    rosout = Latest(node, Log, "/rosout", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    clock = Latest(node, Clock, "/clock")
    state = Latest(node, DfigState, "/dfig/state")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    breakers = Latest(node, BreakerState, "/plant/breakers", latched)
    timeline = Latest(node, String, "/scenario/timeline", latched)
    wind = node.create_publisher(Float64, "/dfig/wind_speed", 10)
    set_breaker = node.create_client(SetBreaker, "/plant/set_breaker")
    params = AsyncParameterClient(node, "dfig_rsc_controller")
    assert set_breaker.wait_for_service(timeout_sec=10)
    assert params.wait_for_services(timeout_sec=10)

    # Every topic arrives with sensible values.
    wait_for(lambda: len(state.msgs) > 50 and len(clock.msgs) > 50 and breakers.last, 10, "telemetry")
    # The start-up transient of the plant (docs/models/plant.md) has settled by t = 1.5 s.
    wait_for(lambda: clock.last.clock.sec + clock.last.clock.nanosec * 1e-9 > 1.5, 10, "t = 1.5 s")
    stamps = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clock.msgs[-50:]]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), "/clock must advance"
    # Means over the last 0.2 s: a realtime loop on a loaded machine wobbles sample to sample.
    recent = state.msgs[-50:]
    mean = lambda f: sum(f(m) for m in recent) / len(recent)  # noqa: E731
    assert 0.95 < mean(lambda m: m.stator_voltage_pu) < 1.05 and 0.45 < mean(lambda m: m.stator_p_pu) < 0.8
    assert 0.9 < mean(lambda m: m.dc_link_pu) < 1.1 and 1.0 < mean(lambda m: m.speed_pu) < 1.3
    s = state.last
    assert s.wind_m_s == 12.0 and not s.crowbar_on
    assert abs(s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 - stamps[-1]) < 0.5
    assert breakers.last.names[:2] == ["fault_3ph", "fault_slg"] and not any(breakers.last.closed)
    # The control loop's topics, echoed for a while.
    errors = Latest(node, ErrorSignals, "/dfig/rsc/error")
    commands = Latest(node, VoltageCommand, "/dfig/rsc/command")
    loop_delay = Latest(node, Float64, "/dfig/rsc/loop_delay", 100)
    wait_for(lambda: len(errors.msgs) > 50 and len(commands.msgs) > 50, 10, "the control loop")
    seqs = [e.seq for e in errors.msgs[-20:]]
    assert seqs == sorted(seqs) and seqs[0] > 0
    assert commands.last.seq > 0 and -1.0 <= commands.last.d <= 1.0
    wait_for(lambda: timeline.last and len(loop_delay.msgs) > 50, 10, "/scenario/timeline and /dfig/rsc/loop_delay")
    assert timeline.last.data == scenario.read_text()
    assert all(0.0 < m.data < 0.5 for m in loop_delay.msgs[-50:]), [m.data for m in loop_delay.msgs[-50:]]
    for echo in (errors, commands, loop_delay):
        echo.close()

    # Parameters: the controller's file is there; bad values are refused with their reason.
    got = wait_future(params.get_parameters(["ku", "ke", "controller_type"]), 10, "get_parameters").values
    assert got[0].type == ParameterType.PARAMETER_DOUBLE and got[0].double_value == 51.0
    assert got[2].string_value == "it2flc"
    refused = set_param(params, "ke", -1.0)
    assert not refused.successful and "ke" in refused.reason and "[0, 1000000]" in refused.reason, refused.reason
    refused = set_param(params, "controller_type", "pi")
    assert not refused.successful and "read-only" in refused.reason, refused.reason
    refused = set_param(params, "fls.e.ZR.mean", [0.3, -0.3])
    assert not refused.successful and refused.reason, refused.reason
    got = wait_future(params.get_parameters(["ke"]), 10, "get ke").values
    assert got[0].double_value == 0.9, "a refused value must change nothing"
    plant_params = AsyncParameterClient(node, "plant")
    assert plant_params.wait_for_services(timeout_sec=10)
    refused = set_param(plant_params, "step_s", 1e-5)
    assert not refused.successful and "fixed for the run" in refused.reason, refused.reason

    # A fault through the service, then its clearing.
    def call(name, closed):
        return wait_future(set_breaker.call_async(SetBreaker.Request(name=name, closed=closed)), 10, "set_breaker")

    nope = call("no_such_breaker", True)
    assert not nope.accepted and "no_such_breaker" in nope.message
    assert call("fault_3ph", True).accepted
    wait_for(lambda: breakers.last.closed[0], 5, "/plant/breakers showing the fault")
    wait_for(lambda: state.last.stator_voltage_pu < 0.2, 5, "the stator voltage to collapse")
    time.sleep(0.08)
    assert call("fault_3ph", False).accepted
    wait_for(lambda: not breakers.last.closed[0], 5, "/plant/breakers showing the fault cleared")
    wait_for(lambda: state.last.stator_voltage_pu > 0.95, 5, "the stator voltage to recover")
    time.sleep(1.0)

    # A wind step by hand: the turbine's power follows at once (P ~ v^3).
    p_before = sum(m.mechanical_p_pu for m in state.msgs[-50:]) / 50
    wind.publish(Float64(data=10.0))
    wait_for(lambda: state.last.wind_m_s == 10.0, 5, "the plant to take the wind step")
    time.sleep(0.3)
    p_after = state.last.mechanical_p_pu
    assert p_after < 0.8 * p_before, (p_before, p_after)

    # Ku = 0 freezes the type-2 controller's integrating output: from that sample on the command
    # stays put, which the recorded trace must show.
    before = clock.last.clock
    ok = set_param(params, "ku", 0.0)
    assert ok.successful, ok.reason
    after = clock.last.clock
    t_set = (before.sec + before.nanosec * 1e-9, after.sec + after.nanosec * 1e-9)
    assert wait_future(params.get_parameters(["ku"]), 10, "get ku").values[0].double_value == 0.0
    logged = wait_for(
        lambda: [m for m in rosout.msgs if m.name == "dfig_rsc_controller" and m.msg.startswith("ku = 0")], 5, "/rosout"
    )
    assert "was 51" in logged[0].msg, logged[0].msg
    assert any(m.name == "plant" and "set_breaker: fault_3ph closed" in m.msg for m in rosout.msgs)

    assert run.wait(timeout=60) == 0, (tmp_path / "run.log").read_text()
    rows = read_csv(out / "trace.csv")
    events = [e["event"] for e in read_csv(out / "events.csv")]
    assert "/plant/set_breaker: fault_3ph closed" in events and "/plant/set_breaker: fault_3ph opened" in events
    assert "/dfig/wind_speed: 10 m/s" in events
    # The live change is in the run's record, at the plant's sample it arrived at.
    changes = [e for e in read_csv(out / "events.csv") if e["event"].startswith("parameter /dfig_rsc_controller: ku = 0")]
    assert len(changes) == 1, events
    assert t_set[0] - 0.05 <= float(changes[0]["t_s"]) <= t_set[1] + 1.0, (changes, t_set)
    window = [r for r in rows if t_set[0] - 0.5 < float(r["t_s"]) < t_set[0]]
    frozen = [r for r in rows if float(r["t_s"]) > t_set[1] + 0.05]
    assert len(window) > 100 and len(frozen) > 100
    assert len({r["command_d_pu"] for r in window}) > 10, "the command moves before the change"
    assert len({(r["command_d_pu"], r["command_q_pu"]) for r in frozen}) == 1, "and is frozen after it"
    assert eth_tx_bytes() - tx_before < 2000, "DDS traffic must stay on loopback"
