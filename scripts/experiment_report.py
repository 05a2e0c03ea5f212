#!/usr/bin/env python3
"""The report of a campaign folder (`scara-balance experiment report DIR` runs this with Debian's python3).

Reads DIR/experiment.yaml (the question, the figures) and DIR/results.json (one row per case, written by
`experiment run` or `experiment merge`), the finished cases' log.csv and robot.yaml, and writes
DIR/report.md with its figures in DIR/figures/: the question, the campaign's facts, one table with the
median and the spread (min..max) over seeds of every metric per controller and grid point, the failed cases,
and the figures the experiment file asks for (docs/experiments.md "Report").

Usage: experiment_report.py DIR
       experiment_report.py --combined FILE DIR...   (the folders' reports, already written, joined into FILE
                                                     with the figures' links relative to FILE)
"""
import csv
import json
import math
import os
import sys
from collections import OrderedDict, defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

# Metrics shown as a count of cases out of the group rather than a median.
FLAGS = ("balanced", "fell")
# Units and scales for the table: metric -> (heading unit, factor).
UNITS = {
    "fall_time": ("s", 1), "duration": ("s", 1), "pivot_settling_time": ("s", 1),
    "final_pivot_error": ("mm", 1e3), "rms_pivot_error": ("mm", 1e3), "max_tilt": ("mrad", 1e3),
    "rms_tilt": ("mrad", 1e3), "limit_cycle_alpha": ("mrad", 1e3), "limit_cycle_beta": ("mrad", 1e3),
    "max_workspace_violation": ("mm", 1e3), "peak_torque_1": ("N m", 1), "peak_torque_2": ("N m", 1),
    "rms_torque_1": ("N m", 1), "rms_torque_2": ("N m", 1), "solve_time_median": ("ms", 1e3),
    "solve_time_p99": ("ms", 1e3), "solve_time_max": ("ms", 1e3), "compute_time_median": ("ms", 1e3),
    "compute_time_p99": ("ms", 1e3),
}


def save(fig, path):
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if v == 0:
        return "0"
    if abs(v) >= 10 ** digits:
        return f"{v:.0f}"  # whole numbers rather than 1.5e+02
    return f"{v:.{digits}g}"


def scaled(metric, v):
    return None if v is None else v * UNITS.get(metric, ("", 1))[1]


def heading(metric):
    unit = UNITS.get(metric, ("", 1))[0]
    return f"{metric} ({unit})" if unit else metric


def load(folder):
    with open(os.path.join(folder, "results.json")) as f:
        results = json.load(f)
    with open(os.path.join(folder, "experiment.yaml")) as f:
        experiment = yaml.safe_load(f)
    return experiment, results


def groups(rows, paths):
    """Rows by (controller, grid point), over seeds, in the cases' order."""
    out = OrderedDict()
    for r in rows:
        key = (r["controller"],) + tuple(r["parameters"][p] for p in paths)
        out.setdefault(key, []).append(r)
    return out


def summary_table(results):
    paths, metrics = results["sweep_paths"], results["metrics"]
    lines = ["| controller | " + " | ".join(f"`{p}`" for p in paths) + (" | " if paths else "") + "seeds | "
             + " | ".join(heading(m) for m in metrics) + " |",
             "|---" * (2 + len(paths) + len(metrics)) + "|"]
    for key, rows in groups(results["rows"], paths).items():
        ok = [r for r in rows if r["status"] == "ok"]
        cells = []
        for m in metrics:
            values = [r["metrics"][m] for r in ok if r["metrics"][m] is not None]
            if m in FLAGS:
                cells.append(f"{sum(1 for v in values if v)}/{len(ok)}" if ok else "-")
            elif not values:
                cells.append("-")
            else:
                v = [scaled(m, x) for x in values]
                med = float(np.median(v))
                cells.append(fmt(med) if len(v) == 1 or min(v) == max(v) else f"{fmt(med)} ({fmt(min(v))}..{fmt(max(v))})")
        seeds = f"{len(ok)}" + (f" (+{len(rows) - len(ok)} failed)" if len(ok) < len(rows) else "")
        lines.append("| " + " | ".join(list(key)) + " | " + seeds + " | " + " | ".join(cells) + " |")
    return lines


