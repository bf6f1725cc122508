"""The report of a `horde run`: report.md with PNG plots (matplotlib).

`horde run --report DIR` writes the numbers (demons.csv, groups.csv,
group_errors.csv, plotted.csv, run.json, and the plotted demons' predictions
and returns) and then runs this script, embedded in the binary, with Debian's
python3. It can also be rerun by hand on a report directory:

    python3 src/cli/report.py --dir horde-run --predictions horde-run/predictions.csv \
        --returns horde-run/returns.csv --title "my run"
"""
import argparse
import csv
import json
import math
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    if not path or not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def fmt(x, digits=3):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def plot_predictions(args, plotted, out):
    """Prediction y(S_t) against the actual return G_t, per plotted demon.

    Both come from the returns file, at the steps whose return counted: for
    an off-policy demon checked on matched returns only, the steps where the
    behaviour followed its target (weight 1); the line of predictions
    between them is not comparable with any return.
    """
    rets = read_csv(args.returns)
    if not rets or not plotted:
        return None
    last_step = max(int(num(r["step"])) for r in rets)
    window = 600
    lo = max(0, last_step - window)
    fig, axes = plt.subplots(len(plotted), 1, figsize=(10, 2.4 * len(plotted)), squeeze=False)
    for ax, name in zip(axes[:, 0], plotted):
        rows = [r for r in rets if r["demon"] == name and int(num(r["step"])) >= lo
                and num(r["weight"]) > 0]
        steps = [int(num(r["step"])) for r in rows]
        ys = [num(r["prediction"]) for r in rows]
        gs = [num(r["return"]) * num(r["weight"]) for r in rows]
        dense = len(rows) > 0.5 * window
        style = {"lw": 1.2} if dense else {"lw": 0, "marker": ".", "ms": 5}
        ax.plot(steps, ys, label="prediction", **style)
        ax.plot(steps, gs, label="actual return", alpha=0.8, **style)
        ax.set_title(f"{name} ({len(rows)} returns in the last {window} steps)", fontsize=10)
        ax.set_xlabel("step")
        ax.set_xlim(lo, last_step)
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def plot_group_curves(groups, curves, out):
    """Each group's mean NRMSE over time, from the windows between samples."""
    by_group = {}
    for r in curves:
        v = num(r["nrmse"])
        if math.isnan(v):
            continue
        by_group.setdefault(int(r["group"]), []).append((int(r["step"]), v))
    if not by_group:
        return None
    fig, ax = plt.subplots(figsize=(10, 5))
    many = len(by_group) > 12
    for g, pts in sorted(by_group.items()):
        ax.plot([p[0] for p in pts], [p[1] for p in pts], lw=0.8 if many else 1.4,
                label=None if many else groups[g]["label"])
    ax.set_xlabel("step")
    ax.set_ylabel("mean NRMSE over the group's demons")
    ax.set_yscale("log")
    ax.set_title("The error of every demon group over time (returns completed in each window)")
    if not many:
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def plot_final(group_rows, out):
    rows = [g for g in group_rows if not math.isnan(g["nrmse"])]
    if not rows:
        return None
    rows.sort(key=lambda g: g["nrmse"])
    fig, ax = plt.subplots(figsize=(10, max(3, 0.28 * len(rows) + 1)))
    ax.barh(range(len(rows)), [g["nrmse"] for g in rows])
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([g["label"] for g in rows], fontsize=7)
    ax.set_xlabel("median NRMSE over the whole run (RMSE / std of the return)")
    ax.axvline(1.0, color="grey", lw=0.8, ls="--")
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dir", required=True)
    p.add_argument("--title", default="horde run")
    p.add_argument("--predictions", default="")
    p.add_argument("--returns", default="")
    args = p.parse_args()
    d = args.dir
    run = json.load(open(os.path.join(d, "run.json")))
    demons = read_csv(os.path.join(d, "demons.csv"))
    groups = read_csv(os.path.join(d, "groups.csv"))
    curves = read_csv(os.path.join(d, "group_errors.csv"))
    plotted = [r["demon"] for r in read_csv(os.path.join(d, "plotted.csv"))]

    group_rows = []
    for g in groups:
        members = [r for r in demons if r["group"] == g["group"]]
        nr = [num(r["nrmse"]) for r in members if not math.isnan(num(r["nrmse"]))]
        rm = [num(r["rmse"]) for r in members if int(num(r["returns"]) or 0) > 0]
        group_rows.append({
            "label": g["label"], "demons": len(members),
            "nrmse": statistics.median(nr) if nr else math.nan,
            "rmse": statistics.mean(rm) if rm else math.nan,
            "returns": sum(int(num(r["returns"]) or 0) for r in members),
            "frozen": sum(1 for r in members if r["frozen_at"]),
        })

    images = [
        ("Prediction against the actual return", plot_predictions(
            args, plotted, os.path.join(d, "predictions.png"))),
        ("Error of every demon group over time", plot_group_curves(
            groups, curves, os.path.join(d, "group_errors.png"))),
        ("Final error of every demon group", plot_final(
            group_rows, os.path.join(d, "final_errors.png"))),
    ]

    md = [f"# {args.title}", ""]
    md.append("| | |")
    md.append("| --- | --- |")
    for k in ("source", "horde_file", "seed", "time_step", "steps", "demons", "threads",
              "seconds", "steps_per_second", "frozen", "skipped", "memory_bytes"):
        if k in run:
            v = run[k]
            md.append(f"| {k.replace('_', ' ')} | {fmt(v, 4) if isinstance(v, float) else v} |")
    md.append("")
    md.append("Each demon's prediction y(S_t) is held against its actual return G_t, computed "
              "online once it is known (docs/online-returns.md). RMSE is the root mean squared "
              "error; NRMSE divides it by the standard deviation of the demon's returns, so 1 "
              "is as good as predicting the mean return and 0 is perfect. Off-policy demons "
              "count only returns along which the behaviour followed their target policy, so a '-' "
              "marks a group whose returns never counted: off-policy demons with long "
              "horizons when the behaviour rarely keeps to their policy that long, and "
              "control demons, whose greedy target it almost never follows; those are "
              "evaluated by running their policies (`horde experiment`).")
    md.append("")
    for title, path in images:
        if path:
            md.append(f"## {title}")
            md.append("")
            md.append(f"![{title}]({os.path.basename(path)})")
            md.append("")
    md.append("## Demon groups")
    md.append("")
    md.append("| group | demons | returns | mean RMSE | median NRMSE | frozen |")
    md.append("| --- | --- | --- | --- | --- | --- |")
    for g in group_rows:
        md.append(f"| {g['label']} | {g['demons']} | {g['returns']} | {fmt(g['rmse'])} | "
                  f"{fmt(g['nrmse'])} | {g['frozen']} |")
    md.append("")
    if plotted:
        md.append("## Plotted demons")
        md.append("")
        md.append("| demon | learner | returns | RMSE | NRMSE | mean prediction | mean return |")
        md.append("| --- | --- | --- | --- | --- | --- | --- |")
        for r in demons:
            if r["demon"] in plotted:
                md.append(f"| {r['demon']} | {r['learner']} | {r['returns']} | "
                          f"{fmt(num(r['rmse']))} | {fmt(num(r['nrmse']))} | "
                          f"{fmt(num(r['mean_prediction']))} | {fmt(num(r['mean_return']))} |")
        md.append("")
    md.append("Every demon's numbers: `demons.csv`; each group's error over time: "
              "`group_errors.csv`.")
    with open(os.path.join(d, "report.md"), "w") as f:
        f.write("\n".join(md) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
