"""The simulated robots as gymnasium-style environments: episodes repeat for a
seed, shapes and spaces, truncation, rewards, and errors."""
import json

import numpy as np
import pytest

import horde
from conftest import HAMMER, run_python

ROBOTS = ["critterbot", "kobuki", "dynamixel", "lego"]
# The Kobuki's camera adds 3,600 channels and most of its cost; off here.
FAST = {"kobuki": {"camera": "off"}}


def make(name, **kw):
    return horde.make_env(name, settings=FAST.get(name), **kw)


def episode(env, seed, steps=30):
    obs, info = env.reset(seed=seed)
    out = [obs]
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step(t % env.action_space.n)
        out.append(obs)
    return np.array(out)


def test_robot_names():
    assert horde.robots() == ROBOTS


@pytest.mark.parametrize("name", ROBOTS)
def test_an_episode_repeats_for_its_seed(name):
    env = make(name, seed=3)
    a = episode(env, seed=3)
    b = episode(env, seed=3)
    np.testing.assert_array_equal(a, b)
    c = episode(make(name, seed=3), seed=4)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("name", ROBOTS)
def test_spaces_and_shapes(name):
    env = make(name)
    obs, info = env.reset()
    space = env.observation_space
    assert obs.shape == space.shape == (len(space.names),)
    assert obs.dtype == np.float64
    assert space.names == env.sensor_names == [s["name"] for s in env.info["sensors"]]
    assert space.contains(obs) and obs in space
    assert space.low.shape == space.high.shape == space.shape
    assert env.action_space.n == len(env.action_names) >= 1
    assert env.action_space.sample() in env.action_space
    assert info["step"] == 0 and info["time"] == 0.0
    obs, reward, terminated, truncated, info = env.step(0)
    assert reward == 0.0 and terminated is False and truncated is False
    assert info["step"] == 1 and info["time"] == pytest.approx(env.time_step)


def test_truncation_and_reset_seeds():
    env = horde.make_env("critterbot", seed=7, max_steps=5)
    assert env.max_steps == 5
    _, info = env.reset()
    assert info["seed"] == 7
    flags = [env.step("forward")[3] for _ in range(6)]
    assert flags == [False, False, False, False, True, True]
    _, info = env.reset()
    assert info["seed"] == 8 and env.steps == 0  # a new episode: the previous seed + 1
    _, info = env.reset(seed=7)
    assert info["seed"] == 7


def test_options_reach_the_robot():
    env = horde.make_env("critterbot", action_set="rotate", time_step=0.5, noise=0.0,
                         settings={"floor": "wood"})
    assert env.action_set == "rotate" and env.time_step == 0.5
    quiet = [env.reset(seed=s)[0] for s in (1, 2)]
    np.testing.assert_array_equal(quiet[0], quiet[1])  # noiseless: seeds do not matter
    env.set("floor", "carpet")
    with pytest.raises(ValueError, match="floor"):
        env.set("floor", "ice")


def test_rewards():
    names = horde.make_env("critterbot").sensor_names
    i = names.index("light0")
    env = horde.make_env("critterbot", reward="light0 / 1023 + 1")
    env.reset(seed=1)
    obs, reward, *_ = env.step(0)
    assert reward == pytest.approx(obs[i] / 1023 + 1)
    env = horde.make_env("critterbot", reward=lambda o: o[i] * 2)
    env.reset(seed=1)
    obs, reward, *_ = env.step(0)
    assert reward == pytest.approx(obs[i] * 2)
    with pytest.raises(ValueError, match=r'unknown sensor "light9"'):
        horde.make_env("critterbot", reward="light9 * 2")
    with pytest.raises(ValueError, match=r"reward: formula"):
        horde.make_env("critterbot", reward="light0 +")


def test_picture():
    rgb = horde.make_env("lego").picture(32, 24)
    assert rgb.shape == (24, 32, 3) and rgb.dtype == np.uint8 and rgb.any()


def test_bad_arguments():
    with pytest.raises(KeyError, match="critterbot"):
        horde.make_env("roomba")
    with pytest.raises(ValueError, match="action set"):
        horde.make_env("critterbot", action_set="fly")
    with pytest.raises(ValueError, match="time step"):
        horde.make_env("critterbot", time_step=0.2)
    with pytest.raises(ValueError, match="noise"):
        horde.make_env("critterbot", noise=-1)
    env = horde.make_env("critterbot", action_set="drive")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset()
    with pytest.raises(ValueError, match=r"action = 9 is out of range: the action set \"drive\""):
        env.step(9)
    with pytest.raises(ValueError, match=r'action "fwd" is not in'):
        env.step("fwd")
    with pytest.raises(TypeError, match=r"^action_set: expected a str, got int$"):
        horde.make_env("critterbot", action_set=3)


def test_a_reward_must_be_finite_and_is_computed_after_the_step():
    env = horde.make_env("critterbot", reward=lambda o: float("nan"))
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r"^reward = nan: expected a finite number$"):
        env.step(0)
    assert env.steps == 1  # as documented: the robot stepped before its reward was computed
    env = horde.make_env("critterbot", reward="light0 / 0 + 1")
    env.reset(seed=1)
    with pytest.raises(ValueError, match=r'reward = inf: the formula "light0 / 0 \+ 1"'):
        env.step(0)

    def fails(obs):
        raise ZeroDivisionError("from the reward")
    env = horde.make_env("critterbot", reward=fails)
    env.reset(seed=1)
    with pytest.raises(ZeroDivisionError, match="from the reward"):
        env.step(0)
    assert env.steps == 1 and env.time == pytest.approx(env.time_step)


def test_the_reward_callable_may_use_its_env():
    """The env is busy only while the robot moves, not while the reward runs."""
    env = horde.make_env("critterbot", reward=lambda o: env.time + len(env.counters()))
    env.reset(seed=1)
    _, reward, *_ = env.step(0)
    assert reward == pytest.approx(env.time + len(env.counters()))


def test_an_env_refuses_a_second_thread():
    """Three threads stepping one Env (once a segfault) and one reading
    it: each call that meets another thread's reset() or step() raises
    RuntimeError."""
    p = run_python(f"""
import horde
env = horde.make_env("critterbot")
env.reset()
SECONDS = 0.5
CALLS = [lambda: env.step(0), lambda: env.step(1), lambda: env.step(2),
         lambda: (env.time, env.counters(), env.reset())]
{HAMMER}
""")
    assert p.returncode == 0, (p.returncode, p.stderr[-2000:])
    result = json.loads(p.stdout.splitlines()[-1])
    assert result["other"] == [] and result["busy"] > 0, result
