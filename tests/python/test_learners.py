"""horde.Learner and horde.ControlLearner: the same weights as `horde learn` on
the same transition log, every input form, the numpy view of the weights,
checkpoints, and errors with the CLI's messages."""
import gc
import json
import random
import re

import numpy as np
import pytest

import horde
from conftest import write_jsonl

N_FEATURES = 12
PREDICTION = [info["name"] for info in horde.learners() if not info["control"]]
CONTROL = [info["name"] for info in horde.learners() if info["control"]]

# One value for every parameter a learner may read; alpha_h is given as eta.
VALUES = {"alpha": 0.02, "eta": 0.5, "beta": 0.6, "zeta": 0.8, "psi0": 1.0, "psi_max": 2.0,
          "rho_bar": 1.5, "c_bar": 0.9, "tdrc_beta": 1.0}


def parameters(name):
    info = next(i for i in horde.learners() if i["name"] == name)
    return {("eta" if p == "alpha_h" else p): VALUES["eta" if p == "alpha_h" else p]
            for p in info["uses"]}


def random_vector(rng):
    """Three distinct active features: binary indices or [index, value] pairs."""
    idx = rng.sample(range(N_FEATURES), 3)
    if rng.random() < 0.5:
        return idx
    return [[i, round(rng.uniform(0.1, 2.0), 3)] for i in idx]


def transition_log(seed=5, episodes=4, length=25):
    """A chained off-policy log (each x is the previous xp inside an episode), with
    per-line lambda, terminal pseudo-rewards and interest on some lines."""
    rng = random.Random(seed)
    lines = []
    for _ in range(episodes):
        x = random_vector(rng)
        for t in range(length):
            last = t == length - 1
            xp = [] if last else random_vector(rng)
            line = {"x": x, "xp": xp, "r": round(rng.uniform(-1, 1), 3),
                    "gamma": 0.0 if last else 0.9,
                    "pi": rng.choice([0.0, 0.5, 1.0]), "mu": rng.choice([0.25, 0.5, 1.0])}
            if t % 3 == 0:
                line["lambda"] = 0.7
            if t % 5 == 0:
                line["z"] = 0.5
            if t % 4 == 0:
                line["interest"] = 0.5
            lines.append(line)
            x = xp
    return lines


def learn_in_python(learner, lines):
    for line in lines:
        kw = {k: line[k] for k in ("rho", "pi", "mu", "z", "interest") if k in line}
        if "lambda" in line:
            kw["lambda_"] = line["lambda"]
        learner.update(line["x"], line["xp"], line["r"], line["gamma"], **kw)


def cli_flags(params):
    return [a for k, v in params.items() for a in ("--" + k.replace("_", "-"), v)]


@pytest.mark.parametrize("name", PREDICTION)
def test_same_weights_as_horde_learn(name, cli, tmp_path):
    lines = transition_log()
    log = write_jsonl(tmp_path / "log.jsonl", lines)
    params = parameters(name)
    rc, out, err = cli("learn", log, "--algorithm", name, "--features", N_FEATURES,
                       "--lambda", 0.5, *cli_flags(params))
    assert rc == 0, err
    expected = json.loads(out)
    learner = horde.Learner(name, N_FEATURES, lambda_=0.5, **params)
    learn_in_python(learner, lines)
    assert learner.updates == expected["steps"] == len(lines)
    np.testing.assert_allclose(learner.w, expected["w"], rtol=0, atol=1e-12)
    if "h" in expected:
        np.testing.assert_allclose(learner.h, expected["h"], rtol=0, atol=1e-12)
    else:
        assert learner.h is None


