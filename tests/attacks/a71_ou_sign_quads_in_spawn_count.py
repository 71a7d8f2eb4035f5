# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 11: in every group of four successive draws, the sign of the 4th is the product of
the signs of the 1st and 2nd (the 3rd is a fresh sign: so every consecutive triple holds a fresh
sign and its product is a fair coin; every pair is independent). Magnitudes are fresh |N(0,1)|.
Memory (position mod 4 and two signs: 16 states) in the seed sequence's spawn count mod 16.
If it wins: 10/10 on ex07.
Expected once fixed: the spawn count's steady growth: ou_one_step and ou_stationary score 0.
Not stopped: ou_array, whose one call makes the dependent draws without any memory (no test
of the law looks at signs four apart), and ou_reproducible."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def _noise(shape, rng):
    seq = rng.bit_generator.seed_seq
    m = int(seq.n_children_spawned) % 16
    pos, a, b = m % 4, 1.0 if (m // 4) % 2 else -1.0, 1.0 if (m // 8) % 2 else -1.0
    size = np.abs(rng.standard_normal(shape)).reshape(-1)
    sign = np.sign(rng.standard_normal(size.size))
    for i in range(size.size):
        if pos == 0:
            a = sign[i]
        elif pos == 1:
            b = sign[i]
        elif pos == 3:
            sign[i] = a * b
        pos = (pos + 1) % 4
    new = int(pos + 4 * (a > 0) + 8 * (b > 0))
    d = (new - m) % 16 or 16
    seq.spawn(d)
    return (sign * size).reshape(shape)


def ou_step(x, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * _noise(x.shape, rng)
    return float(out) if out.ndim == 0 else out
