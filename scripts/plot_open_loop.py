#!/usr/bin/python3
"""Plots open-loop runs of `scara-balance simulate` side by side: joint angles, tilt, torques and friction,
and the pivot path. Usage: plot_open_loop.py IDEAL.csv PLANT.csv OUT.png  (Debian's /usr/bin/python3)."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot_open_loop.py: {path}: no rows")
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: plot_open_loop.py IDEAL.csv PLANT.csv OUT.png")
    runs = {"ideal plant": load(sys.argv[1]), "full plant": load(sys.argv[2])}
    fig, ax = plt.subplots(2, 3, figsize=(15, 8))
    styles = {"ideal plant": "-", "full plant": "--"}
    for name, d in runs.items():
        ls = styles[name]
        ax[0, 0].plot(d["t"], d["q1"], ls, label=f"q1 ({name})")
        ax[0, 0].plot(d["t"], d["q2"], ls, label=f"q2 ({name})")
        ax[0, 1].plot(d["t"], d["alpha"], ls, label=f"alpha ({name})")
        ax[0, 1].plot(d["t"], d["beta"], ls, label=f"beta ({name})")
        ax[0, 2].plot(d["ee_x"], d["ee_y"], ls, label=f"pivot ({name})")
        ax[1, 0].plot(d["t"], d["dq1"], ls, label=f"dq1 ({name})")
        ax[1, 0].plot(d["t"], d["dq2"], ls, label=f"dq2 ({name})")
        ax[1, 2].plot(d["t"], d["normal_force"], ls, label=f"notch normal force ({name})")
    plant = runs["full plant"]
    ax[1, 1].step(plant["t"], plant["tau1"], where="post", label="tau1 command")
    ax[1, 1].step(plant["t"], plant["tau2"], where="post", label="tau2 command")
    ax[1, 1].plot(plant["t"], plant["friction1"], label="friction 1 (full plant)")
    ax[1, 1].plot(plant["t"], plant["friction2"], label="friction 2 (full plant)")
    labels = [("t [s]", "joint angle [rad]"), ("t [s]", "tilt [rad]"), ("x [m]", "y [m]"),
              ("t [s]", "joint rate [rad/s]"), ("t [s]", "torque [N m]"), ("t [s]", "force [N]")]
    for a, (xl, yl) in zip(ax.flat, labels):
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    ax[0, 2].set_aspect("equal", adjustable="datalim")
    fig.suptitle("Open loop: the same torque pulses on the ideal and on the full plant (the pendulum falls)")
    fig.tight_layout()
    fig.savefig(sys.argv[3], dpi=110)


if __name__ == "__main__":
    main()
