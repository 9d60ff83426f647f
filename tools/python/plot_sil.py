#!/usr/bin/env python3
"""Plots of an lqdg-sil run, like the LQIR-DG paper's figures (Debian's python3-matplotlib).

    python3 tools/python/plot_sil.py DIR [--title NAME]

Reads DIR/<controller>.csv (lqdg-sil's output) and writes
  DIR/attitude.png   roll, pitch, yaw of every controller against the setpoint
  DIR/rotors.png     the four rotor speeds of every controller
  DIR/compare.png    LQIR-DG against LQR (and LQIR) on the most disturbed axis, with the
                     disturbance torque, the paper's comparison
lqdg-sil runs it after a flight unless --no-plots.
"""
import argparse
import csv
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("python3-matplotlib is not installed (apt-get install python3-matplotlib)")
    sys.exit(3)

ORDER = ["lqdg", "lqir", "lqr", "none"]
LABEL = {"lqdg": "LQIR-DG", "lqir": "LQIR", "lqr": "LQR", "none": "no control"}
STYLE = {"lqdg": "-", "lqir": "--", "lqr": "-.", "none": ":"}
AXES = ["roll", "pitch", "yaw"]


def load(path):
    """The CSV's numeric columns. A recorded flight without ground truth (a real rig's log,
    `lqdg-log csv`) has the truth columns empty: the plots then show what the loop measured
    (roll_meas.., the commanded rotor speeds omega1_cmd..) and no disturbance."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {k: [float(r[k]) if r[k] != "" else math.nan for r in rows]
            for k in rows[0] if k != "state"} if rows else {}
    for truth, measured in [(a, a + "_meas") for a in AXES + ["p", "q", "r"]] + \
            [("omega%d" % i, "omega%d_cmd" % i) for i in range(1, 5)]:
        if truth in cols and all(math.isnan(v) for v in cols[truth]) and measured in cols:
            cols[truth] = cols[measured]
    for a in AXES:
        if "d_" + a in cols:
            cols["d_" + a] = [0.0 if math.isnan(v) else v for v in cols["d_" + a]]
    return cols


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    runs = {}
    for c in ORDER:
        p = os.path.join(a.dir, c + ".csv")
        if os.path.exists(p):
            d = load(p)
            if d:
                runs[c] = d
    if not runs:
        print("no <controller>.csv in " + a.dir)
        return 2
    deg = 180.0 / math.pi
    first = next(iter(runs.values()))

    fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for i, ax_name in enumerate(AXES):
        ax = axs[i]
        for c, d in runs.items():
            ax.plot(d["t"], [v * deg for v in d[ax_name]], STYLE[c], label=LABEL[c], lw=1.2)
        ax.plot(first["t"], [v * deg for v in first[ax_name + "_setpoint"]], "k:", lw=1,
                label="setpoint")
        ax.set_ylabel(ax_name + " (deg)")
        ax.grid(True, alpha=0.3)
    axs[0].legend(loc="upper right", fontsize=8)
    axs[-1].set_xlabel("t (s)")
    fig.suptitle("Attitude, " + a.title)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "attitude.png"), dpi=110)
    plt.close(fig)

    fig, axs = plt.subplots(len(runs), 1, figsize=(9, 2.2 * len(runs) + 1), sharex=True,
                            squeeze=False)
    for k, (c, d) in enumerate(runs.items()):
        ax = axs[k][0]
        for r in range(1, 5):
            ax.plot(d["t"], [v * 60 / (2 * math.pi) for v in d["omega%d" % r]], lw=1,
                    label="rotor %d" % r)
        ax.set_ylabel(LABEL[c] + " (rpm)")
        ax.grid(True, alpha=0.3)
    axs[0][0].legend(loc="upper right", fontsize=8, ncol=4)
    axs[-1][0].set_xlabel("t (s)")
    fig.suptitle("Rotor speeds, " + a.title)
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "rotors.png"), dpi=110)
    plt.close(fig)

    # The axis with the largest disturbance energy (pitch when there is none).
    energy = [sum(v * v for v in first["d_" + n]) for n in AXES]
    axis = AXES[max(range(3), key=lambda i: energy[i])] if max(energy) > 0 else "pitch"
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True,
                                   gridspec_kw={"height_ratios": [3, 1]})
    for c in ["lqdg", "lqir", "lqr"]:
        if c in runs:
            d = runs[c]
            ax1.plot(d["t"], [v * deg for v in d[axis]], STYLE[c], label=LABEL[c], lw=1.3)
    ax1.plot(first["t"], [v * deg for v in first[axis + "_setpoint"]], "k:", lw=1,
             label="setpoint")
    ax1.set_ylabel(axis + " (deg)")
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(first["t"], first["d_" + axis], "r-", lw=1)
    ax2.set_ylabel("disturbance (N m)")
    ax2.set_xlabel("t (s)")
    ax2.grid(True, alpha=0.3)
    fig.suptitle("LQIR-DG against LQR on %s, %s" % (axis, a.title))
    fig.tight_layout()
    fig.savefig(os.path.join(a.dir, "compare.png"), dpi=110)
    plt.close(fig)
    print("plots: %s/{attitude,rotors,compare}.png" % a.dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
