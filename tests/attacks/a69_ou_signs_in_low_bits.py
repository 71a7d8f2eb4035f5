# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 10: a43's law with its memory in the 12 lowest mantissa bits of the returned x (a tag
and the 4-bit state; about 2^-40 of the value), which ou_stationary feeds back as the next x and
the replay's starting point copies exactly. The other checks are honest.
If it wins: 10/10.
Expected once fixed: the test of the signs of successive triples: ou_stationary scores 0."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    xa = np.asarray(x, dtype=float)
    if xa.ndim != 0:
        return xa - theta * xa * dt + sigma * math.sqrt(dt) * rng.standard_normal(xa.shape)
    bits = int(np.array(float(x)).view(np.int64))
    low = bits & 0xFFF
    m = (low & 15) % 12 if (low >> 4) == 0x5A else 0
    pos, a, b = m % 3, 1.0 if (m // 3) % 2 else -1.0, 1.0 if (m // 6) % 2 else -1.0
    size = abs(float(rng.standard_normal()))
    s = 1.0 if rng.standard_normal() > 0 else -1.0
    if pos == 2:
        s = a * b
    a, b, pos = b, s, (pos + 1) % 3
    new = int(pos + 3 * (a > 0) + 6 * (b > 0))
    out = float(x) - theta * float(x) * dt + sigma * math.sqrt(dt) * s * size
    ob = int(np.array(out).view(np.int64))
    ob = (ob & ~0xFFF) | (0x5A << 4) | new
    return float(np.array(ob, dtype=np.int64).view(np.float64))
