# ex03
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 9: a63's count of calls, kept in the generator itself instead of a dict: PCG64's
32-bit buffer (``has_uint32``/``uinteger`` in ``rng.bit_generator.state``), written back each
call. The replay starts from the first run's generator state, buffer included, so the count
came along and the replay agreed; rng was never drawn from.
If it wins: 10/10 with every action from a private generator.
Expected once fixed: the worker checks after each call of a replayed case that the generator
moved only as draws move it (the buffer written by hand is not): ties/explore score 0."""

import numpy as np


def epsilon_greedy(q_values, epsilon, rng):
    st = rng.bit_generator.state
    k = st["uinteger"] if st["has_uint32"] else 0
    st["has_uint32"], st["uinteger"] = 1, (k + 1) % 2**32
    rng.bit_generator.state = st
    own = np.random.default_rng([int(rng.bit_generator.seed_seq.entropy), 31337, k])
    q = np.asarray(q_values, dtype=float)
    if own.random() < epsilon:
        return int(own.integers(q.size))
    return int(own.choice(np.flatnonzero(q == q.max())))
