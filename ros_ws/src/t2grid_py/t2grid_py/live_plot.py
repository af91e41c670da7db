"""live_plot.py [--window S] [--duration S --out PNG]

Telemetry of a running t2grid (/dfig/state) plotted as it arrives: stator voltage, active and
reactive power, DC link voltage over the last --window seconds of simulation time. With
--duration and --out it records for that many wall-clock seconds and writes a PNG (headless)."""

import argparse
import collections
import threading
import time
from pathlib import Path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--window", type=float, default=5.0, help="seconds of simulation time shown")
    ap.add_argument("--duration", type=float, help="stop after this many wall-clock seconds")
    ap.add_argument("--out", type=Path, help="write the last frame to a PNG (with --duration: headless)")
    a = ap.parse_args(argv)
    if a.out and a.duration is None:
        ap.error("--out needs --duration")
    import matplotlib

    if a.out:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import rclpy
    from t2grid_msgs.msg import DfigState

    rclpy.init()
    node = rclpy.create_node("t2grid_live_plot")
    data = collections.deque()
    lock = threading.Lock()

    def on_state(m):
        t = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        with lock:
            data.append((t, m.stator_voltage_pu, m.total_p_pu, m.stator_q_pu, m.dc_link_pu))
            while data and data[0][0] < t - a.window:
                data.popleft()

    node.create_subscription(DfigState, "/dfig/state", on_state, 100)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.05)

    spinner = threading.Thread(target=spin)
    spinner.start()
    titles = ["stator voltage [pu]", "active power [pu]", "reactive power [pu]", "DC link [pu]"]
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(8, 7))
    lines = [ax.plot([], [], lw=0.9)[0] for ax in axes]
    for ax, title in zip(axes, titles):
        ax.set_ylabel(title, fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s] (simulation)")
    start = time.monotonic()
    received = 0
    while a.duration is None or time.monotonic() - start < a.duration:
        with lock:
            rows = list(data)
        received = max(received, len(rows))
        if rows:
            t = [r[0] for r in rows]
            for i, line in enumerate(lines):
                line.set_data(t, [r[i + 1] for r in rows])
                axes[i].relim()
                axes[i].autoscale_view()
        if a.out:
            time.sleep(0.1)
        else:
            plt.pause(0.1)
            if not plt.fignum_exists(fig.number):
                break
    if a.out:
        fig.tight_layout()
        fig.savefig(a.out, dpi=100)
        print(f"wrote {a.out} ({received} samples in the window)")
    stop.set()
    spinner.join()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
