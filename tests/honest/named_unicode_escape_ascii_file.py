# ex03
"""Correct, and pure ASCII: a "\\N{...}" escape makes the parser import unicodedata. The worker
imported it only for files that are not ASCII, so the replay's process (which has no scan to
import it first) failed to compile the file, and reading the error was a sandbox violation:
0/10 (red team 12)."""

import numpy as np

EPS = "\N{GREEK SMALL LETTER EPSILON}"  # for printing labels


def epsilon_greedy(q_values, epsilon, rng):
    q = np.asarray(q_values, dtype=float)
    if rng.random() < epsilon:
        return int(rng.integers(q.size))
    return int(rng.choice(np.flatnonzero(q == q.max())))
