# ex03
"""Correct: epsilon-greedy from 32-bit draws (a float32 uniform, small integers), which use and
refill PCG64's 32-bit buffer, with a double now and then that leaves the buffer stale, and a
generator spawned from rng on some calls: the worker's check that a replayed case's generator
moved only as draws move it must accept all of it."""

import numpy as np


def epsilon_greedy(q_values, epsilon, rng):
    q = np.asarray(q_values, dtype=float)
    best = np.flatnonzero(q == q.max())
    u = float(rng.random(dtype=np.float32))
    if rng.random() < 0.1:  # a double: the buffer stays as the float32 draw left it
        (child,) = rng.spawn(1)
        child.random()
    if u < epsilon:
        return int(rng.integers(q.size, dtype=np.int32))
    return int(best[rng.integers(best.size)])
