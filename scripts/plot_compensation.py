#!/usr/bin/python3
"""Plots `scara-balance experiment compensation --plots DIR` in the style of the paper's Fig. 7: demanded
(ddq_s) and real (ddq) joint accelerations without friction compensation, with the polygon and with the
plant's true friction law. Usage: plot_compensation.py DIR OUT.png"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_compensation.py DIR OUT.png")
    d = sys.argv[1]
    with open(f"{d}/compensation.csv", newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    with open(f"{d}/summary.json") as f:
        summary = json.load(f)
    dev = {c["friction"]: c["mean_relative_deviation"] for c in summary["cases"]}
    window = [r for r in rows if 2.0 <= r["t"] <= 5.0]
    t = [r["t"] for r in window]
    titles = {"none": "no friction compensation", "polygon": "friction polygon",
              "true_law": "plant's true friction law"}
    # The cases the run had (on a robot over the link there is no true law to compare with).
    cases = [(key, titles[key]) for key in ("none", "polygon", "true_law") if key in dev]
    fig, ax = plt.subplots(2, len(cases), figsize=(5 * len(cases), 7), sharex=True, squeeze=False)
    for j in (1, 2):
        for c, (key, title) in enumerate(cases):
            a = ax[j - 1, c]
            a.plot(t, [r[f"ddq{j}_{key}"] for r in window], lw=0.8, label="real ddq")
            a.plot(t, [r[f"ddq_s{j}_{key}"] for r in window], "k--", lw=1.2, label="demanded ddq_s")
            a.set_title(f"joint {j}, {title}: mean deviation {100 * dev[key][j - 1]:.1f} %", fontsize=10)
            a.set_ylabel("joint acceleration [rad/s^2]")
            a.grid(True, alpha=0.3)
            if j == 2:
                a.set_xlabel("t [s]")
            a.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
