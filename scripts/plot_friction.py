#!/usr/bin/python3
"""Plots `scara-balance identify friction --plots DIR`: the constant-torque measurements of every repeat and
the breakaway torques (the paper's Fig. 4), and the per-level means with the fitted 5-segment polygon
(Fig. 5), per joint.
Usage: plot_friction.py DIR OUT.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path, newline="") as f:
        lines = (line for line in f if not line.startswith("#"))  # the measurement's provenance comments
        return [{k: (v if k == "kind" else float(v)) for k, v in r.items()} for r in csv.DictReader(lines)]


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_friction.py DIR OUT.png")
    d = sys.argv[1]
    meas, means, poly = rows(f"{d}/measurements.csv"), rows(f"{d}/means.csv"), rows(f"{d}/polygon.csv")
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    for j in (1, 2):
        a4, a5 = ax[0, j - 1], ax[1, j - 1]
        for rep in sorted({int(r["repeat"]) for r in meas}):
            pts = [r for r in meas if r["kind"] == "steady" and r["joint"] == j and r["repeat"] == rep
                   and r["valid"] == 1]
            a4.plot([r["velocity"] for r in pts], [r["torque"] for r in pts], "o", ms=3, label=f"run {rep + 1}")
        brk = [r for r in meas if r["kind"] == "breakaway" and r["joint"] == j and r["valid"] == 1]
        if brk:
            a4.plot([0.0] * len(brk), [r["torque"] for r in brk], "k_", ms=10, label="breakaway (torque ramp)")
        a4.set_title(f"joint {j}: constant-torque measurements (Fig. 4)")
        m = [r for r in means if r["joint"] == j]
        p = [r for r in poly if r["joint"] == j]
        a5.plot([r["velocity"] for r in m], [r["torque"] for r in m], "o", ms=4, label="mean over runs")
        if brk:
            for sign in (-1, 1):
                side = [abs(r["torque"]) for r in brk if r["torque"] * sign > 0]
                if side:
                    a5.plot([0.0], [sign * sum(side) / len(side)], "k^" if sign > 0 else "kv", ms=7,
                            label="mean breakaway" if sign > 0 else None)
        a5.plot([r["velocity"] for r in p], [r["torque"] for r in p], "-s", label="fitted 5-segment polygon")
        a5.set_title(f"joint {j}: polygon (Fig. 5)")
        for a in (a4, a5):
            a.set_xlabel("steady velocity [rad/s]")
            a.set_ylabel("torque [N m]")
            a.grid(True, alpha=0.3)
            a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