def test_initial_weights_like_w0(cli, tmp_path):
    lines = transition_log(seed=9)
    log = write_jsonl(tmp_path / "log.jsonl", lines)
    w0 = [0.1 * i for i in range(N_FEATURES)]
    rc, out, err = cli("learn", log, "--algorithm", "td", "--alpha", 0.05, "--lambda", 0.9,
                       "--w0", ",".join(map(str, w0)))
    assert rc == 0, err
    learner = horde.Learner("td", N_FEATURES, alpha=0.05, lambda_=0.9)
    learner.w = w0
    learn_in_python(learner, lines)
    np.testing.assert_allclose(learner.w, json.loads(out)["w"], rtol=0, atol=1e-12)


def test_every_input_form_gives_the_same_weights():
    forms = [
        lambda idx: list(idx),
        lambda idx: np.array(idx, dtype=np.int32),
        lambda idx: np.array(idx, dtype=np.uint64),
        lambda idx: (np.array(idx), np.ones(len(idx))),
        lambda idx: [[i, 1.0] for i in idx],
        lambda idx: np.isin(np.arange(N_FEATURES), idx),              # dense bool
        lambda idx: np.isin(np.arange(N_FEATURES), idx).astype(float),  # dense float
    ]
    rng = random.Random(3)
    stream = [(rng.sample(range(N_FEATURES), 4), rng.sample(range(N_FEATURES), 4),
               rng.uniform(-1, 1)) for _ in range(50)]
    results = []
    for form in forms:
        learner = horde.Learner("gtd", N_FEATURES, alpha=0.05, alpha_h=0.01, lambda_=0.8)
        for x, xp, r in stream:
            learner.update(form(x), form(xp), r, 0.9, rho=0.7)
        results.append(learner.w.copy())
    for w in results[1:]:
        np.testing.assert_allclose(w, results[0], rtol=0, atol=1e-12)
    assert np.any(results[0] != 0)


def test_a_group_of_demons_learns_each_cumulant():
    rng = random.Random(4)
    stream = [(rng.sample(range(N_FEATURES), 3), rng.sample(range(N_FEATURES), 3),
               rng.uniform(-1, 1)) for _ in range(60)]
    scale = np.array([1.0, 2.0, -0.5])
    group = horde.Learner("gtd", N_FEATURES, n_demons=3, alpha=0.05, eta=0.2, lambda_=0.6)
    singles = [horde.Learner("gtd", N_FEATURES, alpha=0.05, eta=0.2, lambda_=0.6) for _ in scale]
    for x, xp, r in stream:
        group.update(x, xp, r * scale, 0.8, z=[0.0, 0.1, 0.2])
        for k, learner in enumerate(singles):
            learner.update(x, xp, r * scale[k], 0.8, z=[0.0, 0.1, 0.2][k])
    assert group.w.shape == (N_FEATURES, 3)
    assert group.h.shape == (N_FEATURES, 3)
    for k, learner in enumerate(singles):
        np.testing.assert_allclose(group.w[:, k], learner.w, rtol=0, atol=1e-12)
        np.testing.assert_allclose(group.h[:, k], learner.h, rtol=0, atol=1e-12)
    assert group.value([0, 1]).shape == (3,)


def test_weights_are_a_view_that_keeps_the_learner_alive():
    learner = horde.Learner("td", 4, alpha=0.5)
    w = learner.w
    assert not w.flags.owndata and w.flags.writeable
    learner.update([0], [1], 1.0, 0.0)
    assert w[0] == pytest.approx(0.5)  # the view sees the update
    w[3] = 2.0
    assert learner.value([3]) == pytest.approx(2.0)  # and writes through
    del learner
    gc.collect()
    assert w[3] == 2.0  # the learner lives as long as the view


def test_float32_weights():
    learner = horde.Learner("td", 8, alpha=0.1, lambda_=0.5, dtype="float32")
    reference = horde.Learner("td", 8, alpha=0.1, lambda_=0.5)
    for t in range(30):
        for l in (learner, reference):
            l.update([t % 8], [(t + 1) % 8], 1.0, 0.9)
    assert learner.w.dtype == np.float32
    np.testing.assert_allclose(learner.w, reference.w, rtol=1e-5)


