#!/usr/bin/python3
"""Plots `scara-balance experiment limit-cycle` results: the (alpha, dalpha) phase plane at each quantisation
step (Fig. 10 of the paper at 0.003 rad) and the limit cycle's size against the step.
Usage: plot_limit_cycle.py DIR OUT_PHASE.png OUT_SWEEP.png"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: plot_limit_cycle.py DIR OUT_PHASE.png OUT_SWEEP.png")
    d = sys.argv[1]
    phase = defaultdict(lambda: ([], []))
    with open(f"{d}/phase_plane.csv", newline="") as f:
        for r in csv.DictReader(f):
            a, da = phase[float(r["quantization"])]
            a.append(float(r["alpha"]))
            da.append(float(r["dalpha"]))
    with open(f"{d}/limit_cycles.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]

    fig, ax = plt.subplots(1, 2, figsize=(12, 5))
    ref = min(phase, key=lambda q: abs(q - 0.003))
    a, da = phase[ref]
    ax[0].plot(a[-1500:], da[-1500:], lw=0.6)
    ax[0].set_title(f"phase plane (alpha, dalpha), quantisation {ref} rad, last 3 s")
    for q in sorted(phase):
        a, da = phase[q]
        ax[1].plot(a[-1500:], da[-1500:], lw=0.5, label=f"{q:g} rad")
    ax[1].set_title("the same for every quantisation step")
    ax[1].legend(fontsize=7)
    for x in ax:
        x.set_xlabel("alpha [rad]")
        x.set_ylabel("dalpha [rad/s]")
        x.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)

    fig, ax1 = plt.subplots(figsize=(7, 4.5))
    q = [r["quantization"] for r in rows]
    ax1.plot(q, [r["alpha_amplitude"] for r in rows], "o-", label="alpha amplitude [rad]")
    ax1.plot(q, [r["beta_amplitude"] for r in rows], "s-", label="beta amplitude [rad]")
    ax1.plot(q, [r["pivot_rms_error"] for r in rows], "^-", label="pivot rms error [m]")
    ax1.plot(q, q, "k:", label="one quantisation step")
    ax1.set_xlabel("Hall quantisation step [rad]")
    ax1.set_ylabel("amplitude")
    ax2 = ax1.twinx()
    ax2.plot(q, [r["dalpha_amplitude"] for r in rows], "d--", color="tab:red", label="dalpha amplitude [rad/s]")
    ax2.set_ylabel("dalpha amplitude [rad/s]", color="tab:red")
    ax1.legend(loc="upper left", fontsize=8)
    ax1.grid(True, alpha=0.3)
    ax1.set_title("limit cycle size against the tilt resolution (LQR, full plant)")
    fig.tight_layout()
    fig.savefig(sys.argv[3], dpi=110)


if __name__ == "__main__":
    main()
