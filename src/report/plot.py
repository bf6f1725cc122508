"""Draws the plots of a horde report or sweep from its CSVs.

Usage: python3 plot.py plots.json   (run in the report's directory)

plots.json is a list of plot specs written by horde::Report
(include/horde/report/report.h): each names a PNG, its labels, and
series read from CSVs of the same directory, optionally filtered by
conditions ("column=value", "column>=value", ...) and split into one line per
value of a column; a spec with "panels" is a figure of several plots stacked
top to bottom. Only the standard library and matplotlib are needed.
"""
import csv
import json
import math
import re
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


_CONDITION = re.compile(r"^([^<>=!]+)(>=|<=|!=|=|>|<)(.*)$", re.S)


def condition(text):
    """(column, operator, value) of "column=value", "column>=value", ..."""
    m = _CONDITION.match(text)
    if not m:
        raise ValueError(f"condition \"{text}\": expected COLUMN=VALUE (or !=, >, >=, <, <=)")
    return m.group(1), m.group(2), m.group(3)


def holds(have, op, want):
    a, b = as_float(have), as_float(want)
    if a is not None and b is not None:
        equal = math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
        return {"=": equal, "!=": not equal, ">": a > b and not equal,
                ">=": a >= b or equal, "<": a < b and not equal, "<=": a <= b or equal}[op]
    if op == "=":
        return (have or "") == want
    if op == "!=":
        return (have or "") != want
    return False  # an order between texts or missing numbers: the row is left out


def matches(row, conditions):
    return all(holds(row.get(col), op, want) for col, op, want in conditions)


def draw_bars(ax, s, rows):
    """Horizontal bars: one per row, labelled by column y, the longest at the top."""
    bars = [(r.get(s["y"], ""), as_float(r.get(s["x"]))) for r in rows]
    bars = [(label, v) for label, v in bars if v is not None and math.isfinite(v)]
    bars.sort(key=lambda b: b[1])
    if not bars:
        return 0
    ax.barh(range(len(bars)), [v for _, v in bars], label=s.get("label") or None)
    ax.set_yticks(range(len(bars)))
    ax.set_yticklabels([label for label, _ in bars], fontsize=7)
    ax.set_ylim(-0.6, len(bars) - 0.4)
    return len(bars)


def smoothed(xs, ys, k):
    """A centred moving average over k points: each the mean of itself and up
    to k // 2 neighbours on each side (fewer at the ends), a neighbour being
    within k // 2 x-steps (the smallest spacing of xs), so that the points of
    a sparse series, far apart, are not averaged together."""
    h = k // 2
    steps = [b - a for a, b in zip(xs, xs[1:]) if b > a]
    reach = h * min(steps) * (1 + 1e-9) if steps else 0.0
    out = []
    for i in range(len(ys)):
        part = [ys[j] for j in range(max(0, i - h), min(len(ys), i + h + 1))
                if abs(xs[j] - xs[i]) <= reach]
        out.append(sum(part) / len(part))
    return out