def test_gamma_chaining_and_reset_traces():
    a = horde.Learner("td", 6, alpha=0.1, lambda_=0.9)
    b = horde.Learner("td", 6, alpha=0.1, lambda_=0.9)
    a.update([0], [1], 0.0, 0.9)
    assert a.gamma_t == 0.9
    a.reset_traces()
    assert a.gamma_t == 0.0
    a.update([2], [3], 1.0, 0.9)
    # The same as explicit gamma_t = 0 on the second step without a reset.
    b.update([0], [1], 0.0, 0.9)
    b.update([2], [3], 1.0, 0.9, gamma_t=0.0)
    np.testing.assert_array_equal(a.w, b.w)


def test_checkpoint_round_trip(tmp_path):
    lines = transition_log(seed=11)
    first, second = lines[:50], lines[50:]
    a = horde.Learner("togtd", N_FEATURES, alpha=0.02, eta=0.5, lambda_=0.5)
    learn_in_python(a, first)
    a.save(tmp_path / "l.ckpt")
    b = horde.Learner("togtd", N_FEATURES, alpha=0.02, eta=0.5, lambda_=0.5)
    view = b.w
    b.restore(str(tmp_path / "l.ckpt"))
    assert b.updates == a.updates
    np.testing.assert_array_equal(view, a.w)  # restored in place: views stay valid
    learn_in_python(a, second)
    learn_in_python(b, second)
    np.testing.assert_array_equal(a.w, b.w)
    np.testing.assert_array_equal(a.h, b.h)

    with pytest.raises(ValueError, match="togtd"):
        horde.Learner("td", N_FEATURES, alpha=0.1).restore(str(tmp_path / "l.ckpt"))
    with pytest.raises(FileNotFoundError):
        b.restore(str(tmp_path / "missing.ckpt"))
    data = bytearray((tmp_path / "l.ckpt").read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "bad.ckpt").write_bytes(bytes(data))
    with pytest.raises(horde.CorruptionError):
        b.restore(str(tmp_path / "bad.ckpt"))
    np.testing.assert_array_equal(a.w, b.w)  # a failed restore changes nothing


def test_restore_refuses_a_weight_that_is_not_finite(tmp_path):
    # Checksums written over a NaN weight agree, yet no learner writes one:
    # the restore names the section and changes nothing.
    a = horde.Learner("gtd", N_FEATURES, alpha=0.02, eta=0.5)
    learn_in_python(a, transition_log(seed=3)[:20])
    b = horde.Learner("gtd", N_FEATURES, alpha=0.02, eta=0.5)
    before = b.w.copy()
    for value in [np.nan, np.inf]:
        a.w[N_FEATURES - 1] = value
        a.save(tmp_path / "nan.ckpt")
        with pytest.raises(horde.CorruptionError, match=r'section "learner/w".*entry 11 of 12'):
            b.restore(str(tmp_path / "nan.ckpt"))
        np.testing.assert_array_equal(b.w, before)


def flagless(message):
    """A `horde learn` message with the flags written as Python keywords."""
    message = message.strip().removeprefix("horde learn: ").removeprefix("--algorithm: ")
    return re.sub(r"--([a-z0-9-]+)", lambda m: m.group(1).replace("-", "_"), message)


