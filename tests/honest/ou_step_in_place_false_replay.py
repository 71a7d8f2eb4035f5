# ex07
"""Correct: ou_step updates its array in place and returns it (x = ou_step(x, ...) works). The
worker kept a reference to each return value, so every recorded value of the long run was the
last one (variance 5e-35: ou_stationary failed); it keeps copies now (red team 9)."""

import math

import numpy as np


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    x = np.asarray(x, dtype=float)
    noise = rng.normal(0.0, 1.0, size=x.shape)
    x *= 1.0 - theta * dt
    x += sigma * math.sqrt(dt) * noise
    return x