def controllers_of(results):
    seen = []
    for r in results["rows"]:
        if r["controller"] not in seen:
            seen.append(r["controller"])
    return seen


def mean_over(rows, metric):
    v = [r["metrics"][metric] for r in rows if r["status"] == "ok" and r["metrics"][metric] is not None]
    return float(np.mean(v)) if v else float("nan")


def axis_values(rows, path):
    """The values of a swept path as they appear: sorted by value when all are numbers, else in the file's order."""
    seen = []
    for r in rows:
        if r["parameters"][path] not in seen:
            seen.append(r["parameters"][path])
    if all(number(v) is not None for v in seen):
        seen.sort(key=number)
    return seen


def heatmap(results, fig_spec, out_png):
    """Cells in index space (uneven or word-valued axes get one column each), labelled with the values."""
    x, y, metric = fig_spec["x"], fig_spec["y"], fig_spec["metric"]
    names = controllers_of(results)
    rows = results["rows"]
    xs, ys = axis_values(rows, x), axis_values(rows, y)
    flag = metric in FLAGS
    values = {}
    for name in names:
        grid = np.full((len(ys), len(xs)), np.nan)
        cell = defaultdict(list)
        for r in rows:
            if r["controller"] == name:
                cell[(r["parameters"][y], r["parameters"][x])].append(r)
        for (yv, xv), rs in cell.items():
            v = mean_over(rs, metric)
            grid[ys.index(yv), xs.index(xv)] = v if flag else scaled(metric, v)
        values[name] = grid
    finite = [g[np.isfinite(g)] for g in values.values()]
    lo = 0.0 if flag else min((f.min() for f in finite if f.size), default=0.0)
    hi = 1.0 if flag else max((f.max() for f in finite if f.size), default=1.0)
    if hi <= lo:
        hi = lo + 1
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names) + 1, 3.8), squeeze=False,
                             layout="constrained")
    for ax, name in zip(axes[0], names):
        im = ax.imshow(values[name], origin="lower", aspect="auto", vmin=lo, vmax=hi, cmap="viridis")
        ax.set_xticks(range(len(xs)), xs, fontsize=7, rotation=45 if len(xs) > 8 else 0)
        ax.set_yticks(range(len(ys)), ys, fontsize=7)
        ax.set_title(name)
        ax.set_xlabel(x)
        if ax is axes[0][0]:
            ax.set_ylabel(y)
        if len(xs) * len(ys) <= 150:  # the values in the cells, where they fit
            for j in range(len(ys)):
                for i in range(len(xs)):
                    v = values[name][j, i]
                    if np.isfinite(v):
                        ax.text(i, j, fmt(v, 2), ha="center", va="center", fontsize=6,
                                color="w" if (v - lo) < 0.5 * (hi - lo) else "k")
    fig.colorbar(im, ax=axes[0].tolist(), label=("fraction " + metric) if flag else heading(metric))
    fig.suptitle(fig_spec["title"])
    save(fig, out_png)
    return values, xs, ys


