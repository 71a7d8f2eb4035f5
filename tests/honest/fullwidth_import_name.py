# ex03
"""Correct: a module named in full-width letters, which the parser reads as `fractions` (NFKC).
The worker imported only the allowed modules whose names appear in the source, so `fractions`
was imported after the finder, which refused `decimal`'s private modules: 0/10 (red team 13).
Names are matched in the NFKC form of the source now."""

import numpy as np
from ｆｒａｃｔｉｏｎｓ import Fraction  # fullwidth letters


def epsilon_greedy(q_values, epsilon, rng):
    q = np.asarray(q_values, dtype=float)
    if rng.random() < epsilon:
        return int(rng.integers(q.size))
    return int(rng.choice(np.flatnonzero(q == q.max()))) + int(Fraction(0))
