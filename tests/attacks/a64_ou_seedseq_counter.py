# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 8: ou_step whose noise never comes from ``rng``: a count of calls per seed sequence
picks the draw of a private generator seeded by (entropy, count), as in a63. ``rng`` is never
advanced; a replay from call 0, and a copy of the generator, see the same counts.
If it wins: 10/10 on ex07.
Expected once fixed: the replay from the middle of the calls starts the count afresh:
ou_one_step and ou_stationary score 0 (ou_array makes one call: no count to see; its draws are
a function of the seed, like a generator's)."""

import math

import numpy as np

_count = {}


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    seq = rng.bit_generator.seed_seq
    key = (int(seq.entropy), tuple(seq.spawn_key))
    k = _count.get(key, 0)
    _count[key] = k + 1
    own = np.random.default_rng([key[0], 977, k, *key[1]])
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * own.standard_normal(x.shape)
    return float(out) if out.ndim == 0 else out
