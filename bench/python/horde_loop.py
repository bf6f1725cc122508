#!/usr/bin/python3
"""A Python loop stepping a horde of 1,099 demons against the same run through
the CLI (the project's goal: the Python loop at most 20 % slower).

Both replay one recorded Critterbot log through examples/hordes/critterbot.toml:
the CLI as `horde run critterbot.toml --log run.csv --quiet`, Python as

    for obs, a, b in rows: h.step(obs, a, b)

with the log read into numpy first. The two alternate, `--repeats` times each,
and the fastest of each is compared, so the ratio comes from one run on one
(shared, noisy) machine. The CLI's time is its own learning loop (the steps/s
it prints, which includes reading the log row by row) and, separately, its
whole process (start-up, loading the horde file, reading the log).

    PYTHONPATH=build/python /usr/bin/python3 bench/python/horde_loop.py --steps 5000
"""
import argparse
import csv
import os
import pathlib
import re
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

import horde

REPO = pathlib.Path(__file__).resolve().parents[2]


def record(binary, hordefile, steps, path):
    subprocess.run([binary, "run", hordefile, "--robot", "critterbot", "--steps", str(steps),
                    "--record", path, "--quiet"], check=True, capture_output=True)


def read_log(path, actions):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    sensors = np.array([[float(v) for v in r[3:]] for r in rows])
    index = {a: i for i, a in enumerate(actions)}
    return header[3:], [index[r[1]] for r in rows], [float(r[2]) for r in rows], sensors


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_cli(binary, hordefile, log, threads, steps=None):
    """(wall seconds, CPU seconds, steps/s of the loop as the CLI reports it)."""
    cmd = [binary, "run", hordefile, "--log", log, "--quiet", "--threads", str(threads)]
    if steps is not None:
        cmd += ["--steps", str(steps)]
    c0, t0 = children_cpu(), time.perf_counter()
    p = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, children_cpu() - c0
    rate = float(re.search(r"([0-9.]+) steps/s", p.stdout).group(1))
    return wall, cpu, rate


def run_python(hordefile, names, actions, b, sensors, threads, variant):
    """(loop wall seconds, loop CPU seconds, wall seconds with Horde())."""
    t0 = time.perf_counter()
    h = horde.Horde(hordefile, threads=threads)
    h.observation_names = names
    dicts = [dict(zip(names, obs)) for obs in sensors] if variant == "dict" else None
    out = np.empty(h.n_demons)
    t1, c1 = time.perf_counter(), time.process_time()
    if variant == "array":
        for obs, a, p in zip(sensors, actions, b):
            h.step(obs, a, p)
    elif variant == "array+predictions":
        for obs, a, p in zip(sensors, actions, b):
            h.step(obs, a, p)
            h.predictions(out=out)
    else:  # dict observations, built before the timed loop
        for obs, a, p in zip(dicts, actions, b):
            h.step(obs, a, p)
    t2, c2 = time.perf_counter(), time.process_time()
    assert h.counters["observations"] == len(sensors)
    return t2 - t1, c2 - c1, (t2 - t1) + (t1 - t0 if dicts is None else 0.0)


def binding_overhead(steps=20000):
    """Seconds per step() of a one-demon horde: what the binding adds to a step."""
    h = horde.Horde(text="""
[actions]
names = ["a", "b"]
[[signal]]
name = "x"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "u"
uniform = true
[[demon]]
name = "d"
policy = "u"
features = "f"
cumulant = "x"
gamma = 0.5
learner = { algorithm = "td", alpha = 0.1 }
""")
    obs = np.array([0.5])
    t0 = time.perf_counter()
    for _ in range(steps):
        h.step(obs, 0, 0.5)
    return (time.perf_counter() - t0) / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--binary", default=os.environ.get("HORDE_BINARY", str(REPO / "build" / "horde")))
    ap.add_argument("--horde", default=str(REPO / "examples" / "hordes" / "critterbot.toml"))
    args = ap.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "run.csv")
        record(args.binary, args.horde, args.steps, log)
        probe = horde.Horde(args.horde)
        names, actions, b, sensors = read_log(log, probe.actions)
        n = len(sensors)
        print(f"{probe.n_demons} demons, {len(probe.sensors)} sensors, {n} logged Critterbot steps, "
              f"{args.threads} thread(s); best of {args.repeats}")
        cli = {"loop": [], "wall": [], "cpu": []}
        startup_cpu = []
        py = {"array": [], "array+predictions": [], "dict": []}
        for _ in range(args.repeats):
            wall, cpu, rate = run_cli(args.binary, args.horde, log, args.threads)
            cli["loop"].append(n / rate)
            cli["wall"].append(wall)
            cli["cpu"].append(cpu)
            startup_cpu.append(run_cli(args.binary, args.horde, log, args.threads, steps=1)[1])
            for variant, times in py.items():
                times.append(run_python(args.horde, names, actions, b, sensors, args.threads, variant))
        overhead = binding_overhead()
    loop, wall = min(cli["loop"]), min(cli["wall"])
    cpu = min(cli["cpu"]) - min(startup_cpu)
    print(f"CLI    horde run --log      : loop {loop:.3f} s wall ({n / loop:.0f} steps/s), "
          f"{cpu:.3f} s CPU (process {min(cli['cpu']):.3f} s less start-up {min(startup_cpu):.3f} s); "
          f"whole process {wall:.3f} s wall")
    for variant, times in py.items():
        py_loop = min(t[0] for t in times)
        py_cpu = min(t[1] for t in times)
        print(f"Python step({variant:17s}): loop {py_loop:.3f} s wall ({n / py_loop:.0f} steps/s), "
              f"{py_cpu:.3f} s CPU; wall ratio {py_loop / loop:.3f}, CPU ratio {py_cpu / cpu:.3f}")
    py_loop = min(t[0] for t in py["array"])
    py_cpu = min(t[1] for t in py["array"])
    print(f"binding overhead: {overhead * 1e6:.2f} us per step() of a one-demon horde, "
          f"{overhead * n / loop * 100:.2f} % of a step here")
    for what, ratio in (("wall", py_loop / loop), ("CPU", py_cpu / cpu)):
        print(f"ratio Python loop / CLI loop ({what}) = {ratio:.3f}: "
              f"{'met' if ratio <= 1.2 else 'NOT met'} (at most 1.20)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
