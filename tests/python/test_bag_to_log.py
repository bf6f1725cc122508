"""tools/bag_to_log.py: a small bag written with rosbag's API becomes the
sensorimotor log worked out by hand below (zero-order hold at each tick, the
action by nearest values, an unmatched command dropped, b from its topic or
uniform when unknown), and `horde run --log` accepts it."""
import json
import pathlib
import subprocess
import sys

import pytest

from conftest import horde_binary

rosbag = pytest.importorskip("rosbag")
std_msgs = pytest.importorskip("std_msgs.msg")
geometry_msgs = pytest.importorskip("geometry_msgs.msg")
import rospy  # noqa: E402  (comes with rosbag)

REPO = pathlib.Path(__file__).resolve().parents[2]
TOOL = REPO / "tools" / "bag_to_log.py"

MAPPING = """
time_step = 0.1
actions = ["forward", "turn_left", "stop"]

[[sensor]]
name = "ir"
topic = "/ir"
field = "data"
[[sensor]]
name = "bump"
topic = "/bump"
field = "data"

[action]
topic = "/cmd_vel"
fields = ["linear.x", "angular.z"]
values = { forward = [0.2, 0.0], turn_left = [0.0, 0.63], stop = [0.0, 0.0] }
tolerance = 0.1
unmatched = "{unmatched}"
"""
BEHAVIOUR = """
[behaviour]
topic = "/b"
field = "data"
"""

HORDE_FILE = """
[clock]
step = 0.1
[actions]
names = ["forward", "turn_left", "stop"]
[[signal]]
name = "ir"
[[signal]]
name = "bump"
[[feature_set]]
name = "ir"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir", min = 0, max = 5, tiles = 5 }]
  tilings = 1
[[policy]]
name = "forward"
action = "forward"
[[demon]]
name = "bump_soon"
policy = "forward"
features = "ir"
cumulant = "bump"
gamma = 0.5
learner = { algorithm = "gtd", alpha = 0.1, eta = 0.1 }
"""


def twist(x, z):
    m = geometry_msgs.Twist()
    m.linear.x, m.angular.z = x, z
    return m


def write_bag(path):
    t = rospy.Time.from_sec
    with rosbag.Bag(str(path), "w") as bag:
        for when, v in [(0.00, 1.0), (0.05, 2.0), (0.11, 3.0), (0.31, 4.0)]:
            bag.write("/ir", std_msgs.Float64(v), t(100 + when))
        for when, v in [(0.02, False), (0.20, True)]:
            bag.write("/bump", std_msgs.Bool(v), t(100 + when))
        for when, (x, z) in [(0.01, (0.2, 0.0)), (0.15, (0.0, 0.6)), (0.24, (5.0, 0.0)),
                             (0.35, (0.0, 0.0))]:
            bag.write("/cmd_vel", twist(x, z), t(100 + when))
        for when, v in [(0.00, 0.5), (0.30, 0.25)]:
            bag.write("/b", std_msgs.Float64(v), t(100 + when))


def convert(tmp_path, mapping):
    bag = tmp_path / "run.bag"
    write_bag(bag)
    (tmp_path / "map.toml").write_text(mapping)
    return subprocess.run([sys.executable, str(TOOL), str(bag), "--map",
                           str(tmp_path / "map.toml"), "--out", str(tmp_path / "run.csv")],
                          capture_output=True, text=True, timeout=60)


def test_a_bag_becomes_the_log_worked_out_by_hand(tmp_path):
    r = convert(tmp_path, MAPPING.replace("{unmatched}", "drop") + BEHAVIOUR)
    assert r.returncode == 0, r.stderr
    assert "3 rows, 1 ticks dropped" in r.stdout
    # Ticks at 100.02 (every topic has a message), 100.12, 100.22, 100.32 s.
    # 100.22 is dropped: the command in force over its step (5.0, 0) matches
    # no action within 0.1.
    assert (tmp_path / "run.csv").read_text().splitlines() == [
        "time,action,b,ir,bump",
        "0.0,forward,0.5,1.0,0.0",
        "0.1,turn_left,0.5,3.0,0.0",
        "0.3,stop,0.25,4.0,1.0",
    ]
    sidecar = json.loads((tmp_path / "run.json").read_text())
    assert sidecar["format"] == "horde sensorimotor log sidecar"
    assert sidecar["sensors"] == ["ir", "bump"] and sidecar["time_step"] == 0.1
    assert sidecar["actions"] == ["forward", "turn_left", "stop"] and sidecar["rows"] == 3
    assert "b from /b" in sidecar["source"]

    binary = horde_binary()
    if binary is None:
        pytest.skip("the horde binary is not built (set HORDE_BINARY)")
    (tmp_path / "h.toml").write_text(HORDE_FILE)
    run = subprocess.run([str(binary), "run", str(tmp_path / "h.toml"), "--log",
                          str(tmp_path / "run.csv"), "--out", str(tmp_path / "pred.csv")],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert len((tmp_path / "pred.csv").read_text().splitlines()) == 4  # a header, 3 rows


def test_unknown_b_is_uniform_and_said_so(tmp_path):
    r = convert(tmp_path, MAPPING.replace("{unmatched}", "drop"))
    assert r.returncode == 0, r.stderr
    assert "b unknown" in r.stderr
    rows = (tmp_path / "run.csv").read_text().splitlines()[1:]
    assert [row.split(",")[2] for row in rows] == [repr(1 / 3)] * 3
    assert "b unknown" in json.loads((tmp_path / "run.json").read_text())["source"]


def test_an_unmatched_command_can_be_an_error(tmp_path):
    r = convert(tmp_path, MAPPING.replace("{unmatched}", "error"))
    assert r.returncode == 2
    assert "/cmd_vel at 100.240000 s: [5.0, 0.0] matches no action within 0.1" in r.stderr
    assert not (tmp_path / "run.csv").exists()


def test_a_bad_mapping_is_named(tmp_path):
    r = convert(tmp_path, MAPPING.replace("{unmatched}", "drop").replace('field = "data"\n[[sensor]]',
                                                                          'field = "nope"\n[[sensor]]', 1))
    assert r.returncode == 2
    assert 'has no field "nope"' in r.stderr and "/ir at 100.000000 s" in r.stderr


def test_help():
    r = subprocess.run([sys.executable, str(TOOL), "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--map" in r.stdout
