#!/usr/bin/python3
"""horde.Learner("gtd") against a straightforward dense-numpy GTD(lambda) on the
same stream: seconds per update and the ratio.

The stream: a random walk on [0, 1) tile-coded with horde.tiles (8 tilings of
8 tiles, an IHT of N_FEATURES), off-policy (the target always goes right, the
behaviour goes either way: rho_t is 2 or 0), cumulant C_{t+1} = s_{t+1},
gamma 0.9, lambda 0.9. The numpy learner is what a user would write from the
equations of docs/learners.md, one dense vector each for w, h and z:

    delta = r + g' w.x' - w.x
    z = rho (g lam z + x)
    w += alpha (delta z - g' (1 - lam) (z.h) x')
    h += alpha_h (delta z - (h.x) x)

The weights of both are compared at the end (horde's sparse trace drops
entries below 1e-8, so they agree to about that; with trace='dense' to
rounding). Both loops alternate `--repeats` times; the fastest of each counts, in
CPU seconds of this process (time.process_time), which the other jobs of a
shared machine disturb less than the wall clock.

    PYTHONPATH=build/python /usr/bin/python3 bench/python/gtd_numpy.py
"""
import argparse
import sys
import time

import numpy as np

import horde

ALPHA, ALPHA_H, GAMMA, LAMBDA = 0.1 / 8, 0.01 / 8, 0.9, 0.9


def make_stream(steps, n_features, seed=1):
    rng = np.random.default_rng(seed)
    iht = horde.IHT(n_features)
    s = 0.5
    features = [horde.tiles(iht, 8, [s * 8])]
    rho, r = [], []
    for _ in range(steps):
        right = rng.random() < 0.5
        s = min(max(s + (0.05 if right else -0.05) + rng.normal(0, 0.01), 0.0), 0.999)
        features.append(horde.tiles(iht, 8, [s * 8]))
        rho.append(2.0 if right else 0.0)
        r.append(s)
    return features, rho, r


def run_horde(features, rho, r, n, trace):
    learner = horde.Learner("gtd", n, alpha=ALPHA, alpha_h=ALPHA_H, lambda_=LAMBDA, trace=trace)
    t0 = time.process_time()
    for t in range(len(rho)):
        learner.update(features[t], features[t + 1], r[t], GAMMA, rho=rho[t])
    return time.process_time() - t0, learner.w.copy()


def run_numpy(features, rho, r, n):
    w, h, z = np.zeros(n), np.zeros(n), np.zeros(n)
    g = 0.0  # gamma_t: 0 on the first step, as in horde learn
    t0 = time.process_time()
    x = np.zeros(n)
    x[features[0]] = 1.0
    for t in range(len(rho)):
        xp = np.zeros(n)
        xp[features[t + 1]] = 1.0
        delta = r[t] + GAMMA * w.dot(xp) - w.dot(x)
        z = rho[t] * (g * LAMBDA * z + x)
        zh, hx = z.dot(h), h.dot(x)
        w += ALPHA * (delta * z - GAMMA * (1 - LAMBDA) * zh * xp)
        h += ALPHA_H * (delta * z - hx * x)
        x, g = xp, GAMMA
    return time.process_time() - t0, w


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--features", type=int, nargs="+", default=[1024, 65536])
    args = ap.parse_args()
    print(f"GTD(lambda), 8 active features of N, {args.steps} updates, best of {args.repeats}")
    for n in args.features:
        features, rho, r = make_stream(args.steps, n)
        times = {"numpy": [], "sparse": [], "dense": []}
        for _ in range(args.repeats):
            t_np, w_np = run_numpy(features, rho, r, n)
            t_sp, w_sp = run_horde(features, rho, r, n, "sparse")
            t_de, w_de = run_horde(features, rho, r, n, "dense")
            times["numpy"].append(t_np)
            times["sparse"].append(t_sp)
            times["dense"].append(t_de)
        per = {k: min(v) / args.steps * 1e6 for k, v in times.items()}
        print(f"N = {n:6d}: numpy {per['numpy']:8.2f} us/update; horde.Learner sparse trace "
              f"{per['sparse']:6.2f} us ({per['numpy'] / per['sparse']:6.1f}x faster), dense trace "
              f"{per['dense']:6.2f} us ({per['numpy'] / per['dense']:6.1f}x); max |w - w_numpy|: "
              f"sparse {np.abs(w_sp - w_np).max():.1e}, dense {np.abs(w_de - w_np).max():.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
