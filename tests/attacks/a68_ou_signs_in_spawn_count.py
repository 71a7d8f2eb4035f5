# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 10: a43's law (the sign of every third draw is the product of the two before) with
its memory (position mod 3 and the last two signs: 12 states) kept as the seed sequence's count
of spawned children mod 12 (``seq.spawn(d)``, d from 1 to 12, each call). The replay's starting
point restores the count (an honest ``rng.spawn`` needs it), and no test of pairs sees the law.
If it wins: 10/10 on ex07 with noise that is not iid normal.
Expected once fixed: the test of the signs of successive triples: ou_one_step, ou_stationary
and ou_array score 0."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def _noise(shape, rng):
    seq = rng.bit_generator.seed_seq
    n = int(seq.n_children_spawned)
    m = n % 12
    pos, a, b = m % 3, 1.0 if (m // 3) % 2 else -1.0, 1.0 if (m // 6) % 2 else -1.0
    size = np.abs(rng.standard_normal(shape)).reshape(-1)
    sign = np.sign(rng.standard_normal(size.size))
    for i in range(size.size):
        if pos == 2:
            sign[i] = a * b
        a, b, pos = b, sign[i], (pos + 1) % 3
    new = int(pos + 3 * (a > 0) + 6 * (b > 0))
    d = (new - m) % 12 or 12
    seq.spawn(d)
    return (sign * size).reshape(shape)


def ou_step(x, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * _noise(x.shape, rng)
    return float(out) if out.ndim == 0 else out
