#!/usr/bin/python3
"""Plots `scara-balance identify inertia --plots DIR`: the relative error of each identified base inertial
parameter against the added angle noise (with the fit's 1-sigma), and the noise-free case.
Usage: plot_inertia.py DIR OUT.png"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

NAMES = ["theta1 = I1+m1 lc1^2+m2 l1^2+n1^2 Jr1", "theta2 = I2+m2 lc2^2", "theta3 = m2 l1 lc2",
         "theta4 = n2^2 Jr2 (rotor 2)"]


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_inertia.py DIR OUT.png")
    with open(f"{sys.argv[1]}/noise_sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    exact = [r for r in rows if r["sensing"] == "exact"]
    enc = [r for r in rows if r["sensing"] == "encoder"]
    x = [max(float(r["noise"]), 1e-5) for r in enc]
    fig, ax = plt.subplots(figsize=(9, 5))
    for i in range(4):
        err = [100 * abs(float(r[f"err{i + 1}"])) for r in enc]
        theta = [float(r[f"theta{i + 1}"]) for r in enc]
        sd = [100 * float(r[f"std{i + 1}"]) / (t / (1 + float(r[f"err{i + 1}"]))) for r, t in zip(enc, theta)]
        line, = ax.plot(x, err, "o-", label=NAMES[i])
        ax.plot(x, sd, ":", color=line.get_color())
        if exact:
            ax.plot([5e-6], [100 * abs(float(exact[0][f"err{i + 1}"]))], "*", ms=10, color=line.get_color())
    ax.axhline(2.0, color="k", lw=0.8, ls="--")
    ax.text(6e-6, 2.2, "2 %", fontsize=8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("white noise added to the encoder angles [rad]  (stars: exact angles; 1e-5: encoder only)")
    ax.set_ylabel("|relative error| [%]  (dotted: fit's 1-sigma)")
    ax.set_title("Base inertial parameters identified on the plant")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