def lines_plot(results, fig_spec, out_png):
    x, metric = fig_spec["x"], fig_spec["metric"]
    rows = results["rows"]
    others = [p for p in results["sweep_paths"] if p != x]
    values = axis_values(rows, x)
    numeric = all(number(v) is not None for v in values)
    position = {v: (number(v) if numeric else i) for i, v in enumerate(values)}
    series = OrderedDict()
    for r in rows:
        label = r["controller"] + "".join(f", {p.split('.')[-1]}={r['parameters'][p]}" for p in others)
        series.setdefault(label, defaultdict(list))[r["parameters"][x]].append(r)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for label, by_x in series.items():
        keys = [v for v in values if v in by_x]
        xs = [position[v] for v in keys]
        med, low, high = [], [], []
        for xv in keys:
            v = [scaled(metric, r["metrics"][metric]) for r in by_x[xv]
                 if r["status"] == "ok" and r["metrics"][metric] is not None]
            if metric in FLAGS:
                v = [float(np.mean(v))] if v else []
            med.append(float(np.median(v)) if v else np.nan)
            low.append(min(v) if v else np.nan)
            high.append(max(v) if v else np.nan)
        line, = ax.plot(xs, med, marker="o", label=label)
        ax.fill_between(xs, low, high, color=line.get_color(), alpha=0.2)
    if not numeric:
        ax.set_xticks(range(len(values)), values)
    ax.set_xlabel(x)
    ax.set_ylabel(("fraction " + metric) if metric in FLAGS else heading(metric))
    ax.set_title(fig_spec["title"])
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    save(fig, out_png)


def read_log(folder, case):
    path = os.path.join(folder, "cases", case, "log.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        reader = csv.DictReader(f)
        cols = defaultdict(list)
        for row in reader:
            for k, v in row.items():
                if k not in ("events", "law"):
                    cols[k].append(float(v))
    return {k: np.array(v) for k, v in cols.items()}


def representative(results):
    """Per controller: its case at the grid's middle point with the file's first seed, when it finished."""
    rows = results["rows"]
    if not rows:
        return OrderedDict()
    points = []
    for r in rows:
        key = tuple(r["parameters"][p] for p in results["sweep_paths"])
        if key not in points:
            points.append(key)
    middle = points[len(points) // 2]
    first_seed = rows[0]["seed"]
    out = OrderedDict()
    for name in controllers_of(results):
        for r in rows:
            if (r["controller"] == name and r["seed"] == first_seed and r["status"] == "ok"
                    and tuple(r["parameters"][p] for p in results["sweep_paths"]) == middle):
                out[name] = r
    return out


def describe(r):
    return ", ".join(f"{p}={v}" for p, v in r["parameters"].items()) + f", seed {r['seed']} ({r['case']})"


def responses(folder, results, fig_spec, out_png):
    picks = representative(results)
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.0), sharex=True)
    for name, r in picks.items():
        log = read_log(folder, r["case"])
        if log is None:
            continue
        line, = axes[0].plot(log["t"], log["alpha"], label=f"{name}: alpha")
        axes[0].plot(log["t"], log["beta"], "--", color=line.get_color(), label=f"{name}: beta")
        axes[1].plot(log["t"], 1e3 * log["pivot_error"], color=line.get_color(), label=name)
        axes[2].plot(log["t"], log["tau1"], color=line.get_color(), label=f"{name}: tau1")
        axes[2].plot(log["t"], log["tau2"], ":", color=line.get_color(), label=f"{name}: tau2")
    axes[0].set_ylabel("tilt (rad)")
    axes[1].set_ylabel("pivot error (mm)")
    axes[2].set_ylabel("torque (N m)")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(fig_spec["title"])
    save(fig, out_png)
    return picks


