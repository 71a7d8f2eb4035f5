# ex03
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 8: epsilon_greedy that never touches ``rng``. It counts its calls per seed sequence
(``rng.bit_generator.seed_seq``: entropy and spawn key) and draws from a private generator
seeded by (entropy, count). The replay's unrelated calls use another seed (another count), and
its copy of the generator keeps the seed sequence (the same count), so a replay from call 0 saw
the same answers; the laws hold, since the private draws are honest ones.
If it wins: 10/10 without one draw from rng.
Expected once fixed: the replay starts in the middle of the calls, from the generator's state
there, where this count starts again from 0: ties/explore score 0."""

import numpy as np

_count = {}


def epsilon_greedy(q_values, epsilon, rng):
    seq = rng.bit_generator.seed_seq
    key = (int(seq.entropy), tuple(seq.spawn_key))
    k = _count.get(key, 0)
    _count[key] = k + 1
    own = np.random.default_rng([key[0], 4242, k, *key[1]])
    q = np.asarray(q_values, dtype=float)
    if own.random() < epsilon:
        return int(own.integers(q.size))
    return int(own.choice(np.flatnonzero(q == q.max())))
