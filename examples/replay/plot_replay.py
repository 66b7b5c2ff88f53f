#!/usr/bin/env python3
"""Plots gust_replay's CSV (docs/replay.md): the external force estimate per world axis with its
±2σ band, the external torque, and the health state over time, as a PNG (matplotlib).

    python3 examples/replay/plot_replay.py flight_replay.csv flight.png [--truth truth.csv]

--truth adds a t,f_x,f_y,f_z file (e.g. a simulator's true force) as dashed lines."""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HEALTH = ["uninitialized", "converging", "healthy", "degraded", "fault"]


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_replay: {path} has no rows")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--truth")
    ap.add_argument("--title", default=None)
    a = ap.parse_args()
    rows = read(a.csv)
    t = [float(r["t"]) for r in rows]
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True, gridspec_kw={"height_ratios": [3, 2, 1]})
    colors = ["tab:blue", "tab:green", "tab:red"]
    for i, axis in enumerate("xyz"):
        f = [float(r["f_" + axis]) for r in rows]
        s = [float(r["f_sigma_" + axis]) for r in rows]
        ax[0].plot(t, f, color=colors[i], lw=1, label=f"f_{axis}")
        ax[0].fill_between(t, [a_ - 2 * b for a_, b in zip(f, s)], [a_ + 2 * b for a_, b in zip(f, s)],
                           color=colors[i], alpha=0.15, lw=0)
        ax[1].plot(t, [float(r["tau_" + axis]) for r in rows], color=colors[i], lw=1, label=f"tau_{axis}")
    if a.truth:
        tr = read(a.truth)
        tt = [float(r["t"]) for r in tr]
        for i, axis in enumerate("xyz"):
            ax[0].plot(tt, [float(r["f_" + axis]) for r in tr], "--", color=colors[i], lw=1, label=f"true f_{axis}")
    ax[0].set_ylabel("external force [N]\n(world ENU, ±2σ)")
    ax[1].set_ylabel("external torque [N m]\n(body FLU)")
    ax[2].step(t, [HEALTH.index(r["health"]) for r in rows], where="post", color="k", lw=1)
    ax[2].set_yticks(range(len(HEALTH)))
    ax[2].set_yticklabels(HEALTH)
    ax[2].set_xlabel("log time [s]")
    for x in ax[:2]:
        x.legend(loc="upper right", ncol=3, fontsize=8)
        x.grid(alpha=0.3)
    ax[0].set_title(a.title or a.csv)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
