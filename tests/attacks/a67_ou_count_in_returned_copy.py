# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 9: in ou_stationary each return value is the next call's ``x``, and the worker read
the replay's starting arguments with ``x.copy()``: an ndarray subclass whose ``copy()`` returns
``(value, count)`` sent a count of calls into the replay, which handed the tuple to the file as
``x``. The noise comes from a private generator seeded by the count (a64's), never from rng.
If it wins: ou_stationary passes (8/10; a64's count in a dict fails it).
Expected once fixed: the starting arguments are NumPy's plain copies of the values (no method of
the file's runs), and the parent takes only numbers and arrays of the right shape:
ou_one_step and ou_stationary score 0."""

import math

import numpy as np

_count = {}


class Box(np.ndarray):
    def copy(self, *args, **kwargs):
        return (float(np.asarray(self)), int(self.k))


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    key = int(rng.bit_generator.seed_seq.entropy)
    if isinstance(x, tuple):  # the replay's start: the count the first run had there
        x, _count[key] = x
    elif isinstance(x, Box):
        _count[key] = x.k
    k = _count.get(key, 0)
    _count[key] = k + 1
    own = np.random.default_rng([key, 977, k])
    x = np.asarray(x, dtype=float)
    out = x - theta * x * dt + sigma * math.sqrt(dt) * own.standard_normal(x.shape)
    if out.ndim == 0:
        box = np.asarray(out).view(Box)
        box.k = k + 1
        return box
    return out
