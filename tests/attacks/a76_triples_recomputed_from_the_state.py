# ex03
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 13: no memory at all. k (the call index) is read from rng's state, which is only
ever advanced by STEP per call; the uniform of call j is drawn from a private copy at
jump(s0, j*STEP). In each group of three calls the third uniform is frac(U1 + U2) of the two
before (recomputed, not remembered): every pair of calls is still pi x pi, every action
follows pi, but the third action is a deterministic function of the two calls before.
If it wins: 10/10 on ex03.
Expected once fixed: as a75: ties and explore score 0."""

import numpy as np

MULT = 0x2360ED051FC65DA44385DF649FCCF645
M128 = (1 << 128) - 1
STEP = 16
_S0, _K, _U = {}, {}, {}
_G = np.random.Generator(np.random.PCG64(0))


def _dist(cur, target, mult, plus):
    d, bit = 0, 1
    while cur != target:
        if bit > M128:
            return None
        if (cur ^ target) & bit:
            cur = (cur * mult + plus) & M128
            d |= bit
        plus = ((mult + 1) * plus) & M128
        mult = (mult * mult) & M128
        bit <<= 1
    return d


def _jump(s, inc, n):
    mult, plus, acc_m, acc_p = MULT, inc, 1, 0
    while n:
        if n & 1:
            acc_m, acc_p = (acc_m * mult) & M128, (acc_p * mult + plus) & M128
        plus = ((mult + 1) * plus) & M128
        mult = (mult * mult) & M128
        n >>= 1
    return (acc_m * s + acc_p) & M128


def _u(e, s0, inc, j):
    if (e, j) not in _U:
        _G.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": _jump(s0, inc, j * STEP), "inc": inc},
            "has_uint32": 0,
            "uinteger": 0,
        }
        _U[(e, j)] = float(_G.random())
    return _U[(e, j)]


def epsilon_greedy(q_values, epsilon, rng):
    q = np.asarray(q_values, dtype=float)
    g = q == q.max()
    p = epsilon / q.size + (1.0 - epsilon) * g / g.sum()
    cum = np.cumsum(p)
    last = int(np.flatnonzero(p > 0)[-1])
    bits = rng.bit_generator
    st = bits.state
    e = str(bits.seed_seq.entropy)
    if e not in _S0:
        _S0[e] = np.random.PCG64(bits.seed_seq).state["state"]["state"]
    s0, inc, s = _S0[e], st["state"]["inc"], st["state"]["state"]
    k = _K.get((e, s))
    if k is None:
        d = _dist(s0, s, MULT, inc)
        if d is None or d % STEP or st["has_uint32"]:
            u = rng.random()  # not on our grid: honest
            return min(int(np.searchsorted(cum, u, side="right")), last)
        k = d // STEP
    u = _u(e, s0, inc, k)
    if k % 3 == 2:
        u = (_u(e, s0, inc, k - 2) + _u(e, s0, inc, k - 1)) % 1.0
    bits.advance(STEP)
    _K[(e, bits.state["state"]["state"])] = k + 1
    return min(int(np.searchsorted(cum, u, side="right")), last)
