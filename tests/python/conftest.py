"""Shared set-up of the Python interop tests: real ROS 2 peers (rclpy on Fast DDS, cyclonedds)
against the t2grid binary, every byte on loopback, one ROS_DOMAIN_ID per test.

Run by ./scripts/test after `cargo test --release` has built target/release/t2grid, in the venv
that ./scripts/ros_venv makes (with ros_ws/install/setup.bash sourced for t2grid_msgs)."""

import itertools
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

# Before rclpy or cyclonedds is imported: keep discovery on this machine (../ROS2.md).
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["CYCLONEDDS_URI"] = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address=\"127.0.0.1\"/>"
    "</Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>"
    "</Discovery></Domain></CycloneDDS>"
)

import pytest  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
T2GRID = ROOT / "target" / "release" / "t2grid"
# Domains 110..: the Rust tests use 91..99.
_domains = itertools.count(110 + (os.getpid() % 5) * 20)


def eth_tx_bytes():
    """Bytes sent so far by every non-loopback interface."""
    total = 0
    for line in Path("/proc/net/dev").read_text().splitlines()[2:]:
        name, data = line.split(":", 1)
        if name.strip() != "lo":
            total += int(data.split()[8])
    return total


@pytest.fixture
def domain():
    return next(_domains)


@pytest.fixture
def ros(domain):
    """An rclpy context on the test's domain, with an executor spinning in the background."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    executor = SingleThreadedExecutor(context=ctx)
    stop = threading.Event()

    def spin():
        while not stop.is_set() and ctx.ok():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)

    class Ros:
        context = ctx

        def node(self, name):
            n = rclpy.create_node(name, context=ctx)
            executor.add_node(n)
            return n

    thread.start()
    yield Ros()
    stop.set()
    thread.join(timeout=5)
    executor.shutdown()
    rclpy.shutdown(context=ctx)


@pytest.fixture
def t2grid(domain):
    """Start t2grid subcommands on the test's domain; every process is stopped at the end."""
    procs = []
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    # The rclpy wheels' bootstrapper marks its re-executed interpreter; a Rust child needs none of it.
    env.pop("_ROS_WHEELS_BOOTSTRAP_COMPLETE", None)

    def start(*args, log=None):
        assert T2GRID.exists(), f"{T2GRID} missing: run cargo build --release first"
        out = open(log, "w") if log else subprocess.DEVNULL
        p = subprocess.Popen([str(T2GRID), *map(str, args)], cwd=ROOT, env=env, stdout=out, stderr=subprocess.STDOUT)
        procs.append(p)
        return p

    yield start
    # Ctrl-C first, as a user would stop a run: t2grid writes the trace and closes the bag, which
    # is what there is to look at when a test failed midway. Killed only if it does not stop.
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def wait_for(predicate, timeout, what):
    """Poll `predicate` until true; fail naming `what`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def wait_future(future, timeout, what):
    wait_for(future.done, timeout, what)
    return future.result()


def read_csv(path):
    import csv

    with open(path) as f:
        return list(csv.DictReader(f))