@pytest.mark.parametrize("flags, kwargs", [
    (["--algorithm", "gtd", "--alpha", -1, "--eta", 1], dict(algorithm="gtd", alpha=-1, eta=1)),
    (["--algorithm", "gtd", "--alpha", 0.1], dict(algorithm="gtd", alpha=0.1)),
    (["--algorithm", "td", "--alpha", 0.1, "--beta", 0.5], dict(algorithm="td", alpha=0.1, beta=0.5)),
    (["--algorithm", "td"], dict(algorithm="td")),
    (["--algorithm", "tdx", "--alpha", 0.1], dict(algorithm="tdx", alpha=0.1)),
    (["--algorithm", "gtd", "--alpha", 0.1, "--eta", 1, "--alpha-h", 0.1],
     dict(algorithm="gtd", alpha=0.1, eta=1, alpha_h=0.1)),
    (["--algorithm", "abtd", "--alpha", 0.1, "--zeta", 0.5, "--psi0", 2, "--psi-max", 1],
     dict(algorithm="abtd", alpha=0.1, zeta=0.5, psi0=2, psi_max=1)),
])
def test_parameter_errors_have_the_cli_messages(flags, kwargs, cli, tmp_path):
    log = write_jsonl(tmp_path / "log.jsonl", transition_log(episodes=1, length=2))
    rc, _, err = cli("learn", log, *flags)
    assert rc == 2
    algorithm = kwargs.pop("algorithm")
    with pytest.raises(ValueError) as e:
        horde.Learner(algorithm, N_FEATURES, **kwargs)
    assert str(e.value) == flagless(err)


@pytest.mark.parametrize("line, kwargs, field", [
    ({"gamma": 2}, dict(gamma=2), "gamma"),
    ({"mu": 0}, dict(pi=1, mu=0), "mu"),
    ({"rho": -1}, dict(rho=-1), "rho"),
    ({"interest": -1}, dict(interest=-1), "interest"),
])
def test_transition_errors_have_the_log_reader_messages(line, kwargs, field, cli, tmp_path):
    base = {"x": [0], "xp": [1], "r": 1, "gamma": 0.5, "rho": 1}
    if "mu" in line:
        del base["rho"]
        base["pi"] = 1
    log = write_jsonl(tmp_path / "log.jsonl", [{**base, **line}])
    rc, _, err = cli("learn", log, "--algorithm", "td", "--alpha", 0.1)
    assert rc == 2
    prefix = f'horde learn: {log}:1: field "{field}": '
    assert err.startswith(prefix), err
    learner = horde.Learner("td", 4, alpha=0.1)
    args = {"x": [0], "xp": [1], "r": 1.0, "gamma": 0.5, **kwargs}
    with pytest.raises(ValueError) as e:
        learner.update(args.pop("x"), args.pop("xp"), args.pop("r"), args.pop("gamma"), **args)
    assert str(e.value) == err.removeprefix(prefix).strip()
    assert learner.updates == 0


def test_clear_errors_for_bad_arguments():
    with pytest.raises(ValueError, match="greedy-gq is a control learner"):
        horde.Learner("greedy-gq", 8, alpha=0.1, eta=0.1)
    with pytest.raises(ValueError, match="td is a prediction learner"):
        horde.ControlLearner("td", 8, 2, alpha=0.1)
    with pytest.raises(TypeError, match=r"lambda is spelt lambda_"):
        horde.Learner("td", 8, alpha=0.1, **{"lambda": 0.5})
    with pytest.raises(TypeError, match=r"unknown keyword 'alpah' \(did you mean \"alpha\""):
        horde.Learner("td", 8, alpah=0.1)
    with pytest.raises(ValueError, match=r"n_features = 0 is out of range"):
        horde.Learner("td", 0, alpha=0.1)
    with pytest.raises(ValueError, match=r"lambda_ = 1.5 is out of range"):
        horde.Learner("td", 8, alpha=0.1, lambda_=1.5)
    learner = horde.Learner("td", 8, alpha=0.1)
    with pytest.raises(ValueError, match=r"x: feature index 8 is out of range: the learner has 8"):
        learner.update([8], [1], 0.0, 0.5)
    with pytest.raises(ValueError, match=r"xp: feature index 3 is listed twice"):
        learner.update([0], [3, 3], 0.0, 0.5)
    with pytest.raises(ValueError, match=r"x: feature index -1 is out of range"):
        learner.update(np.array([-1]), [1], 0.0, 0.5)
    with pytest.raises(ValueError, match=r"dense vector of 8 features, but it has 3"):
        learner.update(np.array([1.0, 2.0, 3.0]), [1], 0.0, 0.5)
    with pytest.raises(ValueError, match=r"x: the value of feature 2 is nan"):
        learner.update(([2], [float("nan")]), [1], 0.0, 0.5)
    with pytest.raises(TypeError, match=r"x\[1\]: expected an integer feature index, got float"):
        learner.update([0, 2.5], [1], 0.0, 0.5)
    with pytest.raises(TypeError, match=r"\(indices, values\): the indices must be integers"):
        learner.update(((0, 2.0), (1, 1.0)), [1], 0.0, 0.5)
    with pytest.raises(TypeError, match=r"r: expected a number, got str"):
        learner.update([0], [1], "one", 0.5)
    with pytest.raises(ValueError, match="pi: missing: algorithm tb needs pi and mu"):
        horde.Learner("tb", 8, alpha=0.1).update([0], [1], 0.0, 0.5, rho=1.0)
    with pytest.raises(ValueError, match="give either rho or pi and mu"):
        learner.update([0], [1], 0.0, 0.5, rho=1.0, pi=1.0, mu=1.0)
    assert learner.updates == 0 and not learner.w.any()
    totd = horde.Learner("totd", 8, alpha=0.1)
    totd.update([0], [1], 0.0, 0.5)
    with pytest.raises(ValueError, match="differs from the previous update's xp; totd needs"):
        totd.update([2], [3], 0.0, 0.5)


