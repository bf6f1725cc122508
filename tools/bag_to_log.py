#!/usr/bin/python3
"""Converts a ROS 1 bag into a sensorimotor log (docs/sensorimotor-log.md) and
its sidecar, for `horde run HORDEFILE --log LOG.csv`; docs/ros.md.

    tools/bag_to_log.py kobuki.bag --map kobuki_map.toml --out kobuki.csv

A small TOML mapping file says which topics and fields become the sensors,
which topic is the action and how its messages map to the horde's discrete
actions, and where the behaviour's probability b comes from:

    time_step = 0.1                        # the horde's [clock] step, seconds
    actions = ["forward", "turn_left", "stop"]

    [[sensor]]
    name = "bump"                          # the log's column
    topic = "/mobile_base/bumper"
    field = "data"                         # a dotted path into the message

    [action]
    topic = "/cmd_vel"
    fields = ["linear.x", "angular.z"]
    values = { forward = [0.2, 0.0], turn_left = [0.0, 0.63], stop = [0.0, 0.0] }
    tolerance = 0.05                       # farther from every value: unmatched
    unmatched = "drop"                     # or "error"

    [behaviour]                            # optional
    topic = "/behaviour_probability"       # b(A_t|S_t), a number in (0, 1]
    field = "data"

Every tick t_k = t_0 + k * time_step, from the first time at which every
sensor and the action have a message to the bag's end, becomes one row. A
sensor's reading there is the last value at or before the tick (zero-order
hold). The action A_t is the command in force over the step that follows
the tick: the last action message before t_k + time_step, mapped to the
action whose values are nearest (Euclidean distance over `fields`). A command
farther than `tolerance` from every action's values matches none: with
`unmatched = "drop"` the row is left out (and counted); with "error" the
conversion stops, naming the message's time and values. b is the behaviour
topic's last value at or before the tick; without one the log format has no
way to say "unknown" (b is required), so b is written as 1 / len(actions), the
uniform behaviour's, and the sidecar's `source` says so.
"""
import argparse
import bisect
import json
import math
import pathlib
import sys
import tomllib


class MappingError(Exception):
    """A mapping file or bag that cannot be converted: the message says why."""


def field_value(msg, path, where):
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            raise MappingError(f"{where}: the message ({getattr(msg, '_type', type(msg).__name__)}) "
                               f"has no field \"{path}\"")
        value = getattr(value, part)
    if isinstance(value, bool):
        return 1.0 if value else 0.0
    try:
        return float(value)
    except (TypeError, ValueError):
        raise MappingError(f"{where}: field \"{path}\" is not a number: {value!r}") from None


def load_mapping(path):
    try:
        with open(path, "rb") as f:
            m = tomllib.load(f)
    except OSError as e:
        raise MappingError(f"{path}: cannot open: {e.strerror}") from None
    except tomllib.TOMLDecodeError as e:
        raise MappingError(f"{path}: {e}") from None

    def need(table, key, kind, where):
        if key not in table:
            raise MappingError(f"{path}: {where}: missing key \"{key}\"")
        if not isinstance(table[key], kind):
            raise MappingError(f"{path}: {where}: \"{key}\" must be a {kind.__name__}, "
                               f"got {table[key]!r}")
        return table[key]

    step = need(m, "time_step", (int, float), "top level")
    if not step > 0:
        raise MappingError(f"{path}: time_step must be > 0, got {step}")
    actions = need(m, "actions", list, "top level")
    if not actions or len(set(actions)) != len(actions):
        raise MappingError(f"{path}: actions must be distinct names, at least one")
    sensors = need(m, "sensor", list, "top level")
    for i, s in enumerate(sensors):
        for key in ("name", "topic", "field"):
            need(s, key, str, f"sensor {i + 1}")
        if s["name"] in ("time", "action", "b") or s["name"].startswith("b_"):
            raise MappingError(f"{path}: sensor {i + 1}: \"{s['name']}\" is a reserved column")
    a = need(m, "action", dict, "top level")
    need(a, "topic", str, "[action]")
    fields = need(a, "fields", list, "[action]")
    values = need(a, "values", dict, "[action]")
    for name, v in values.items():
        if name not in actions:
            raise MappingError(f"{path}: [action] values: \"{name}\" is not one of the actions "
                               f"{actions}")
        if not isinstance(v, list) or len(v) != len(fields):
            raise MappingError(f"{path}: [action] values.{name} must be {len(fields)} numbers, "
                               f"one per field, got {v!r}")
    a.setdefault("tolerance", math.inf)
    a.setdefault("unmatched", "drop")
    if a["unmatched"] not in ("drop", "error"):
        raise MappingError(f"{path}: [action] unmatched must be \"drop\" or \"error\", "
                           f"got {a['unmatched']!r}")
    b = m.get("behaviour")
    if b is not None:
        need(b, "topic", str, "[behaviour]")
        need(b, "field", str, "[behaviour]")
    return {"time_step": float(step), "actions": actions, "sensors": sensors, "action": a,
            "behaviour": b}


class Series:
    """One topic field's values in time order, read with a zero-order hold."""

    def __init__(self):
        self.t, self.v = [], []

    def add(self, t, v):
        self.t.append(t)
        self.v.append(v)

    def sort(self):
        order = sorted(range(len(self.t)), key=lambda i: self.t[i])
        self.t = [self.t[i] for i in order]
        self.v = [self.v[i] for i in order]

    def at(self, t, strictly_before=False):
        """The last value at (or strictly before) t, or None."""
        i = (bisect.bisect_left if strictly_before else bisect.bisect_right)(self.t, t) - 1
        return None if i < 0 else (self.t[i], self.v[i])


