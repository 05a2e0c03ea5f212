#!/usr/bin/python3
"""Plots one `scara-balance run` log: tilt (true and estimated), pivot error, torques.
Usage: plot_run.py LOG.csv OUT.png TITLE"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: plot_run.py LOG.csv OUT.png TITLE")
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    d = {k: [float(r[k]) for r in rows] for k in rows[0] if k not in ("events", "law")}
    t = d["t"]
    fig, ax = plt.subplots(3, 1, figsize=(10, 9), sharex=True)
    ax[0].plot(t, d["alpha"], label="alpha (true)")
    ax[0].plot(t, d["beta"], label="beta (true)")
    ax[0].plot(t, d["est_alpha"], lw=0.5, alpha=0.6, label="alpha (estimate)")
    ax[0].plot(t, d["est_beta"], lw=0.5, alpha=0.6, label="beta (estimate)")
    ax[0].set_ylabel("tilt [rad]")
    ax[1].plot(t, d["pivot_error"], label="|pivot - x0|")
    ax[1].axhline(0.01, color="k", ls=":", label="1 cm")
    ax[1].set_ylabel("pivot error [m]")
    ax[2].plot(t, d["tau1"], lw=0.6, label="tau1")
    ax[2].plot(t, d["tau2"], lw=0.6, label="tau2")
    ax[2].set_ylabel("joint torque [N m]")
    ax[2].set_xlabel("t [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8, loc="upper right")
    fig.suptitle(sys.argv[3])
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
