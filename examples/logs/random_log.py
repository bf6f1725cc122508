#!/usr/bin/env python3
"""Writes a synthetic sensorimotor log (docs/sensorimotor-log.md) for the
example horde files: every sensor a smooth random walk inside its range,
actions uniformly random: something for `horde run` to learn from without a
robot (a simulated robot's `--record` gives real logs).

    python3 examples/logs/random_log.py nexting 5000 > /tmp/nexting.csv
"""
import math
import random
import sys

# The sensors and actions of each example, with the ranges its tile coders use
# (nexting.toml reads sensors normalised to [0, 1]).
EXAMPLES = {
    "nexting": (
        ["forward", "reverse", "left", "right", "stop"],
        {s: (0, 1) for s in ["ir0", "ir1", "light0", "light1", "mag_x", "accel_x",
                             "wheel0_velocity", "motor0_current"]},
    ),
}


def main():
    name = sys.argv[1] if len(sys.argv) > 1 else "nexting"
    rows = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    actions, sensors = EXAMPLES[name]
    rng = random.Random(seed)
    phase = {s: rng.uniform(0, 2 * math.pi) for s in sensors}
    out = sys.stdout
    out.write(",".join(["time", "action", "b"] + list(sensors)) + "\n")
    for t in range(rows):
        values = []
        for s, (lo, hi) in sensors.items():
            mid, half = (lo + hi) / 2, (hi - lo) / 2
            v = mid + 0.8 * half * math.sin(0.01 * t * (1 + list(sensors).index(s)) + phase[s])
            values.append(f"{v + rng.gauss(0, 0.02 * half):.6g}")
        a = rng.randrange(len(actions))
        out.write(f"{0.1 * (t + 1):.1f},{actions[a]},{1 / len(actions):.17g}," + ",".join(values) + "\n")


if __name__ == "__main__":
    main()
