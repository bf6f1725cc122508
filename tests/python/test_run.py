"""horde.Horde.run: the run loop of `horde run` from Python. The same stream
gives the same predictions and returns as `horde run --out` (the binary,
HORDE_BINARY), a resumed run is one uninterrupted run, and errors are the
CLI's messages as exceptions."""
import csv
import math
import threading

import numpy as np
import pytest

import horde

# The Critterbot's ir0 and wheel0_velocity, its "drive" actions: an on-policy
# TD demon, an off-policy GTD demon and a GQ action-value demon.
ROBOT_HORDE = """
[clock]
step = 0.1
[actions]
names = ["forward", "reverse", "rest"]
[[signal]]
name = "ir0"
[[signal]]
name = "wheel0_velocity"
[[feature_set]]
name = "f"
  [[feature_set.component]]
  type = "tiles"
  inputs = [{ signal = "ir0", min = 0, max = 256, tiles = 8 },
            { signal = "wheel0_velocity", min = -30, max = 30, tiles = 8 }]
  tilings = 4
  layout = "independent"
  [[feature_set.component]]
  type = "bias"
[[policy]]
name = "drive"
  [policy.weights]
  forward = "ir0 < 150 ? 3 : 0.5"
  reverse = "ir0 < 150 ? 0.5 : 3"
  rest = 1
[[policy]]
name = "forward"
action = "forward"
[behaviour]
policy = "drive"
[[demon]]
name = "ir_next"
policy = "drive"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.9
learner = { algorithm = "td", alpha = 0.02 }
[[demon]]
name = "ir_if_forward"
policy = "forward"
features = "f"
cumulant = "ir0"
gamma = 0.8
lambda = 0.3
learner = { algorithm = "gtd", alpha = 0.02, alpha_h = 0.002 }
[[demon]]
name = "time_to_obstacle"
policy = "forward"
features = "f"
values = "action"
cumulant = 1
gamma = "ir0 <= 200"
lambda = 0.4
learner = { algorithm = "gq", alpha = 0.1, alpha_h = 0.0001 }
"""


@pytest.fixture
def hordefile(tmp_path):
    path = tmp_path / "h.toml"
    path.write_text(ROBOT_HORDE)
    return path


