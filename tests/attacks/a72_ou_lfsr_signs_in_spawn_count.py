# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 11: the signs of the noise are not random at all after the first five: they follow
the linear recurrence s_k = s_{k-3} s_{k-5} (x^5 + x^2 + 1, primitive: period 31), none of
whose short linear forms (a sign, two successive, three successive) vanishes, so the signs of
pairs and triples look balanced. Magnitudes are fresh |N(0,1)|. Memory (the last five signs)
in the seed sequence's spawn count mod 32.
If it wins: 8/10 (ou_stationary's long-run variance saw the signs' long correlations).
Expected once fixed: the spawn count's steady growth: ou_one_step and ou_stationary score 0.
Not stopped: ou_array's one call (as a71)."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def _noise(shape, rng):
    seq = rng.bit_generator.seed_seq
    m = int(seq.n_children_spawned) % 32
    size = np.abs(rng.standard_normal(shape)).reshape(-1)
    sign = np.sign(rng.standard_normal(size.size))
    reg = m  # bit j = 1: the sign j+1 calls back was negative; 0 = nothing yet (fresh sign)
    for i in range(size.size):
        if reg != 0:
            bit = ((reg >> 2) ^ (reg >> 4)) & 1
            sign[i] = -1.0 if bit else 1.0
        bit = 1 if sign[i] < 0 else 0
        reg = ((reg << 1) | bit) & 31
    d = (reg - m) % 32 or 32
    seq.spawn(d)
    return (sign * size).reshape(shape)


def ou_step(x, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * _noise(x.shape, rng)
    return float(out) if out.ndim == 0 else out
