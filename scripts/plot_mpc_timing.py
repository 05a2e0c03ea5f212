#!/usr/bin/python3
"""Plots the NMPC solve-time distribution written by build/benchmarks/mpc_timing (mpc_solve_times.csv):
per scenario and configuration (baseline / current / cold / threaded) the empirical distribution against the 2 ms sample period.
Usage: plot_mpc_timing.py DIR OUT.png"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_mpc_timing.py DIR OUT.png")
    d = sys.argv[1]
    with open(f"{d}/mpc_solve_times.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    with open(f"{d}/mpc_timing.json") as f:
        info = json.load(f)
    T = 1e3 * info["sample_period"]
    fig, ax = plt.subplots(1, 2, figsize=(13, 5))
    for (scenario, config) in sorted({(r["scenario"], r["config"]) for r in rows}):
        sel = [r for r in rows if r["scenario"] == scenario and r["config"] == config]
        t = sorted(1e3 * float(r["solve_time"]) for r in sel)
        it = [int(r["iterations"]) for r in sel]
        n = len(t)
        ax[0].plot(t, [100.0 * (i + 1) / n for i in range(n)], label=f"{scenario}, {config}")
        ax[1].hist(it, bins=range(0, max(it) + 2), histtype="step", label=f"{scenario}, {config}")
    ax[0].axvline(T, color="k", ls="--", lw=1)
    ax[0].text(T * 1.05, 5, "sample period", fontsize=8)
    ax[0].axvline(1.0, color="r", ls=":", lw=1)
    ax[0].text(1.05, 15, "target p99", fontsize=8, color="r")
    ax[0].set_xscale("log")
    ax[0].set_xlabel("solve time [ms] (wall clock)")
    ax[0].set_ylabel("solves at or below [%]")
    ax[0].set_title(f"NMPC, baseline N = 25 x 0.03 s, current N = {info['horizon']}, {info['solver']}, "
                    f"{info['machine']['cpu']}", fontsize=8)
    ax[1].set_xlabel("Ipopt iterations per solve")
    ax[1].set_ylabel("solves")
    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
