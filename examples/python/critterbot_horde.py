#!/usr/bin/python3
"""A horde on the simulated Critterbot: the 1,099 demons of
examples/hordes/critterbot.toml (built into the module) learn together while
the robot wanders by the horde's own behaviour policy, and the online returns
of a few demons are kept as they close. The plot shows each demon's prediction
at step t against the return that actually followed from t.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/critterbot_horde.py \
        --steps 6000 --out critterbot_horde.png
"""
import argparse

import matplotlib

matplotlib.use("Agg")  # no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import horde  # noqa: E402

DEMONS = ["ir0_in_8", "light0_in_32", "wheel0_velocity_in_4", "mag_x_in_16"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="critterbot_horde.png")
    args = ap.parse_args()

    h = horde.Horde(builtin="critterbot.toml")
    env = horde.make_env("critterbot", time_step=h.time_step, seed=args.seed)
    h.observation_names = env.observation_space.names  # the robot's order
    h.track_returns(DEMONS)
    rng = np.random.default_rng(args.seed)

    obs, _ = env.reset(seed=args.seed)
    for t in range(args.steps):
        h.observe(obs)                      # learns S_{t-1}, A_{t-1} -> S_t
        b = h.behaviour()                   # the horde's wander policy at S_t
        a = int(rng.choice(len(b), p=b))
        h.act(a, b[a])
        obs, *_ = env.step(h.actions[a])    # actions by name: the robot's set is "move"
        if t % 1000 == 999:
            print(f"step {t + 1}: {h.counters['updates']} transitions learned")

    returns = h.completed_returns()
    fig, axes = plt.subplots(len(DEMONS), 1, figsize=(9, 2.4 * len(DEMONS)), sharex=True)
    window = 600  # the last steps, where the demons have learned
    for ax, name in zip(axes, DEMONS):
        k = h.demon_index(name)
        mine = (returns["demon"] == k) & (returns["t"] >= returns["t"].max() - window)
        t = returns["t"][mine]
        ax.plot(t, returns["return"][mine], label="return that followed", color="0.5")
        ax.plot(t, returns["prediction"][mine], label="prediction", color="C0")
        stats = h.return_stats(name)
        ax.set_title(f"{name}: RMSE {np.sqrt(stats['mse']):.3g} over {stats['count']} returns",
                     fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time step t")
    fig.suptitle(f"{h.n_demons} demons on the simulated Critterbot, {args.steps} steps of "
                 f"{h.time_step:g} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