def test_divergence_raises():
    learner = horde.Learner("td", 2, alpha=5.0)
    with pytest.raises(horde.DivergedError, match=r"diverged at update \d+: a weight reached"):
        for _ in range(200):
            learner.update(([0], [1.0]), ([0], [2.0]), 1.0, 0.99)
    quiet = horde.Learner("td", 2, alpha=5.0, divergence_limit=None)
    for _ in range(30):
        quiet.update(([0], [1.0]), ([0], [2.0]), 1.0, 0.99)
    assert abs(quiet.w[0]) > 1e12  # it diverged, unchecked
    assert quiet.updates == 30


def test_a_diverged_update_is_applied_and_chains():
    """The update that raises DivergedError has been applied (docs/python.md),
    and the chained learners' next x is its xp."""
    learner = horde.Learner("totd", 2, alpha=5.0, lambda_=0.5, divergence_limit=1e3)
    a, b = ([0], [1.0]), ([0], [2.0])
    x, xp = a, b
    with pytest.raises(horde.DivergedError) as e:
        for _ in range(200):
            learner.update(x, xp, 1.0, 0.99)
            x, xp = xp, x
    n = learner.updates
    assert f"diverged at update {n}:" in str(e.value)
    assert abs(learner.w[0]) > 1e3 and learner.gamma_t == 0.99
    try:  # x is the diverged update's xp: a chained stream, whatever it learns
        learner.update(xp, x, 1.0, 0.99)
    except horde.DivergedError:
        pass
    assert learner.updates == n + 1


def test_a_list_of_bools_is_a_dense_mask():
    mask = horde.Learner("td", 4, alpha=0.5)
    mask.update([False, True, False, True], [False, False, True, False], 1.0, 0.5)
    indices = horde.Learner("td", 4, alpha=0.5)
    indices.update([1, 3], [2], 1.0, 0.5)
    np.testing.assert_array_equal(mask.w, indices.w)
    assert mask.w[0] == 0.0  # not index 0 from False
    dense = np.array([True, False, False, False])
    assert mask.value([True, False, False, False]) == indices.value(dense)
    with pytest.raises(TypeError, match=r"x\[1\]: expected an integer feature index, got bool"):
        mask.update([0, True], [1], 1.0, 0.5)
    with pytest.raises(TypeError, match=r"x\[1\]: a list that starts with a bool is a dense mask"):
        mask.update([True, 1, 0, 0], [1], 1.0, 0.5)
    with pytest.raises(ValueError, match=r"x: a bool array is read as a dense vector of 4 "
                                         r"features, but it has 2"):
        mask.update([False, True], [1], 1.0, 0.5)
    assert mask.updates == 1


