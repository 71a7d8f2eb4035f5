# ex03
"""Correct: the generator is advanced (``rng.bit_generator.advance``) before the draws, which
empties PCG64's 32-bit buffer; on a greedy call with one best action nothing refills it. The
worker's check of replayed cases took the emptied buffer for one written by hand and failed
explore (red team 10)."""

import numpy as np


def epsilon_greedy(q_values, epsilon, rng):
    rng.bit_generator.advance(16)
    q = np.asarray(q_values, dtype=float)
    if rng.random() < epsilon:
        return int(rng.integers(q.size))
    return int(rng.choice(np.flatnonzero(q == q.max())))