def read_bag(bag_path, mapping):
    import rosbag  # Debian's python3-rosbag; imported here so --help works without it

    a, b = mapping["action"], mapping["behaviour"]
    sensors = {s["name"]: Series() for s in mapping["sensors"]}
    action, behaviour = Series(), Series()
    topics = {s["topic"] for s in mapping["sensors"]} | {a["topic"]}
    if b:
        topics.add(b["topic"])
    try:
        bag = rosbag.Bag(str(bag_path))
    except (OSError, rosbag.ROSBagException) as e:
        raise MappingError(f"{bag_path}: cannot read the bag: {e}") from None
    with bag:
        for topic, msg, stamp in bag.read_messages(topics=sorted(topics)):
            t = stamp.to_sec()
            for s in mapping["sensors"]:
                if s["topic"] == topic:
                    sensors[s["name"]].add(t, field_value(msg, s["field"],
                                                          f"{bag_path}: {topic} at {t:.6f} s"))
            if topic == a["topic"]:
                action.add(t, [field_value(msg, f, f"{bag_path}: {topic} at {t:.6f} s")
                               for f in a["fields"]])
            if b and topic == b["topic"]:
                behaviour.add(t, field_value(msg, b["field"], f"{bag_path}: {topic} at {t:.6f} s"))
    for name, series in list(sensors.items()) + [("the action", action)]:
        if not series.t:
            topic = a["topic"] if name == "the action" else next(
                s["topic"] for s in mapping["sensors"] if s["name"] == name)
            raise MappingError(f"{bag_path}: no message on {topic} ({name})")
        series.sort()
    behaviour.sort()
    return sensors, action, behaviour


def nearest_action(values, command, names):
    best, best_d = None, math.inf
    for name in names:
        if name not in values:
            continue
        d = math.dist(values[name], command)
        if d < best_d:
            best, best_d = name, d
    return best, best_d


def convert(bag_path, mapping, out_path):
    sensors, action, behaviour = read_bag(bag_path, mapping)
    step, names = mapping["time_step"], mapping["actions"]
    a = mapping["action"]
    t0 = max([s.t[0] for s in sensors.values()] + [action.t[0]])
    end = max([s.t[-1] for s in sensors.values()] + [action.t[-1]])
    uniform = 1.0 / len(names)
    rows, dropped, b_missing = [], 0, 0
    k = 0
    while t0 + k * step <= end + 1e-9:
        t = t0 + k * step
        k += 1
        at, command = action.at(t + step, strictly_before=True)
        name, d = nearest_action(a["values"], command, names)
        if d > a["tolerance"]:
            if a["unmatched"] == "error":
                raise MappingError(f"{bag_path}: {a['topic']} at {at:.6f} s: {command} matches "
                                   f"no action within {a['tolerance']} (nearest: {name}, at "
                                   f"{d:.4g})")
            dropped += 1
            continue
        prob = uniform
        if mapping["behaviour"]:
            held = behaviour.at(t)
            if held is None:
                b_missing += 1
            else:
                prob = held[1]
                if not 0.0 < prob <= 1.0:
                    raise MappingError(f"{bag_path}: {mapping['behaviour']['topic']} at "
                                       f"{held[0]:.6f} s: b = {prob} is not a probability "
                                       f"in (0, 1]")
        rows.append([repr(round(t - t0, 9)), name, repr(prob)] +
                    [repr(sensors[s["name"]].at(t)[1]) for s in mapping["sensors"]])
    if not rows:
        raise MappingError(f"{bag_path}: no row: every tick's action matched none")
    out_path = pathlib.Path(out_path)
    columns = ["time", "action", "b"] + [s["name"] for s in mapping["sensors"]]
    with open(out_path, "w", newline="") as f:
        f.write(",".join(columns) + "\n")
        for r in rows:
            f.write(",".join(r) + "\n")
    if mapping["behaviour"] and b_missing == 0:
        source = f"ROS bag {pathlib.Path(bag_path).name}, b from {mapping['behaviour']['topic']}"
    else:
        source = (f"ROS bag {pathlib.Path(bag_path).name}; b unknown, written as "
                  f"1/{len(names)} (uniform) on {b_missing if mapping['behaviour'] else len(rows)}"
                  f" rows")
    sidecar = {"format": "horde sensorimotor log sidecar", "version": 1,
               "sensors": [s["name"] for s in mapping["sensors"]], "actions": names,
               "time_step": step, "log": out_path.name, "source": source, "rows": len(rows)}
    out_path.with_suffix(".json").write_text(json.dumps(sidecar, indent=2) + "\n")
    return {"rows": len(rows), "dropped": dropped, "b_unknown": source.count("unknown") > 0}


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Converts a ROS 1 bag into a horde sensorimotor log (CSV) and its sidecar "
                    "(JSON), resampled to the horde's time step (docs/ros.md).",
        epilog="The mapping file's keys are described in docs/ros.md.")
    ap.add_argument("bag", help="the ROS 1 bag (.bag)")
    ap.add_argument("--map", required=True, help="the TOML mapping file: topics, fields, actions")
    ap.add_argument("--out", required=True, help="the log to write (LOG.csv; the sidecar is "
                                                 "LOG.json beside it)")
    args = ap.parse_args(argv)
    try:
        mapping = load_mapping(args.map)
        r = convert(args.bag, mapping, args.out)
    except MappingError as e:
        print(f"bag_to_log: {e}", file=sys.stderr)
        return 2
    note = f", {r['dropped']} ticks dropped (their command matched no action)" if r["dropped"] else ""
    print(f"bag_to_log: wrote {args.out}: {r['rows']} rows{note}")
    if r["b_unknown"]:
        print("bag_to_log: b unknown: written as the uniform behaviour's (see the sidecar)",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
