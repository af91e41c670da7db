"""drive.py SCHEDULE.yaml [--timeout S]

Drive a running t2grid from outside, on simulation time (/clock): wait for the nodes, then set
parameters, operate breakers and faults through /plant/set_breaker and publish wind-speed steps
on /dfig/wind_speed at the times of the schedule:

    wait_for: [plant, dfig_rsc_controller]
    actions:
      - {at_s: 1.0, wind_m_s: 10.0}
      - {at_s: 2.0, set_breaker: {name: fault_3ph, closed: true}}
      - {at_s: 2.08, set_breaker: {name: fault_3ph, closed: false}}
      - {at_s: 3.0, set_parameter: {node: dfig_rsc_controller, name: ku, value: 40.0}}

Each action prints what it did and what the node answered; a refused one exits with status 1."""

import argparse
import sys
import time
from pathlib import Path

import yaml

KINDS = ("wind_m_s", "set_breaker", "set_parameter")


def load(path):
    doc = yaml.safe_load(Path(path).read_text())
    if not isinstance(doc, dict) or not isinstance(doc.get("actions"), list):
        raise SystemExit(f"{path}: expected a mapping with an `actions` list")
    actions = []
    for i, a in enumerate(doc["actions"]):
        kinds = [k for k in KINDS if k in a]
        if "at_s" not in a or len(kinds) != 1 or set(a) - {"at_s", *KINDS}:
            raise SystemExit(f"{path}: action {i} {a}: expected at_s and one of {', '.join(KINDS)}")
        actions.append(a)
    return doc.get("wait_for", ["plant"]), sorted(actions, key=lambda a: a["at_s"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("schedule", type=Path)
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the nodes and for services")
    a = ap.parse_args(argv)
    wait_for, actions = load(a.schedule)

    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Float64
    from t2grid_msgs.srv import SetBreaker

    rclpy.init()
    node = rclpy.create_node("t2grid_drive")
    now = {"t": None}
    node.create_subscription(Clock, "/clock", lambda m: now.update(t=m.clock.sec + m.clock.nanosec * 1e-9), 10)
    wind = node.create_publisher(Float64, "/dfig/wind_speed", 10)
    breaker = node.create_client(SetBreaker, "/plant/set_breaker")
    params = {}

    def spin_until(pred, what, timeout=a.timeout):
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise SystemExit(f"drive: timed out waiting for {what}")
            rclpy.spin_once(node, timeout_sec=0.005)

    def result(future, what):
        spin_until(future.done, what)
        return future.result()

    spin_until(lambda: set(wait_for) <= {n for n, _ in node.get_node_names_and_namespaces()}, f"nodes {wait_for}")
    spin_until(lambda: now["t"] is not None, "/clock")
    failed = False
    for act in actions:
        spin_until(lambda: now["t"] >= act["at_s"], f"t = {act['at_s']} s", timeout=1e9)
        t = now["t"]
        if "wind_m_s" in act:
            wind.publish(Float64(data=float(act["wind_m_s"])))
            print(f"t = {t:.4f} s: /dfig/wind_speed {act['wind_m_s']} m/s")
        elif "set_breaker" in act:
            b = act["set_breaker"]
            if not breaker.wait_for_service(timeout_sec=a.timeout):
                raise SystemExit("drive: no /plant/set_breaker service")
            r = result(breaker.call_async(SetBreaker.Request(name=b["name"], closed=bool(b["closed"]))), "set_breaker")
            print(f"t = {t:.4f} s: set_breaker {b['name']} closed={b['closed']}: accepted={r.accepted} {r.message}")
            failed |= not r.accepted
        else:
            p = act["set_parameter"]
            client = params.get(p["node"]) or params.setdefault(p["node"], AsyncParameterClient(node, p["node"]))
            if not client.wait_for_services(timeout_sec=a.timeout):
                raise SystemExit(f"drive: no parameter services on {p['node']}")
            r = result(client.set_parameters([Parameter(p["name"], value=p["value"])]), "set_parameters").results[0]
            print(f"t = {t:.4f} s: {p['node']} {p['name']} = {p['value']}: successful={r.successful} {r.reason}")
            failed |= not r.successful
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