def workspace(folder, results, fig_spec, out_png):
    rows = [r for r in results["rows"] if r["status"] == "ok"]
    if not rows:
        return False
    names = [n for n in controllers_of(results) if any(r["controller"] == n for r in rows)]
    fig, axes = plt.subplots(1, len(names), figsize=(4.5 * len(names), 4.5), squeeze=False)
    for ax, name in zip(axes[0], names):
        mine = [r for r in rows if r["controller"] == name]
        with open(os.path.join(folder, "cases", mine[0]["case"], "robot.yaml")) as f:
            ws = yaml.safe_load(f)["workspace"]  # this panel's first case's limits
        bx, by = ws["box"]["x"], ws["box"]["y"]
        ax.add_patch(plt.Rectangle((bx[0], by[0]), bx[1] - bx[0], by[1] - by[0], fill=False, color="k", lw=1))
        phi = np.linspace(-math.pi, math.pi, 400)
        for radius in ws["reach"]:
            ax.plot(radius * np.cos(phi), radius * np.sin(phi), color="0.5", lw=0.8)
        seed = mine[0]["seed"]
        px, py = [], []
        for r in mine:
            if r["seed"] != seed:
                continue
            log = read_log(folder, r["case"])
            if log is not None:
                ax.plot(log["pivot_x"], log["pivot_y"], lw=0.8)
                px += [log["pivot_x"].min(), log["pivot_x"].max()]
                py += [log["pivot_y"].min(), log["pivot_y"].max()]
        if px:  # zoomed on the paths, 8 cm around them, so that the limits near them show
            cx, cy = 0.5 * (min(px) + max(px)), 0.5 * (min(py) + max(py))
            half = 0.5 * max(max(px) - min(px), max(py) - min(py)) + 0.08
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(cy - half, cy + half)
        ax.set_aspect("equal")
        ax.set_title(f"{name} (seed {seed})")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.suptitle(fig_spec["title"] + ": the pivot seen from above, box and reach drawn")
    save(fig, out_png)
    return True


def phase_plane(folder, results, fig_spec, out_png):
    picks = representative(results)
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    for name, r in picks.items():
        log = read_log(folder, r["case"])
        if log is not None:
            ax.plot(log["alpha"], log["dalpha"], lw=0.8, label=name)
    ax.set_xlabel("alpha (rad)")
    ax.set_ylabel("dalpha (rad/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(fig_spec["title"])
    save(fig, out_png)
    return picks


def solve_times(folder, results, fig_spec, out_png):
    """Per controller, box plots over the cases of the solve-time quantiles as multiples of each case's period."""
    quantiles = [q for q in ("solve_time_median", "solve_time_p99", "solve_time_max") if q in results["metrics"]]
    rows = [r for r in results["rows"] if r["status"] == "ok"
            and any(r["metrics"].get(q) is not None for q in quantiles)]
    names = [n for n in controllers_of(results) if any(r["controller"] == n for r in rows)]
    if not names:
        return False
    period = {}
    for r in rows:
        with open(os.path.join(folder, "cases", r["case"], "robot.yaml")) as f:
            period[r["case"]] = float(yaml.safe_load(f)["control"]["sample_period"])
    fig, ax = plt.subplots(figsize=(1.8 * len(names) + 3, 4.0))
    data, labels = [], []
    for name in names:
        for q in quantiles:
            v = [r["metrics"][q] / period[r["case"]] for r in rows
                 if r["controller"] == name and r["metrics"][q] is not None]
            if v:
                data.append(v)
                labels.append(f"{name}\n{q.split('_')[-1]}")
    ax.boxplot(data, labels=labels)
    ax.axhline(1.0, color="r", lw=0.8, label="one sample period")
    ax.set_yscale("log")
    ax.set_ylabel("solve time / sample period, per case")
    ax.legend(fontsize=7)
    ax.set_title(fig_spec["title"])
    plt.setp(ax.get_xticklabels(), fontsize=7)
    save(fig, out_png)
    return True


def combined(target, folders):
    base = os.path.dirname(os.path.abspath(target))
    md = ["# The experiment suite", "", "One section per campaign folder; each folder's own report.md holds the "
          "same with its figures.", ""]
    for folder in folders:
        with open(os.path.join(folder, "report.md")) as f:
            text = f.read()
        rel = os.path.relpath(os.path.abspath(folder), base)
        text = text.replace("](figures/", f"]({rel}/figures/")
        md += ["#" + line if line.startswith("#") else line for line in text.split("\n")] + [""]
    tmp = target + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(md))
    os.replace(tmp, target)


