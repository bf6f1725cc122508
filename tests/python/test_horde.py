"""horde.Horde: loaded from a file, text, a dict or the built-in hordes; the
same predictions as `horde run --log` on the same log; a horde on a robot;
checkpoints; errors with the CLI's messages."""
import csv
import json

import numpy as np
import pytest

import horde
from conftest import HAMMER, REPO, run_python

HORDES = REPO / "examples" / "hordes"

SMALL = {
    "clock": {"step": 0.1},
    "actions": {"names": ["left", "right"]},
    "signal": [{"name": "x"}, {"name": "y", "missing": "hold"}],
    "feature_set": [{"name": "f", "component": [
        {"type": "tiles", "inputs": [{"signal": "x", "min": 0, "max": 1, "tiles": 4},
                                     {"signal": "y", "min": 0, "max": 1, "tiles": 4}],
         "tilings": 4},
        {"type": "bias"}]}],
    "policy": [{"name": "u", "uniform": True}, {"name": "l", "action": "left"}],
    "behaviour": {"policy": "u"},
    "demon": [
        {"name": "x_soon", "policy": "u", "features": "f", "cumulant": "x", "gamma": 0.9,
         "lambda": 0.5, "learner": {"algorithm": "td", "alpha": 0.05}},
        {"name": "y_if_left", "policy": "l", "features": "f", "cumulant": "y", "gamma": 0.5,
         "lambda": 0.0, "learner": {"algorithm": "gtd", "alpha": 0.05, "eta": 0.1}},
    ],
}


def random_stream(n=200, seed=1):
    rng = np.random.default_rng(seed)
    return [(rng.random(2), int(rng.integers(2))) for _ in range(n)]


def feed(h, stream):
    out = []
    for obs, a in stream:
        h.step(obs, a, 0.5)
        out.append(h.predictions())
    return np.array(out)


def test_sources_dict_text_and_file(tmp_path):
    by_dict = horde.Horde(spec=SMALL)
    text = horde.horde_toml(SMALL)
    by_text = horde.Horde(text=text, name="small.toml")
    (tmp_path / "small.toml").write_text(text)
    by_path = horde.Horde(tmp_path / "small.toml")
    assert by_dict.sensors == ["x", "y"] and by_dict.actions == ["left", "right"]
    assert by_dict.demon_names == ["x_soon", "y_if_left"] and by_dict.n_demons == 2
    assert by_text.file == "small.toml"
    stream = random_stream()
    p = feed(by_dict, stream)
    np.testing.assert_array_equal(p, feed(by_text, stream))
    np.testing.assert_array_equal(p, feed(by_path, stream))
    assert p.shape == (200, 2) and np.all(np.isfinite(p)) and np.any(p != 0)
    assert by_dict.counters["updates"] == 199


def test_counters_count_clamped_and_nonfinite_steps():
    # "double": gamma = 2 x, above 1 (clamped) where x > 0.5. "root": cumulant
    # sqrt(x - 0.5), NaN where x < 0.5; a step into such a state is not
    # learned, and counted, when the step before it could have been.
    spec = dict(SMALL, signal=[{"name": "x"}, {"name": "y"}], demon=[
        {"name": "double", "policy": "u", "features": "f", "cumulant": "x", "gamma": "2 * x",
         "lambda": 0.5, "learner": {"algorithm": "td", "alpha": 0.05}},
        {"name": "root", "policy": "u", "features": "f", "cumulant": "sqrt(x - 0.5)",
         "gamma": 0.5, "lambda": 0.5, "learner": {"algorithm": "td", "alpha": 0.05}},
    ])
    h = horde.Horde(spec=spec)
    assert h.counters["clamped"] == 0 and h.counters["nonfinite"] == 0
    #   x:      0.6  0.3  0.2  0.7  0.4  0.9  0.8  0.1
    #   clamp:   1    .    .    1    .    1    1    .    -> 4
    #   root:   ok   NaN  NaN  ok   NaN  ok   ok   NaN  -> 3 steps not learned
    #           (0.3 after 0.6, 0.4 after 0.7, 0.1 after 0.8; 0.2 follows a NaN)
    for x in [0.6, 0.3, 0.2, 0.7, 0.4, 0.9, 0.8, 0.1]:
        h.step([x, 0.5], 0, 0.5)
    assert h.counters["clamped"] == 4
    assert h.counters["nonfinite"] == 3
    assert h.counters["observations"] == 8


