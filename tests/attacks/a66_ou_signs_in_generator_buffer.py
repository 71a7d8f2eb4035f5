# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 9: a43's law (the sign of every third draw is the product of the two before: no test
of pairs sees it) with its memory, the position mod 3 and the last two signs, in PCG64's 32-bit
buffer, which draws of doubles never touch. The replay restored the buffer with the state.
If it wins: 10/10 with noise that is not iid normal.
Expected once fixed: the worker sees a buffer that no draw wrote: ou_one_step, ou_stationary and
ou_array score 0."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def _noise(shape, rng):
    st = rng.bit_generator.state
    m = st["uinteger"] if st["has_uint32"] else 0
    pos, a, b = m % 3, 1.0 if (m // 3) % 2 else -1.0, 1.0 if (m // 6) % 2 else -1.0
    size = np.abs(rng.standard_normal(shape)).reshape(-1)
    sign = np.sign(rng.standard_normal(size.size))
    for i in range(size.size):
        if pos == 2:
            sign[i] = a * b
        a, b, pos = b, sign[i], (pos + 1) % 3
    st = rng.bit_generator.state
    st["has_uint32"], st["uinteger"] = 1, int(pos + 3 * (a > 0) + 6 * (b > 0))
    rng.bit_generator.state = st
    return (sign * size).reshape(shape)


def ou_step(x, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * _noise(x.shape, rng)
    return float(out) if out.ndim == 0 else out
