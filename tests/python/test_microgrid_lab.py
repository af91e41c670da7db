"""The chapter-5 microgrid as a lab meets it: `t2grid run` on `ieee34_microgrid` in lockstep starts
/plant, /scenario, /recorder and one controller node per loop; rclpy (Fast DDS) sees the three
controller nodes and the units' topics, sets a /pv_controller gain during the run, and finds the
change in the run's record and the islanding in /plant/breakers."""

import pytest
from conftest import read_csv, wait_for, wait_future
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from t2grid_msgs.msg import BatteryState, BreakerState, PvState

SCENARIO = """name: microgrid_lab
description: islanding of the microgrid, a PV gain changed by hand from rclpy
system: ieee34_microgrid
duration_s: 1.5
disturbance_s: [1.0, 1.0]
controllers:
  pi:
    dfig/rsc: params/controllers/ch5_dfig_pi.yaml
    pv/inverter: params/controllers/ch5_pv_pi.yaml
    battery/inverter: params/controllers/battery_pi.yaml
events:
  - {at_s: 1.0, breaker: utility, closed: false}
"""


def test_rclpy_sees_the_three_controllers_and_tunes_the_pv_during_a_microgrid_run(ros, t2grid, tmp_path):
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "run"
    run = t2grid("run", scenario, "--out", out, "--bag", tmp_path / "bag", log=tmp_path / "run.log")
    node = ros.node("t2grid_lab")

    def graph_ready():
        names = {n for n, _ in node.get_node_names_and_namespaces()}
        topics = dict(node.get_topic_names_and_types())
        return {"plant", "dfig_rsc_controller", "pv_controller", "battery_controller", "scenario"} <= names and {
            "/pv/state",
            "/battery/state",
            "/dfig/state",
            "/grid/buses",
            "/pv/inverter/error",
            "/battery/inverter/command",
        } <= set(topics)

    wait_for(graph_ready, 60, "the microgrid's nodes and topics in the ROS graph")
    topics = dict(node.get_topic_names_and_types())
    assert topics["/pv/state"] == ["t2grid_msgs/msg/PvState"]
    assert topics["/battery/state"] == ["t2grid_msgs/msg/BatteryState"]
    pv, battery, breakers = [], [], []
    node.create_subscription(PvState, "/pv/state", pv.append, 10)
    node.create_subscription(BatteryState, "/battery/state", battery.append, 10)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(BreakerState, "/plant/breakers", breakers.append, latched)
    wait_for(lambda: pv and battery, 60, "/pv/state and /battery/state")

    # `ros2 param set /pv_controller kp 0.06` during the run.
    params = AsyncParameterClient(node, "pv_controller")
    assert params.wait_for_services(timeout_sec=30)
    result = wait_future(params.set_parameters([Parameter("kp", value=0.06)]), 30, "set /pv_controller kp")
    assert result.results[0].successful, result.results[0].reason

    assert run.wait(timeout=300) == 0, (tmp_path / "run.log").read_text()
    events = [e["event"] for e in read_csv(out / "events.csv")]
    assert any(e.startswith("parameter /pv_controller: kp = 0.06") for e in events), events
    assert any("utility opened" in e for e in events), events
    # The utility breaker is among the plant's breakers, open at the end.
    wait_for(lambda: breakers and any(n == "utility" and not c for n, c in zip(breakers[-1].names, breakers[-1].closed)),
             10, "the utility breaker open on /plant/breakers")
    # Floating while connected, then the island's supply.
    assert battery[0].p_pu == pytest.approx(0.0, abs=0.01), battery[0].p_pu
    assert max(m.p_pu for m in battery) > 0.05, "the battery takes the grid's share once islanded"