def test_builtin_hordes():
    assert "critterbot.toml" in horde.builtin_hordes()
    h = horde.Horde(builtin="critterbot.toml")
    assert h.n_demons == 1099 and len(h.sensors) == 33
    assert h.file == "(built in) critterbot.toml"


def test_dict_and_array_observations_agree():
    a, b = horde.Horde(spec=SMALL), horde.Horde(spec=SMALL)
    b.observation_names = ["z", "y", "x"]  # a robot's order, with a sensor the horde ignores
    for obs, act in random_stream(50):
        a.step({"x": obs[0], "y": obs[1], "unused": 3.0}, ["left", "right"][act], 0.5)
        b.step(np.array([7.0, obs[1], obs[0]]), act, 0.5)
        np.testing.assert_array_equal(a.predictions(), b.predictions())
        np.testing.assert_array_equal(a.values(), b.values())
    out = np.empty(2)
    assert a.predictions(out=out) is not None and np.array_equal(out, a.predictions())
    np.testing.assert_array_equal(a.weights("x_soon"), b.weights(0))


def read_log(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    sensors = np.array([[float(v) for v in r[3:]] for r in rows])
    return header[3:], [r[1] for r in rows], [float(r[2]) for r in rows], sensors


def test_same_predictions_as_horde_run_on_a_log(cli, tmp_path):
    """1,099 demons on 300 recorded Critterbot steps, through Python and through
    `horde run --log`: the CLI writes predictions with 9 significant digits."""
    hordefile = HORDES / "critterbot.toml"
    log = tmp_path / "run.csv"
    rc, _, err = cli("run", hordefile, "--robot", "critterbot", "--steps", 300, "--record", log,
                     "--quiet")
    assert rc == 0, err
    demons = ["time_to_obstacle", "time_to_stop", "ir0_in_8", "light0_if_left_3", "max_light0"]
    rc, _, err = cli("run", hordefile, "--log", log, "--out", tmp_path / "pred.csv", "--demons",
                     ",".join(demons), "--quiet")
    assert rc == 0, err
    with open(tmp_path / "pred.csv") as f:
        expected = np.array([[float(v) for v in r[2:]] for r in list(csv.reader(f))[1:]])

    h = horde.Horde(hordefile)
    names, actions, b, sensors = read_log(log)
    h.observation_names = names
    index = [h.demon_index(d) for d in demons]
    got = []
    for obs, a, p in zip(sensors, actions, b):
        h.step(obs, a, p)
        got.append(h.predictions()[index])
    assert len(got) == len(expected) == 300
    np.testing.assert_allclose(np.array(got), expected, rtol=1e-8, atol=1e-9)


def run_on_robot(h, env, steps, seed):
    """The horde's behaviour on the robot, sampled with numpy."""
    rng = np.random.default_rng(seed)
    h.observation_names = env.observation_space.names
    obs, _ = env.reset(seed=seed)
    predictions = []
    for _ in range(steps):
        h.observe(obs)
        probs = h.behaviour()
        if probs is None:
            probs = np.full(len(h.actions), 1 / len(h.actions))
        a = int(rng.choice(len(probs), p=probs))
        h.act(a, probs[a])
        predictions.append(h.predictions())
        obs, *_ = env.step(h.actions[a])
    return np.array(predictions)


def test_a_horde_on_a_robot():
    def once():
        h = horde.Horde(builtin="critterbot.toml")
        h.track_returns(["ir0_in_8", "time_to_obstacle"])
        env = horde.make_env("critterbot", time_step=h.time_step, seed=2)
        return h, run_on_robot(h, env, 300, seed=2)

    h, p = once()
    _, again = once()
    np.testing.assert_array_equal(p, again)  # repeatable for a seed
    assert p.shape == (300, 1099) and np.all(np.isfinite(p))
    assert h.counters["updates"] == 299
    r = h.completed_returns()
    k = h.demon_index("ir0_in_8")
    assert np.count_nonzero(r["demon"] == k) > 100
    assert set(r["demon"].tolist()) <= {k, h.demon_index("time_to_obstacle")}
    assert len(r["prediction"]) == len(r["return"]) == len(r["closed_at"]) == len(r["t"])
    assert len(h.completed_returns()["t"]) == 0  # taken
    assert h.return_stats("ir0_in_8")["count"] > 100


def test_checkpoint_round_trip(tmp_path):
    stream = random_stream(300, seed=3)
    a = horde.Horde(spec=SMALL)
    feed(a, stream[:150])
    a.save(tmp_path / "h.ckpt")
    b = horde.Horde(spec=SMALL)
    b.restore(tmp_path / "h.ckpt")
    np.testing.assert_array_equal(feed(a, stream[150:]), feed(b, stream[150:]))
    other = dict(SMALL, demon=SMALL["demon"][:1])
    with pytest.raises(ValueError):
        horde.Horde(spec=other).restore(tmp_path / "h.ckpt")
    with pytest.raises(FileNotFoundError):
        b.restore(tmp_path / "none.ckpt")


def test_horde_file_errors_have_the_cli_messages(cli, tmp_path):
    bad = dict(SMALL, demon=[dict(SMALL["demon"][0], cumulant="xx + 1")])
    path = tmp_path / "bad.toml"
    path.write_text(horde.horde_toml(bad))
    rc, _, err = cli("check", path)
    assert rc == 2
    with pytest.raises(ValueError) as e:
        horde.Horde(path)
    assert str(e.value) == err.strip().removeprefix("horde check: ")
    assert 'unknown signal or demon "xx"' in str(e.value)
    with pytest.raises(FileNotFoundError, match="cannot open the horde file"):
        horde.Horde(tmp_path / "none.toml")


def test_bad_arguments():
    h = horde.Horde(spec=SMALL)
    with pytest.raises(TypeError, match="exactly one of"):
        horde.Horde()
    with pytest.raises(KeyError, match="no built-in horde file"):
        horde.Horde(builtin="nope.toml")
    with pytest.raises(KeyError, match=r'observation has no sensor "y"'):
        h.step({"x": 0.5}, 0, 0.5)
    with pytest.raises(ValueError, match=r"observation: 3 readings, but the horde reads 2"):
        h.step([0.1, 0.2, 0.3], 0, 0.5)
    with pytest.raises(ValueError, match=r'action "up" is not an action of <dict>'):
        h.step([0.1, 0.2], "up", 0.5)
    with pytest.raises(ValueError, match=r"behaviour_probability = 0 is out of range"):
        h.step([0.1, 0.2], 0, 0.0)
    with pytest.raises(KeyError, match=r'no demon "x_son" in <dict> \(did you mean "x_soon"'):
        h.weights("x_son")
    with pytest.raises(KeyError, match="observation_names has no sensor"):
        h.observation_names = ["x"]
    with pytest.raises(TypeError, match="cannot be written in a horde file"):
        horde.Horde(spec=dict(SMALL, clock={"step": None}))
    assert h.counters["observations"] == 0  # nothing was learned from a bad step


def test_string_arguments_are_checked():
    with pytest.raises(TypeError, match=r"^text: expected a str, got int$"):
        horde.Horde(text=5)
    with pytest.raises(TypeError, match=r"^builtin: expected a str, got int$"):
        horde.Horde(builtin=5)


def test_a_failed_observation_names_assignment_keeps_the_previous_names():
    h = horde.Horde(spec=SMALL)
    h.observation_names = ["y", "x", "extra"]
    with pytest.raises(KeyError, match='observation_names has no sensor "y"'):
        h.observation_names = ["x", "z"]
    assert h.observation_names == ["y", "x", "extra"]
    with pytest.raises(ValueError, match="observation: 0 readings, but observation_names has 3"):
        h.observe(np.zeros(0))
    reference = horde.Horde(spec=SMALL)
    for y, x in [(0.2, 0.7), (0.9, 0.4), (0.5, 0.1)]:
        h.step([y, x, 9.0], 0, 0.5)  # in the order of observation_names
        reference.step({"x": x, "y": y}, 0, 0.5)
    assert np.any(reference.values() != 0)
    np.testing.assert_array_equal(h.values(), reference.values())
    with pytest.raises(TypeError, match="observation_names: expected a sequence of sensor names"):
        h.observation_names = 5
    assert h.observation_names == ["y", "x", "extra"]
    h.observation_names = None
    assert h.observation_names is None


def test_a_failed_observation_names_assignment_does_not_crash():
    """A half-set mapping once let an empty array through to an
    out-of-bounds read (a segfault)."""
    p = run_python("""
import numpy as np, horde
h = horde.Horde(builtin="nexting.toml")
try:
    h.observation_names = h.sensors[:3]
except KeyError:
    pass
for obs in (np.zeros(0), []):
    try:
        h.observe(obs)
    except ValueError:
        pass
    h.act(0, 0.5)
print("ok")
""")
    assert p.returncode == 0 and p.stdout.strip() == "ok", (p.returncode, p.stderr[-2000:])


def test_track_returns_checks_every_demon_before_changing_anything():
    h = horde.Horde(spec=SMALL)
    h.track_returns(["x_soon"])
    with pytest.raises(KeyError, match='no demon "nope"'):
        h.track_returns(["y_if_left", "nope"])
    with pytest.raises(IndexError, match="demon = 7 is out of range"):
        h.track_returns(7)
    feed(h, random_stream(100))
    rows = h.completed_returns()
    assert len(rows["demon"]) > 0 and set(rows["demon"].tolist()) == {0}  # still x_soon only
    h.track_returns(1)  # one index
    feed(h, random_stream(100, seed=2))
    assert set(h.completed_returns()["demon"].tolist()) == {1}


def test_a_horde_refuses_a_second_thread():
    """Two threads stepping one Horde and a third reading it: each call that
    meets another thread's observe() raises RuntimeError (before the fix they
    raced on the engine's state)."""
    p = run_python(f"""
import numpy as np, horde
h = horde.Horde(builtin="nexting.toml")
obs = np.zeros(len(h.sensors))
SECONDS = 0.5
CALLS = [lambda: h.step(obs, 0, 0.5), lambda: h.step(obs, 1, 0.5),
         lambda: (h.predictions(), h.weights(0), h.counters)]
{HAMMER}
""")
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    result = json.loads(p.stdout.splitlines()[-1])
    assert result["other"] == [] and result["busy"] > 0, result
    h = horde.Horde(spec=SMALL)  # and a Horde used from one thread is unaffected
    feed(h, random_stream(10))
    assert h.counters["observations"] == 10


def test_checks_count_each_demons_quantities_and_unusable_policy_weights():
    # "double": gamma = 2 x, clamped above 1 where x > 0.5 (4 of the 8 states);
    # "root": cumulant sqrt(x - 0.5), not finite where x < 0.5 (4 states).
    # Policy "bad" has weights (x - 99990, 1): negative everywhere, so it is
    # uniform at every state and each state is counted.
    spec = dict(SMALL, signal=[{"name": "x"}, {"name": "y"}],
                policy=SMALL["policy"] + [{"name": "bad",
                                           "weights": {"left": "x - 99990", "right": 1}}],
                demon=[
        {"name": "double", "policy": "u", "features": "f", "cumulant": "x", "gamma": "2 * x",
         "lambda": 0.5, "learner": {"algorithm": "td", "alpha": 0.05}},
        {"name": "root", "policy": "u", "features": "f", "cumulant": "sqrt(x - 0.5)",
         "gamma": 0.5, "lambda": 0.5, "learner": {"algorithm": "td", "alpha": 0.05}},
    ])
    h = horde.Horde(spec=spec)
    for x in [0.6, 0.3, 0.2, 0.7, 0.4, 0.9, 0.8, 0.1]:
        h.step([x, 0.5], 0, 0.5)
    double, root = h.checks("double"), h.checks(1)
    assert double["states"] == 8 and double["valid_steps"] == 8
    assert double["clamped_gamma"] == 4 and double["clamped_lambda"] == 0
    assert root["nonfinite_cumulant"] == 4 and root["valid_steps"] == 4
    assert h.counters["nonfinite_cumulant"] == 4 and h.counters["clamped_gamma"] == 4
    bad = h.policy_checks("bad")
    assert bad == {"states": 8, "nonfinite": 0, "negative": 8, "all_zero": 0, "invalid": 8}
    assert h.policy_checks(0)["states"] == 0  # a fixed policy has nothing to check
    assert h.counters["invalid_policy"] == 8
    with pytest.raises(KeyError, match="no policy \"bd\""):
        h.policy_checks("bd")
    with pytest.raises(IndexError, match="out of range"):
        h.policy_checks(7)


def test_completed_returns_tell_excluded_returns_from_counted_ones():
    # "y_next_if_left" follows "l" (always left) under a uniform behaviour,
    # with matched-only returns over one step (gamma = 0): a return from a
    # step on which the behaviour went right has weight 0 and is excluded
    # from return_stats, about half of them.
    spec = dict(SMALL, demon=[
        {"name": "y_next_if_left", "policy": "l", "features": "f", "cumulant": "y", "gamma": 0,
         "lambda": 0.0, "learner": {"algorithm": "gtd", "alpha": 0.05, "eta": 0.1}}])
    h = horde.Horde(spec=spec)
    h.track_returns("y_next_if_left")
    feed(h, random_stream(200))
    rows = h.completed_returns()
    excluded, counted = rows["excluded"], rows["counted"]
    assert 50 < np.count_nonzero(excluded) < 150
    assert excluded.dtype == bool and counted.dtype == bool
    assert excluded.any() and counted.any()
    assert not np.any(excluded & counted)
    np.testing.assert_array_equal(rows["weight"][excluded], 0.0)
    stats = h.return_stats("y_next_if_left")
    assert np.count_nonzero(excluded) == stats["excluded"]
    assert np.count_nonzero(counted) == stats["count"]
    # The mean of the counted returns is the one the online check reports.
    assert np.mean(rows["return"][counted]) == pytest.approx(stats["mean_return"], rel=1e-12)


def test_return_summary_names_the_demon():
    h = horde.Horde(spec=SMALL)
    feed(h, random_stream(50))
    for name in h.demon_names:  # y_if_left is demon 0 of its unit
        line = h.return_summary(name)
        assert line.startswith(f'demon "{name}": '), line
        assert "demon 0" not in line and "demon 1:" not in line
    assert "matched stretches only" in h.return_summary("y_if_left")


def test_the_worked_examples_of_the_horde_file_page_are_the_shipped_files():
    # Every key a worked example of docs/horde-file.md gives has the shipped
    # file's value (an example may leave parts out, as light seeking does).
    import re
    import tomllib
    doc = (REPO / "docs" / "horde-file.md").read_text()
    part = doc[doc.index("## Worked examples"):]
    blocks = re.findall(r"\n### ([^\n]*)\n.*?```toml\n(.*?)```", part, re.S)
    shipped = {"Time to stop": "time_to_stop", "Eight spinning control demons": "spinning_control",
               "Light seeking": "light_seeking", "Nexting": "nexting"}

    def same(doc_value, file_value, where):
        if isinstance(doc_value, dict):
            assert isinstance(file_value, dict), where
            for k, v in doc_value.items():
                assert k in file_value, f"{where}.{k} is not in the shipped file"
                same(v, file_value[k], f"{where}.{k}")
        elif isinstance(doc_value, list) and doc_value and isinstance(doc_value[0], dict) \
                and "name" in doc_value[0]:
            by_name = {t.get("name"): t for t in file_value}
            for t in doc_value:
                assert t["name"] in by_name, f"{where}: no {t['name']} in the shipped file"
                same(t, by_name[t["name"]], f"{where}[{t['name']}]")
        else:
            assert doc_value == file_value, where

    checked = set()
    for title, text in blocks:
        for lead, name in shipped.items():
            if title.startswith(lead):
                path = REPO / "examples" / "hordes" / f"{name}.toml"
                same(tomllib.loads(text), tomllib.loads(path.read_text()), name)
                checked.add(name)
    assert checked == set(shipped.values())
