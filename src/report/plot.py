"""Draws the plots of a horde report or sweep from its CSVs.

Usage: python3 plot.py plots.json   (run in the report's directory)

plots.json is a list of plot specs written by horde::Report
(include/horde/experiments/report.h): each names a PNG, its labels, and
series read from CSVs of the same directory, optionally filtered by
"column=value" conditions and split into one line per value of a column.
Only the standard library and matplotlib are needed.
"""
import csv
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

_tables = {}


def table(name):
    if name not in _tables:
        with open(name, newline="") as f:
            _tables[name] = list(csv.DictReader(f))
    return _tables[name]


def as_float(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def matches(row, conditions):
    for cond in conditions:
        col, _, want = cond.partition("=")
        have = row.get(col)
        a, b = as_float(have), as_float(want)
        if a is not None and b is not None:
            if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
                return False
        elif (have or "") != want:
            return False
    return True


def draw_series(ax, s):
    all_rows = table(s["csv"])
    if all_rows:
        for key in ("x", "y", "yerr", "split_by"):
            col = s.get(key)
            if col and col not in all_rows[0]:
                raise ValueError(f"{s['csv']} has no column \"{col}\" (series {key})")
    rows = [r for r in all_rows if matches(r, s.get("where", []))]
    groups = [("", rows)]
    if s.get("split_by"):
        order, by = [], {}
        for r in rows:
            k = r.get(s["split_by"], "")
            if k not in by:
                by[k] = []
                order.append(k)
            by[k].append(r)
        groups = [(k, by[k]) for k in order]
    for key, rs in groups:
        pts = []
        for r in rs:
            x, y = as_float(r.get(s["x"])), as_float(r.get(s["y"]))
            if x is None or y is None or not math.isfinite(x) or not math.isfinite(y):
                continue
            e = as_float(r.get(s["yerr"])) if s.get("yerr") else None
            pts.append((x, y, e if e is not None and math.isfinite(e) else 0.0))
        if not pts:
            continue
        if s.get("style") != "points":
            pts.sort(key=lambda p: p[0])
        xs, ys, es = zip(*pts)
        label = s.get("label") or s["y"]
        if key != "":
            label = key if not s.get("label") else f"{s['label']} {key}"
        style = s.get("style", "line")
        if style == "points":
            line = ax.plot(xs, ys, ".", markersize=3, label=label)
        elif style == "step":
            line = ax.step(xs, ys, where="post", label=label)
        elif style == "dashed":
            line = ax.plot(xs, ys, "--", linewidth=1, label=label)
        elif style == "thin":
            line = ax.plot(xs, ys, ":", linewidth=0.8, alpha=0.7, label=label)
        else:
            line = ax.plot(xs, ys, label=label)
        if s.get("yerr") and any(es):
            lo = [y - e for y, e in zip(ys, es)]
            hi = [y + e for y, e in zip(ys, es)]
            ax.fill_between(xs, lo, hi, alpha=0.2, color=line[0].get_color(), linewidth=0)


# Ten colours, then the same ten dashed: the thesis' figures show up to ten
# learners at once, and tab10 alone would repeat a colour.
_CYCLE = matplotlib.cycler(color=list(matplotlib.colormaps["tab10"].colors) * 2) + \
    matplotlib.cycler(linestyle=["-"] * 10 + ["--"] * 10)


def draw(spec):
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    ax.set_prop_cycle(_CYCLE)
    for s in spec["series"]:
        draw_series(ax, s)
    for v in spec.get("vlines", []):
        ax.axvline(v, linestyle=":", color="gray", linewidth=1)
    if spec.get("logx"):
        ax.set_xscale("log", base=2)
    if spec.get("logy"):
        ax.set_yscale("log")
    ax.set_title(spec.get("title", ""), fontsize=10)
    ax.set_xlabel(spec.get("xlabel", ""))
    ax.set_ylabel(spec.get("ylabel", ""))
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=7, ncol=2 if len(handles) > 6 else 1)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(spec["file"])
    plt.close(fig)


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1]) as f:
        specs = json.load(f)
    for spec in specs:
        try:
            draw(spec)
        except (OSError, KeyError, ValueError) as e:
            print(f"{spec.get('file', '?')}: {e}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
