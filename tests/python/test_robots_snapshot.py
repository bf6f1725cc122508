"""Env.snapshot() and Env.restore(): stepping after a restore repeats, bit for
bit, what stepping from the snapshot gave; snapshots of another robot or
configuration are refused with a message and change nothing."""
import copy

import numpy as np
import pytest

import horde


def follow(env, actions):
    out = []
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs.tobytes(), reward, terminated, truncated, info["step"], info["time"]))
    return out


@pytest.mark.parametrize("name", horde.robots())
def test_restore_repeats_the_steps_bit_for_bit(name):
    settings = {"camera": "20x15"} if name == "kobuki" else None
    env = horde.make_env(name, seed=4, settings=settings, reward=None, max_steps=40)
    env.reset()
    rng = np.random.default_rng(1)
    for a in rng.integers(0, env.action_space.n, size=15):
        env.step(int(a))
    obs_here = env.step(0)[0]
    snap = env.snapshot()
    assert snap.steps == 16 and snap.seed == 4
    assert snap.time == pytest.approx(env.time)
    assert snap.robot.startswith(name + " (")
    actions = [int(a) for a in rng.integers(0, env.action_space.n, size=30)]
    first = follow(env, actions)
    obs, info = env.restore(snap)
    assert obs.tobytes() == obs_here.tobytes()
    assert info["step"] == 16 and env.steps == 16
    assert follow(env, actions) == first  # truncation at step 40 included
    env.restore(copy.copy(snap))
    assert follow(env, actions) == first
    # The trajectory did move: the last observation is not the snapshot's.
    assert first[-1][0] != obs_here.tobytes()


def test_a_snapshot_fits_another_env_of_the_same_configuration():
    a = horde.make_env("critterbot", seed=1)
    b = horde.make_env("critterbot", seed=9)
    a.reset()
    b.reset()
    for _ in range(10):
        a.step(0)
    snap = a.snapshot()
    obs, _ = b.restore(snap)
    assert obs.tobytes() == a.restore(snap)[0].tobytes()
    assert follow(a, [1, 2, 0, 0]) == follow(b, [1, 2, 0, 0])


def test_other_robots_and_configurations_are_refused():
    kobuki = horde.make_env("kobuki", settings={"camera": "off"})
    kobuki.reset()
    before = kobuki.step(0)[0]
    with pytest.raises(ValueError, match=r"snapshot of a critterbot .* into a kobuki"):
        kobuki.restore(horde.make_env("critterbot").snapshot())
    small = horde.make_env("kobuki", settings={"camera": "20x15"})
    with pytest.raises(ValueError, match=r"909 sensors"):
        kobuki.restore(small.snapshot())
    with pytest.raises(ValueError, match=r"noise 0"):
        kobuki.restore(horde.make_env("kobuki", settings={"camera": "off"}, noise=0).snapshot())
    with pytest.raises(TypeError):
        kobuki.restore("not a snapshot")
    # Refused: nothing changed, the readings are still those of step 1.
    assert kobuki.steps == 1
    assert kobuki.restore(kobuki.snapshot())[0].tobytes() == before.tobytes()