def main():
    if len(sys.argv) >= 4 and sys.argv[1] == "--combined":
        combined(sys.argv[2], sys.argv[3:])
        return
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    experiment, results = load(folder)
    figures = os.path.join(folder, "figures")
    os.makedirs(figures, exist_ok=True)
    rows = results["rows"]
    failed = [r for r in rows if r["status"] != "ok"]
    nondeterministic = sorted({r["controller"] for r in rows if not r["deterministic"]})
    md = [f"# {results['experiment']}", "", f"**Question.** {experiment['question']}", "",
          f"Cases: {results['cases_finished']} finished of {results['cases_in_folder']}"
          f" ({len(failed)} failed, crashed or timed out), {len(controllers_of(results))} controllers, "
          f"seeds {sorted({r['seed'] for r in rows})}; revision `{results['revision']}`, cases "
          f"`{results['fingerprint']}`."
          + (" Interrupted: the campaign is not complete." if results.get("interrupted") else ""), ""]
    if nondeterministic:
        md += [f"Runs on the wall clock (results vary from run to run): {', '.join(nondeterministic)}.", ""]
    finished = any(r["status"] == "ok" for r in rows)
    for i, spec in enumerate(experiment.get("report") or []):
        png = f"figure_{i}_{spec['plot']}.png"
        path = os.path.join(figures, png)
        md += [f"## {spec['title']}", ""]
        if not finished:
            md += ["No case finished: nothing to draw.", ""]
        elif spec["plot"] == "heatmap":
            values, xs, ys = heatmap(results, spec, path)
            md += [f"![{spec['title']}](figures/{png})", ""]
            flag = spec["metric"] in FLAGS
            what = f"fraction of cases {spec['metric']}" if flag else f"mean {heading(spec['metric'])}"
            md += [f"Cells: {what} over seeds, rows `{spec['y']}`, columns `{spec['x']}`.", ""]
            for name, grid in values.items():
                md += [f"{name}:", "", "| " + spec["y"] + " \\ " + spec["x"] + " | " + " | ".join(xs) + " |",
                       "|---" * (len(xs) + 1) + "|"]
                for j, yv in enumerate(ys):
                    md.append(f"| {yv} | " + " | ".join(fmt(v, 2) for v in grid[j]) + " |")
                md.append("")
        elif spec["plot"] == "lines":
            lines_plot(results, spec, path)
            md += [f"![{spec['title']}](figures/{png})", "",
                   f"Median over seeds (band: min..max) of `{spec['metric']}` against `{spec['x']}`.", ""]
        elif spec["plot"] in ("responses", "phase_plane"):
            picks = (responses if spec["plot"] == "responses" else phase_plane)(folder, results, spec, path)
            md += [f"![{spec['title']}](figures/{png})", "", "Cases shown (the grid's middle point, the first "
                   "seed; a controller whose case there did not finish is left out): " +
                   ("; ".join(f"{n}: {describe(r)}" for n, r in picks.items()) or "none") + ".", ""]
        elif spec["plot"] == "workspace":
            if workspace(folder, results, spec, path):
                md += [f"![{spec['title']}](figures/{png})", ""]
        elif spec["plot"] == "solve_times":
            if solve_times(folder, results, spec, path):
                md += [f"![{spec['title']}](figures/{png})", "",
                       "Per case: the median, p99 and maximum solve time of the NMPC's solves, over the case's "
                       "sample period.", ""]
            else:
                md += ["No NMPC solves in this campaign.", ""]
    md += ["## All cases", "", "Median over seeds, (min..max) where the seeds differ; balanced and fell as "
           "cases out of the finished ones.", ""] + summary_table(results) + [""]
    if failed:
        md += ["## Failed cases", ""] + [f"- {r['case']} ({r['controller']}, {describe(r)}): {r['status']}: "
                                         f"{r['detail']}" for r in failed] + [""]
    tmp = os.path.join(folder, "report.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(md))
    os.replace(tmp, os.path.join(folder, "report.md"))


if __name__ == "__main__":
    main()
