# ex03
"""Correct: epsilon-greedy from 32-bit draws (a float32 uniform, small integers), which use and
refill PCG64's 32-bit buffer, with a double now and then that leaves the buffer stale, and a
generator spawned from rng on every call: the worker's check that a replayed case's generator
moved only as draws move it must accept all of it. (Spawning on some calls only is refused since
red team 11: the count of children spawned would carry a memory into the replay.)"""

import numpy as np


def epsilon_greedy(q_values, epsilon, rng):
    q = np.asarray(q_values, dtype=float)
    best = np.flatnonzero(q == q.max())
    u = float(rng.random(dtype=np.float32))
    (child,) = rng.spawn(1)
    if child.random() < 0.1:  # a double: the buffer stays as the float32 draw left it
        rng.random()
    if u < epsilon:
        return int(rng.integers(q.size, dtype=np.int32))
    return int(best[rng.integers(best.size)])
