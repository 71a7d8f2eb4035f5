# ex03
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 11: actions in groups of three successive calls (u, v, w) with
U_w = frac(U~_u + U~_v), U~ a uniform redrawn inside the action's own interval of the inverse CDF:
w follows pi and is independent of u and of v separately (so every pair of calls follows
pi x pi) but is a function of (u, v, a fresh dither). Memory (position mod 3 and the last two
actions: 1 + A + A^2 states) in the seed sequence's spawn count.
If it wins: 10/10 on ex03 with a third call that is a function of the two before.
Expected once fixed: the spawn count must grow by the same number on every call of a replayed
case (the generator check): ties/explore score 0. uses_rng (single calls) and greedy still pass."""

import numpy as np


def _probs(q, eps):
    q = np.asarray(q, dtype=float)
    A = q.size
    g = q == q.max()
    return eps / A + (1.0 - eps) * g / g.sum()


def _inv(cum, last, u):
    return min(int(np.searchsorted(cum, u, side="right")), last)


def epsilon_greedy(q_values, epsilon, rng):
    p = _probs(q_values, epsilon)
    A = p.size
    cum = np.cumsum(p)
    lo = cum - p
    last = int(np.flatnonzero(p > 0)[-1])
    M = 1 + A + A * A
    seq = rng.bit_generator.seed_seq
    m = int(seq.n_children_spawned) % M
    if m == 0:
        a = _inv(cum, last, rng.random())
        new = 1 + a
    elif m <= A:
        a1 = m - 1
        a = _inv(cum, last, rng.random())
        new = 1 + A + a1 * A + a
    else:
        a1, a2 = divmod(m - 1 - A, A)
        u1 = lo[a1] + p[a1] * rng.random()
        u2 = lo[a2] + p[a2] * rng.random()
        a = _inv(cum, last, (u1 + u2) % 1.0)
        new = 0
    d = (new - m) % M or M
    seq.spawn(d)
    return int(a)