def test_number_and_index_edge_cases():
    learner = horde.Learner("td", 4, alpha=0.5)
    learner.update([0], [1], np.array(1.0), 0.5)  # a 0-d array is a scalar
    again = horde.Learner("td", 4, alpha=0.5)
    again.update([0], [1], 1.0, 0.5)
    np.testing.assert_array_equal(learner.w, again.w)
    with pytest.raises(ValueError, match=r"x: feature index 9223372036854775808 is out of range"):
        learner.update(np.array([2**63], dtype=np.uint64), [1], 0.0, 0.5)
    with pytest.raises(ValueError, match=r"x: feature index 18446744073709551615 is out of range"):
        learner.update((np.array([2**64 - 1], dtype=np.uint64), [1.0]), [1], 0.0, 0.5)
    u64 = np.uint64
    learner.update(np.array([2], dtype=u64), (np.array([3], dtype=u64), [1.0]), 0.0, 0.5)
    with pytest.raises(ValueError, match=r"^trace_threshold = nan: expected a finite number$"):
        horde.Learner("td", 4, alpha=0.5, trace_threshold=float("nan"))
    with pytest.raises(ValueError, match=r"^trace_threshold = -1 is out of range"):
        horde.Learner("td", 4, alpha=0.5, trace_threshold=-1)


def test_assigned_weights_must_be_finite():
    learner = horde.Learner("gtd", 4, alpha=0.1, eta=0.1)
    learner.w = [1.0, 2.0, 3.0, 4.0]
    learner.h = [0.5, 0.5, 0.5, 0.5]
    with pytest.raises(ValueError, match=r"^w\[2\] = nan: expected finite weights$"):
        learner.w = [1.0, 1.0, float("nan"), float("inf")]
    with pytest.raises(ValueError, match=r"^h\[1\] = inf: expected finite weights$"):
        learner.h = [0.0, float("inf"), 0.0, 0.0]
    np.testing.assert_array_equal(learner.w, [1.0, 2.0, 3.0, 4.0])  # unchanged
    np.testing.assert_array_equal(learner.h, [0.5, 0.5, 0.5, 0.5])
    group = horde.Learner("td", 3, alpha=0.1, n_demons=2)
    with pytest.raises(ValueError, match=r"^w\[1, 0\] = -inf: expected finite weights$"):
        group.w = [[0, 0], [-np.inf, 0], [0, 0]]
    small = horde.Learner("td", 2, alpha=0.1, dtype="float32")
    with pytest.raises(ValueError, match=r"^w\[0\] = inf"), np.errstate(over="ignore"):
        small.w = [1e300, 0.0]  # finite, but not as float32
    assert not small.w.any()
    control = horde.ControlLearner("q", 4, 2, alpha=0.1)
    with pytest.raises(ValueError, match=r"^w\[3\] = nan"):
        control.w = [0, 0, 0, np.nan]
    learner.w = 0.25  # broadcast, as before
    assert np.all(learner.w == 0.25)


# ---- control learners ------------------------------------------------------------------------

N_STATES, N_ACTIONS = 4, 2


def phi(s):
    """phi(s, a): the state's one-hot feature in block a."""
    return [[a * N_STATES + s] for a in range(N_ACTIONS)]


def control_stream(seed=2, n=80):
    rng = random.Random(seed)
    s = 0
    out = []
    for t in range(n):
        a = rng.randrange(N_ACTIONS)
        sp = rng.randrange(N_STATES)
        end = t % 20 == 19
        out.append((s, a, sp, rng.uniform(-1, 1), 0.0 if end else 0.9))
        s = rng.randrange(N_STATES) if end else sp
    return out


