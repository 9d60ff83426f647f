#!/usr/bin/env python3
"""Plots of an lqdg-sweep report (run by lqdg-sweep; Debian's python3-matplotlib).

  plot_sweep.py DIR     reads DIR/sweep.json, writes DIR/boxplots.png and DIR/cdf.png

boxplots.png: per metric (settling time, overshoot, |steady-state error|, peak deviation) the
distribution over the flights of each controller, worst axis per flight, with the spec's limit
dashed. cdf.png: the empirical CDFs of the same, one line per controller.
"""
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

METRICS = [("settling_time_s", "settling time (s)", "settle_s", 1.0),
           ("overshoot_pct", "overshoot (%)", "overshoot_pct", 1.0),
           ("steady_state_error_rad", "|steady-state error| (mrad)", "sse_rad", 1e3),
           ("peak_deviation_rad", "peak deviation (mrad)", "peak_rad", 1e3)]


def worst_axis(flight, key, scale):
    vals = [flight["axes"][a][key] for a in ("roll", "pitch", "yaw")]
    vals = [abs(v) * scale for v in vals if v is not None]
    return max(vals) if vals else None


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_sweep.py DIR")
    d = pathlib.Path(sys.argv[1])
    rep = json.loads((d / "sweep.json").read_text())
    ctrls = rep["options"]["controllers"]
    spec = rep["spec"]
    data = {m[0]: {c: [] for c in ctrls} for m in METRICS}
    for f in rep["flights"]:
        if not f["flew"]:
            continue
        for key, _, _, scale in METRICS:
            v = worst_axis(f, key, scale)
            if v is not None:
                data[key][f["controller"]].append(v)
    title = f"{rep['scenario']}: {rep['options']['draws']} drawn rigs, seed {rep['options']['seed']}"
    for kind in ("box", "cdf"):
        fig, axes = plt.subplots(1, len(METRICS), figsize=(4 * len(METRICS), 3.6))
        for ax, (key, label, spec_key, scale) in zip(axes, METRICS):
            series = [data[key][c] for c in ctrls]
            if kind == "box":
                ax.boxplot([s if s else [float("nan")] for s in series], labels=ctrls, whis=(5, 95),
                           showfliers=True, flierprops=dict(markersize=2))
            else:
                for c, s in zip(ctrls, series):
                    s = sorted(s)
                    if s:
                        ax.step(s, [(i + 1) / len(s) for i in range(len(s))], where="post", label=c)
                ax.set_ylabel("fraction of flights")
                ax.legend(fontsize=8)
            limit = spec.get(spec_key, 0) * scale
            if limit > 0:
                (ax.axhline if kind == "box" else ax.axvline)(limit, ls="--", color="gray", lw=1)
            ax.set_title(label, fontsize=9)
            ax.grid(alpha=0.3)
        fig.suptitle(title + (" (worst axis per flight; whiskers 5-95 %)" if kind == "box" else ""),
                     fontsize=10)
        fig.tight_layout()
        out = d / ("boxplots.png" if kind == "box" else "cdf.png")
        fig.savefig(out, dpi=90)
        plt.close(fig)
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
