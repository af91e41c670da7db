"""The rclpy scripts of ros_ws/src/t2grid_py, as a lab runs them: drive.py steps the wind and
applies a fault on a schedule against `t2grid run --realtime` and the bag shows both;
live_plot.py plots the telemetry meanwhile; plot_bag.py overlays PI / type-1 / type-2 bags."""

import os
import subprocess
import sys

from conftest import ROOT, read_csv
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

SCRIPTS = ROOT / "ros_ws" / "src" / "t2grid_py"
SCENARIO = """name: driven
description: steady operation, driven from drive.py
system: smib
duration_s: 7.0
events: []
"""
SCHEDULE = """wait_for: [plant, dfig_rsc_controller, scenario]
actions:
  - {at_s: 2.0, wind_m_s: 10.0}
  - {at_s: 3.0, set_breaker: {name: fault_3ph, closed: true}}
  - {at_s: 3.08, set_breaker: {name: fault_3ph, closed: false}}
  - {at_s: 3.5, set_parameter: {node: dfig_rsc_controller, name: kd, value: 0.03}}
"""


def script(name, *args, domain, **kw):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONPATH=f"{SCRIPTS}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)
    return subprocess.Popen([sys.executable, "-m", f"t2grid_py.{name}", *map(str, args)], env=env, cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)


def test_drive_and_live_plot_against_a_realtime_run(t2grid, domain, tmp_path):
    (tmp_path / "s.yaml").write_text(SCENARIO)
    (tmp_path / "drive.yaml").write_text(SCHEDULE)
    bag = tmp_path / "bag"
    # 1 kHz control: a 10 kHz realtime loop shares two cores badly with three Python processes.
    run = t2grid("run", tmp_path / "s.yaml", "--realtime", "-p", "control_period_s:=1e-3", "--bag", bag,
                 "--out", tmp_path / "out", log=tmp_path / "run.log")
    live = script("live_plot", "--duration", "5", "--out", tmp_path / "live.png", domain=domain)
    drive = script("drive", tmp_path / "drive.yaml", domain=domain)
    out, _ = drive.communicate(timeout=60)
    assert drive.returncode == 0, out
    assert "set_breaker fault_3ph closed=True: accepted=True" in out and "successful=True" in out, out
    live_out, _ = live.communicate(timeout=60)
    assert live.returncode == 0 and (tmp_path / "live.png").stat().st_size > 10_000, live_out
    assert run.wait(timeout=60) == 0, (tmp_path / "run.log").read_text()

    # The bag shows the wind step and the fault at the scheduled times.
    with open(next(bag.glob("*.mcap")), "rb") as f:
        msgs = [(c.topic, m.log_time * 1e-9, d) for _, c, m, d in
                make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                    topics=["/dfig/wind_speed", "/dfig/state", "/plant/breakers"])]
    winds = [(t, d.data) for topic, t, d in msgs if topic == "/dfig/wind_speed"]
    assert len(winds) == 1 and winds[0][1] == 10.0 and 2.0 <= winds[0][0] < 2.5, winds
    states = [(t, d) for topic, t, d in msgs if topic == "/dfig/state"]
    assert all(d.wind_m_s == 12.0 for t, d in states if t < 2.0)
    assert all(d.wind_m_s == 10.0 for t, d in states if t > 2.6)
    faults = [(t, d.closed[0]) for topic, t, d in msgs if topic == "/plant/breakers"]
    on = [t for t, c in faults if c]
    assert len(on) == 1 and 3.0 <= on[0] < 3.5, faults
    dip = [d.stator_voltage_pu for t, d in states if on[0] + 0.01 < t < on[0] + 0.06]
    assert dip and max(dip) < 0.3, dip
    events = [e["event"] for e in read_csv(tmp_path / "out" / "events.csv")]
    assert "/dfig/wind_speed: 10 m/s" in events and "/plant/set_breaker: fault_3ph opened" in events


def test_plot_bag_overlays_three_controllers(tmp_path):
    bags = []
    for c in ["pi", "t1", "it2"]:
        bag = tmp_path / c
        subprocess.run([str(ROOT / "target/release/t2grid"), "sim", "ch3_three_phase_fault", "--controller", c,
                        "--bag", str(bag), "--out", str(tmp_path / f"{c}-out")], cwd=ROOT, check=True,
                       capture_output=True)
        bags.append(bag)
    png = tmp_path / "fig.png"
    p = script("plot_bag", *bags, "--labels", "PI", "type-1", "type-2", "--out", png, domain=0)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 0, out
    from PIL import Image

    w, h = Image.open(png).size
    assert w > 800 and h > 900 and png.stat().st_size > 50_000, (w, h)


def test_plot_bag_adds_bus_panels_for_a_feeder_run(tmp_path):
    scenario = tmp_path / "f.yaml"
    scenario.write_text("name: f\nsystem: ieee34_dfig\nduration_s: 0.5\nevents:\n"
                        "  - {at_s: 0.2, fault: fault_3ph, on: true}\n  - {at_s: 0.28, fault: fault_3ph, on: false}\n")
    bag = tmp_path / "bag"
    subprocess.run([str(ROOT / "target/release/t2grid"), "sim", str(scenario), "--controller", "it2",
                    "--bag", str(bag), "--out", str(tmp_path / "out")], cwd=ROOT, check=True, capture_output=True)
    png = tmp_path / "fig.png"
    p = script("plot_bag", bag, "--buses", "800.a", "890.a", "--out", png, domain=0)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 0, out
    from PIL import Image

    w, h = Image.open(png).size
    assert h > 1200, (w, h)  # five DFIG panels and two bus panels
    p = script("plot_bag", bag, "--buses", "999.a", "--out", tmp_path / "bad.png", domain=0)
    out, _ = p.communicate(timeout=120)
    assert p.returncode != 0 and "999.a" in out, out