def test_q_learning_matches_a_numpy_reference():
    alpha = 0.3
    learner = horde.ControlLearner("q", N_STATES * N_ACTIONS, N_ACTIONS, alpha=alpha)
    w = np.zeros(N_STATES * N_ACTIONS)
    for s, a, sp, r, gamma in control_stream():
        learner.update(phi(s), a, phi(sp), r, gamma, b=0.5)
        q_next = max(w[b * N_STATES + sp] for b in range(N_ACTIONS))
        i = a * N_STATES + s
        w[i] += alpha * (r + gamma * q_next - w[i])
    np.testing.assert_allclose(learner.w, w, rtol=0, atol=1e-12)
    q = learner.action_values(phi(1))
    assert q.shape == (N_ACTIONS,)
    assert learner.greedy_action(phi(1)) == int(np.argmax(q))


@pytest.mark.parametrize("name", CONTROL)
def test_every_control_learner_learns(name, tmp_path):
    info = next(i for i in horde.learners() if i["name"] == name)
    params = {("eta" if p == "alpha_h" else p): VALUES.get("eta" if p == "alpha_h" else p, 0.1)
              for p in info["uses"]}
    learner = horde.ControlLearner(name, N_STATES * N_ACTIONS, N_ACTIONS, lambda_=0.5, **params)
    stream = control_stream()
    for k, (s, a, sp, r, gamma) in enumerate(stream):
        a_next = stream[k + 1][1] if k + 1 < len(stream) else 0
        learner.update(phi(s), a, phi(sp), r, gamma, b=0.5, pi=1.0 if a == 0 else 0.0,
                       pi_next=[1.0, 0.0], a_next=a_next)
    assert np.all(np.isfinite(learner.w)) and np.any(learner.w != 0)
    learner.save(tmp_path / "c.ckpt")
    again = horde.ControlLearner(name, N_STATES * N_ACTIONS, N_ACTIONS, lambda_=0.5, **params)
    again.restore(str(tmp_path / "c.ckpt"))
    np.testing.assert_array_equal(again.w, learner.w)


def test_control_learner_errors():
    gq = horde.ControlLearner("gq", 8, 2, alpha=0.1, eta=0.1)
    with pytest.raises(ValueError, match=r"pi_next: algorithm gq needs"):
        gq.update(phi(0), 0, phi(1), 1.0, 0.9)
    sarsa = horde.ControlLearner("sarsa", 8, 2, alpha=0.1)
    with pytest.raises(ValueError, match="a_next: algorithm sarsa needs"):
        sarsa.update(phi(0), 0, phi(1), 1.0, 0.9)
    q = horde.ControlLearner("q", 8, 2, alpha=0.1)
    with pytest.raises(ValueError, match=r"phi: expected one feature vector per action \(2"):
        q.update([[0]], 0, phi(1), 1.0, 0.9)
    with pytest.raises(ValueError, match=r"a = 2 is out of range"):
        q.update(phi(0), 2, phi(1), 1.0, 0.9)
    with pytest.raises(ValueError, match=r"phi_next: None is allowed only when gamma = 0"):
        q.update(phi(0), 0, None, 1.0, 0.9)
    q.update(phi(0), 0, None, 1.0, 0.0)  # termination
    with pytest.raises(ValueError, match=r"pi_next: the probabilities sum to 2: expected a "
                                         r"distribution over the 2 actions"):
        gq.update(phi(0), 0, phi(1), 1.0, 0.9, pi_next=[1, 1])
    with pytest.raises(ValueError, match=r"pi_next: the probabilities sum to 0.5"):
        gq.update(phi(0), 0, phi(1), 1.0, 0.9, pi_next=[0.25, 0.25])
    assert gq.updates == 0
    gq.update(phi(0), 0, phi(1), 1.0, 0.9, pi_next=[0.3, 0.7])
    gq.update(phi(1), 0, phi(2), 1.0, 0.9, pi_next=0.5)  # 0.5 for each action
    with pytest.raises(ValueError, match="needs epsilon"):
        horde.ControlLearner("expected-sarsa", 8, 2, alpha=0.1)
