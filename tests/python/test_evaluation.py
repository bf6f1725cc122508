"""Rollout evaluation from Python: Horde.run(evaluate=N) on a simulated robot
judges every demon by the true returns of its target policy from the states
the behaviour visits, without changing what the horde learns; a log has no
simulator to roll out."""
import numpy as np
import pytest

import horde
from test_run import ROBOT_HORDE


@pytest.fixture
def hordefile(tmp_path):
    path = tmp_path / "h.toml"
    path.write_text(ROBOT_HORDE)
    return path


def test_evaluating_leaves_every_prediction_bit_identical(hordefile):
    plain = horde.Horde(hordefile).run(robot="critterbot", steps=400, seed=2)
    judged = horde.Horde(hordefile).run(robot="critterbot", steps=400, seed=2, evaluate=40,
                                        evaluate_budget=50)
    np.testing.assert_array_equal(plain["predictions"], judged["predictions"])
    assert "evaluation" not in plain
    e = judged["evaluation"]
    assert e["states"] == 10 and e["skipped"] == 0
    assert e["policies"] == ["drive", "forward"]
    # One sample per demon and evaluation state, each at a step of the run
    # where a state-value demon's prediction is the one the run reported (an
    # action-value demon is judged by its value under its target policy,
    # q(S_t, forward) here, not by q(S_t, A_t)).
    assert len(e["demon"]) == 3 * 10
    assert set(e["step"]) == set(range(0, 400, 40))
    for k in range(2):
        rows = e["demon"] == k
        np.testing.assert_array_equal(e["prediction"][rows],
                                      judged["predictions"][e["step"][rows], k])
    assert e["converged"].dtype == np.bool_ and e["converged"].all()
    # ir_next's return (gamma = 0.8, closed once 0.8^j < 1e-3) takes 31 steps.
    assert (e["length"][e["demon"] == 0] == 31).all()
    # time_to_obstacle counts its steps until ir0 > 200: return == length.
    tto = e["demon"] == 2
    np.testing.assert_array_equal(e["return"][tto], e["length"][tto])
    assert set(e["nrmse"]) == {"ir_next", "ir_if_forward", "time_to_obstacle"}
    assert all(np.isfinite(v) for v in e["nrmse"].values())
    assert e["not_evaluated"] == {}
    assert e["greedy_score"] == {}


def test_a_log_has_no_simulator_to_roll_out(hordefile, tmp_path):
    h = horde.Horde(hordefile)
    h.run(robot="critterbot", steps=50, record=tmp_path / "log.csv")
    with pytest.raises(ValueError, match="simulated robot"):
        horde.Horde(hordefile).run(log=tmp_path / "log.csv", evaluate=10)


def test_excursions_from_python_learn_only_the_behaviours_steps(hordefile):
    h = horde.Horde(hordefile)
    out = h.run(robot="critterbot", steps=2000, seed=3, excursions="forward",
                excursion_probability=0.02, excursion_steps=50, recovery=(20, 40))
    x = out["excursions"]
    assert x["excursions"] > 10
    assert out["learned_rows"] == 2000
    # Excursion and recovery steps are not learned from: the stream is longer.
    assert out["rows"] == 2000 + x["excursion_steps"] + x["recovery_steps"]
    assert set(x["nrmse"]) == {"ir_if_forward", "time_to_obstacle"}
    assert "following \"forward\"" in x["summary"]
    with pytest.raises(ValueError, match="no_such_policy"):
        horde.Horde(hordefile).run(robot="critterbot", steps=10, excursions="no_such_policy")


def test_bad_evaluation_and_excursion_arguments_change_nothing(hordefile):
    h = horde.Horde(hordefile)
    with pytest.raises(ValueError, match="evaluate_budget"):
        h.run(robot="critterbot", steps=10, evaluate=5, evaluate_budget=-1)
    with pytest.raises(TypeError, match="recovery"):
        h.run(robot="critterbot", steps=10, excursions="forward", recovery=5)
    with pytest.raises(ValueError, match="recovery MIN"):
        h.run(robot="critterbot", steps=10, excursions="forward", recovery=(-1, 5))
    # Nothing was learned: the horde runs as a fresh one does.
    fresh = horde.Horde(hordefile).run(robot="critterbot", steps=50, seed=1)
    np.testing.assert_array_equal(h.run(robot="critterbot", steps=50, seed=1)["predictions"],
                                  fresh["predictions"])