def read_predictions(path):
    """(steps, times, predictions) of a `horde run --out` file; NaN for an empty cell."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    steps = np.array([int(r[0]) for r in rows])
    times = np.array([float(r[1]) for r in rows])
    values = np.array([[float(c) if c else math.nan for c in r[2:]] for r in rows])
    return header[2:], steps, times, values


def as_written(a):
    """The predictions as `horde run --out` writes them: 9 significant digits."""
    return np.vectorize(lambda v: float(f"{v:.9g}") if not math.isnan(v) else math.nan)(a)


def test_a_robot_run_predicts_what_horde_run_writes(cli, hordefile, tmp_path):
    h = horde.Horde(hordefile)
    s = h.run(robot="critterbot", steps=300, seed=4, returns=True)
    rc, out, err = cli("run", hordefile, "--robot", "critterbot", "--steps", 300, "--seed", 4,
                       "--out", tmp_path / "p.csv")
    assert rc == 0, err
    names, steps, times, values = read_predictions(tmp_path / "p.csv")
    assert s["demons"] == names == ["ir_next", "ir_if_forward", "time_to_obstacle"]
    assert s["predictions"].shape == (300, 3) and s["predictions"].dtype == np.float64
    np.testing.assert_array_equal(s["steps"], steps)
    np.testing.assert_array_equal(s["time"], times)
    np.testing.assert_array_equal(as_written(s["predictions"]), values)
    # The returns, as --out's returns file has them.
    with open(str(tmp_path / "p.csv") + ".returns.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    r = s["returns"]
    assert len(rows) == len(r["t"]) > 100
    assert [names[d] for d in r["demon"]] == [row["demon"] for row in rows]
    np.testing.assert_array_equal(r["t"], [int(row["step"]) for row in rows])
    np.testing.assert_array_equal(r["return"], [float(row["return"]) for row in rows])
    # The summary: the binary's first line, the engine's counters.
    assert out.startswith("300 rows (300 learned from this run), 299 transitions learned")
    assert s["rows"] == s["learned_rows"] == 300
    assert s["counters"]["updates"] == 299
    assert s["counters"]["nonfinite"] == 0 and s["counters"]["clamped"] == 0
    assert s["events"] == {"physics_resets": 0}
    assert s["source"] == "critterbot (simulated)" and s["seed"] == 4
    assert s["steps_per_second"] > 0 and s["checkpoint"] is None


def test_a_recorded_log_replays_as_horde_run_replays_it(cli, hordefile, tmp_path):
    rec = horde.Horde(hordefile).run(robot="critterbot", steps=200, seed=2,
                                     record=tmp_path / "run.csv")
    assert (tmp_path / "run.json").exists()
    rc, _, err = cli("run", hordefile, "--log", tmp_path / "run.csv", "--out", tmp_path / "p.csv")
    assert rc == 0, err
    replay = horde.Horde(hordefile).run(log=tmp_path / "run.csv")
    _, _, _, values = read_predictions(tmp_path / "p.csv")
    np.testing.assert_array_equal(as_written(replay["predictions"]), values)
    np.testing.assert_array_equal(replay["predictions"], rec["predictions"])  # bit for bit
    assert replay["ended_by_stream"]


def test_a_resumed_log_run_is_one_uninterrupted_run(hordefile, tmp_path):
    horde.Horde(hordefile).run(robot="critterbot", steps=400, seed=3, record=tmp_path / "run.csv",
                               predictions=False)
    full = horde.Horde(hordefile).run(log=tmp_path / "run.csv", checkpoint=tmp_path / "full")
    first = horde.Horde(hordefile).run(log=tmp_path / "run.csv", steps=150,
                                       checkpoint=tmp_path / "part", every=50)
    h = horde.Horde(hordefile)
    second = h.run(log=tmp_path / "run.csv", resume=tmp_path / "part",
                   checkpoint=tmp_path / "part")
    assert second["resumed_at"] == 150 and second["rows"] == 400
    assert second["learned_rows"] == 250
    np.testing.assert_array_equal(
        np.concatenate([first["predictions"], second["predictions"]]), full["predictions"])
    assert ((tmp_path / "full" / "horde.ckpt").read_bytes()
            == (tmp_path / "part" / "horde.ckpt").read_bytes())
    assert second["checkpoint"] == str(tmp_path / "part" / "horde.ckpt")
    assert h.counters["observations"] == 400


def test_errors_are_the_clis_messages(cli, hordefile, tmp_path):
    h = horde.Horde(hordefile)
    log = tmp_path / "nob.csv"
    log.write_text("time,action,b,ir0\n0.1,forward,0.5,3\n")
    rc, _, err = cli("run", hordefile, "--log", log)
    assert rc == 2
    with pytest.raises(ValueError) as e:
        h.run(log=log)
    assert str(e.value) == err.strip().removeprefix("horde run: ")
    assert 'no column "wheel0_velocity"' in str(e.value)
    rc, _, err = cli("run", hordefile, "--robot", "critterbot", "--steps", 5, "--resume",
                     tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError) as e:
        h.run(robot="critterbot", steps=5, resume=tmp_path / "nowhere")
    assert str(e.value) == err.strip().removeprefix("horde run: ")
    rc, _, err = cli("run", hordefile, "--robot", "wall-e", "--steps", 5)
    with pytest.raises(KeyError) as e:
        h.run(robot="wall-e", steps=5)
    assert e.value.args[0] == err.strip().removeprefix("horde run: ")
    with pytest.raises(ValueError, match="steps=N"):
        h.run(robot="critterbot")
    with pytest.raises(TypeError, match="give one source"):
        h.run(robot="critterbot", log=log, steps=3)
    with pytest.raises(ValueError, match="every needs checkpoint"):
        h.run(robot="critterbot", steps=3, every=2)
    with pytest.raises(KeyError, match='no demon "nope"'):
        h.run(robot="critterbot", steps=3, demons=["nope"])
    with pytest.raises(ValueError, match="behaviour policy \"sideways\""):
        h.run(robot="critterbot", steps=3, behaviour_policy="sideways")
    assert h.counters["observations"] == 0  # nothing ran


def test_a_bad_line_raises_and_the_state_learned_until_then_is_saved(hordefile, tmp_path):
    horde.Horde(hordefile).run(robot="critterbot", steps=100, seed=1, record=tmp_path / "run.csv",
                               predictions=False)
    lines = (tmp_path / "run.csv").read_text().splitlines(keepends=True)
    lines.insert(41, "not,a,row\n")  # after the header and 40 rows
    (tmp_path / "run.csv").write_text("".join(lines))
    h = horde.Horde(hordefile)
    with pytest.raises(horde.CorruptionError, match="run.csv:42"):
        h.run(log=tmp_path / "run.csv", checkpoint=tmp_path / "ck")
    saved = horde.Horde(hordefile)
    saved.restore(tmp_path / "ck" / "horde.ckpt")
    assert saved.counters["observations"] == h.counters["observations"] == 40
    np.testing.assert_array_equal(saved.weights(0), h.weights(0))


def test_settings_demons_and_a_second_run(hordefile):
    h = horde.Horde(hordefile)
    a = h.run(robot="critterbot", steps=50, seed=1, settings={"floor": "wood"},
              demons=["time_to_obstacle", 0])
    assert a["demons"] == ["ir_next", "time_to_obstacle"] and a["predictions"].shape == (50, 2)
    with pytest.raises(ValueError, match="floor"):
        h.run(robot="critterbot", steps=5, settings={"floor": "ice"})
    b = h.run(robot="critterbot", steps=50, seed=2)  # a new trajectory of the same horde
    assert b["resumed_at"] == 50 and h.counters["observations"] == 100
    assert h.counters["updates"] == 98
    np.testing.assert_array_equal(b["steps"], np.arange(50, 100))


def test_the_run_releases_the_gil_and_refuses_a_second_thread(hordefile):
    h = horde.Horde(hordefile)
    seen = []

    def poke():
        while not done.is_set():
            try:
                h.predictions()
            except RuntimeError as e:
                seen.append(str(e))

    done = threading.Event()
    t = threading.Thread(target=poke)
    t.start()
    try:
        # On a loaded machine the thread may not run during one run: a few more.
        for _ in range(5):
            h.run(robot="critterbot", steps=2000, seed=1, predictions=False)
            if seen:
                break
    finally:
        done.set()
        t.join()
    assert seen and all("in use by another thread" in m for m in seen)


# Run in a child interpreter so that a run that ignores Ctrl-C fails the test
# by its timeout instead of hanging the suite.
INTERRUPTED_RUN = """
import os, signal, sys, threading
import horde
h = horde.Horde(sys.argv[1])
threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
try:
    h.run(robot="critterbot", steps=10**9, checkpoint=sys.argv[2])
except KeyboardInterrupt:
    print("KeyboardInterrupt", h.counters["observations"])
"""


def test_ctrl_c_stops_a_run_saves_it_and_raises_keyboard_interrupt(hordefile, tmp_path):
    import os
    import subprocess
    import sys
    p = subprocess.run([sys.executable, "-c", INTERRUPTED_RUN, str(hordefile),
                        str(tmp_path / "ck")], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    word, observations = p.stdout.split()
    assert word == "KeyboardInterrupt"
    assert int(observations) > 0
    # The checkpoint holds every step learned and resumes.
    h = horde.Horde(hordefile)
    s = h.run(robot="critterbot", steps=10, resume=tmp_path / "ck")
    assert s["resumed_at"] == int(observations)
