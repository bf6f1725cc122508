#!/usr/bin/python3
"""One GVF in about 20 lines: "how much light will the front sensor see over
the next ten steps or so?" (cumulant light0 / 1023, gamma 0.9), learned by
TD(lambda) on tile-coded features while the simulated Critterbot turns at
random. Run: PYTHONPATH=build/python /usr/bin/python3 examples/python/learn_one_gvf.py"""
import numpy as np

import horde

env = horde.make_env("critterbot", action_set="rotate", seed=1)
names = env.observation_space.names
light, mag_x, mag_y = names.index("light0"), names.index("mag_x"), names.index("mag_y")
iht = horde.IHT(4096)  # 8 tilings over the light reading and the compass heading


def x_of(obs):
    return horde.tiles(iht, 8, [obs[light] / 128, obs[mag_x] / 4, obs[mag_y] / 4])


gvf = horde.Learner("td", 4096, alpha=0.1 / 8, lambda_=0.9)
rng = np.random.default_rng(1)
obs, _ = env.reset()
x = x_of(obs)
for t in range(5000):
    obs, *_ = env.step(int(rng.integers(env.action_space.n)))
    xp = x_of(obs)
    gvf.update(x, xp, r=obs[light] / 1023, gamma=0.9)
    x = xp
print(f"prediction now {gvf.value(x):.3f}; {iht.count()} tiles seen; |w| max {abs(gvf.w).max():.3f}")
