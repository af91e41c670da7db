"""plot_bag.py BAG [BAG ...] [--out PNG] [--labels A B ...] [--buses 800.a 890.a ...]

The thesis's figure layout from t2grid bags - stator voltage, active and reactive power, DC link
voltage, rotor current; and, for the feeder cases, one panel per bus phase of --buses (default
800.a, 848.a, 890.a) from /grid/buses - with several bags (PI / type-1 / type-2 of one
scenario) overlaid. Without --out the figure opens in a window."""

import argparse
import math
from pathlib import Path

from t2grid_py.bag import read_topics

PANELS = [
    ("stator voltage [pu]", lambda m: m.stator_voltage_pu),
    ("active power to the grid [pu]", lambda m: m.total_p_pu),
    ("stator reactive power [pu]", lambda m: m.stator_q_pu),
    ("DC link voltage [pu]", lambda m: m.dc_link_pu),
    ("rotor current [pu]", lambda m: math.hypot(m.rotor_current_d_pu, m.rotor_current_q_pu)),
]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bags", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, help="write a PNG instead of opening a window")
    ap.add_argument("--labels", nargs="+", help="legend labels, one per bag (default: the bag names)")
    ap.add_argument("--buses", nargs="+", default=["800.a", "848.a", "890.a"], help="bus phases of /grid/buses to plot")
    a = ap.parse_args(argv)
    if a.labels and len(a.labels) != len(a.bags):
        ap.error(f"--labels: {len(a.labels)} labels for {len(a.bags)} bags")
    import matplotlib

    if a.out:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = [read_topics(b, ["/dfig/state", "/grid/buses"]) for b in a.bags]
    has_buses = any(d["/grid/buses"] for d in data)
    panels = PANELS + ([(f"bus {b} voltage [pu]", b) for b in a.buses] if has_buses else [])
    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(9, 2.0 * len(panels)))
    for i, (title, f) in enumerate(panels):
        ax = axes[i]
        for bag, label, d in zip(a.bags, a.labels or [b.name for b in a.bags], data):
            if callable(f):
                if not d["/dfig/state"]:
                    raise SystemExit(f"{bag}: no /dfig/state messages")
                ax.plot([t for t, _ in d["/dfig/state"]], [f(m) for _, m in d["/dfig/state"]], label=label, lw=0.9)
            elif d["/grid/buses"]:
                names = list(d["/grid/buses"][0][1].names)
                if f not in names:
                    raise SystemExit(f"{bag}: /grid/buses has no {f} (it has {', '.join(names[:6])} ...)")
                k = names.index(f)
                ax.plot([t for t, _ in d["/grid/buses"]], [m.v_pu[k] for _, m in d["/grid/buses"]], label=label, lw=0.9)
        ax.set_ylabel(title, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower right")
    axes[-1].set_xlabel("time [s] (simulation)")
    fig.tight_layout()
    if a.out:
        fig.savefig(a.out, dpi=110)
        print(f"wrote {a.out}")
    else:
        plt.show()


if __name__ == "__main__":
    main()