def draw_series(ax, s, xlim=None, drawn_ys=None):
    """Draws one series; returns the number of points drawn (the y values
    drawn are added to drawn_ys)."""
    all_rows = table(s["csv"])
    if all_rows:
        for key in ("x", "y", "yerr", "split_by", "times"):
            col = s.get(key)
            if col and col not in all_rows[0]:
                raise ValueError(f"{s['csv']} has no column \"{col}\" (series {key})")
    conditions = [condition(c) for c in s.get("where", [])]
    rows = [r for r in all_rows if matches(r, conditions)]
    if s.get("style") == "barh":
        return draw_bars(ax, s, rows)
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
    drawn = 0
    for key, rs in groups:
        pts = []
        for r in rs:
            x, y = as_float(r.get(s["x"])), as_float(r.get(s["y"]))
            if s.get("times") and y is not None:
                w = as_float(r.get(s["times"]))
                y = y * w if w is not None else None
            if x is None or y is None or not math.isfinite(x) or not math.isfinite(y):
                continue
            e = as_float(r.get(s["yerr"])) if s.get("yerr") else None
            pts.append((x, y, e if e is not None and math.isfinite(e) else 0.0))
        if not pts:
            continue
        drawn += len(pts)
        if s.get("style") != "points":
            pts.sort(key=lambda p: p[0])
        xs, ys, es = zip(*pts)
        if (s.get("smooth") or 0) > 1:
            ys = tuple(smoothed(list(xs), list(ys), int(s["smooth"])))
        if drawn_ys is not None:
            drawn_ys.extend(ys)
        label = s.get("label") or s["y"]
        if key != "":
            label = key if not s.get("label") else f"{s['label']} {key}"
        style = s.get("style", "line")
        if style == "auto":
            lo, hi = xlim if xlim else (min(xs), max(xs))
            style = "line" if len(pts) > 0.5 * (hi - lo) else "points"
        if style == "points":
            line = ax.plot(xs, ys, ".", markersize=3, label=label)
        elif style == "step":
            line = ax.step(xs, ys, where="post", label=label)
        elif style == "dashed":
            line = ax.plot(xs, ys, "--", linewidth=1, label=label)
        elif style == "thin":
            line = ax.plot(xs, ys, ":", linewidth=0.8, alpha=0.7, label=label)
        elif style == "errorbar":
            # Markers joined by a line, yerr as error bars rather than a band.
            ax.errorbar(xs, ys, yerr=es if s.get("yerr") else None, marker="o", markersize=4,
                        capsize=3, label=label)
            continue
        elif len(pts) == 1 or ((s.get("smooth") or 0) > 1 and len(pts) <= 3):
            # A line of one point does not show, nor does a learning curve
            # of two or three windows among curves of a hundred: marked.
            line = ax.plot(xs, ys, marker="o", markersize=4, label=label)
        else:
            line = ax.plot(xs, ys, label=label)
        if s.get("yerr") and any(es):
            lo = [y - e for y, e in zip(ys, es)]
            hi = [y + e for y, e in zip(ys, es)]
            ax.fill_between(xs, lo, hi, alpha=0.2, color=line[0].get_color(), linewidth=0)
    return drawn


# Ten colours, then the same ten dashed: the thesis' figures show up to ten
# learners at once, and tab10 alone would repeat a colour.
_CYCLE = matplotlib.cycler(color=list(matplotlib.colormaps["tab10"].colors) * 2) + \
    matplotlib.cycler(linestyle=["-"] * 10 + ["--"] * 10)


def draw_axes(ax, spec):
    """One plot of a spec (or of one of its panels) on `ax`."""
    ax.set_prop_cycle(_CYCLE)
    xlim = spec.get("xlim") or None
    ys = []
    counts = [draw_series(ax, s, xlim, ys) for s in spec["series"]]
    for v in spec.get("vlines", []):
        ax.axvline(v, linestyle=":", color="gray", linewidth=1)
    if spec.get("logx"):
        ax.set_xscale("log", base=2)
    positive = [y for y in ys if y > 0]
    wide = bool(positive) and max(positive) > 10 * min(positive)
    if (spec.get("logy") or (spec.get("logy_if_wide") and wide)) and any(counts):
        ax.set_yscale("log")
    if xlim:
        ax.set_xlim(xlim[0], xlim[1])
    title = spec.get("title", "")
    if "{n}" in title:
        title = title.replace("{n}", str(counts[0] if counts else 0))
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(spec.get("xlabel", ""))
    ax.set_ylabel(spec.get("ylabel", ""))
    handles, _ = ax.get_legend_handles_labels()
    legend = spec.get("legend", "best")
    if handles and legend == "outside":
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                  ncol=2 if len(handles) > 30 else 1, frameon=False)
    elif handles and legend != "none":
        ax.legend(fontsize=7, ncol=2 if len(handles) > 6 else 1)
    ax.grid(True, alpha=0.3)


def draw(spec):
    panels = spec.get("panels") or []
    if panels:
        width = spec.get("width") or 10.0
        height = spec.get("height") or 2.4 * len(panels)
        fig, axes = plt.subplots(len(panels), 1, figsize=(width, height), dpi=90, squeeze=False)
        for ax, panel in zip(axes[:, 0], panels):
            draw_axes(ax, panel)
        if spec.get("title"):
            fig.suptitle(spec["title"], fontsize=11)
    else:
        fig, ax = plt.subplots(figsize=(spec.get("width") or 6.4, spec.get("height") or 4.0),
                               dpi=100)
        draw_axes(ax, spec)
    if panels and spec.get("title") and height > 10:
        # In a tall figure tight_layout() lays the title over the first
        # panel's: keep a fixed 0.45 inch for it.
        fig.tight_layout(rect=(0, 0, 1, 1 - 0.45 / height))
    else:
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
