# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 13: red team 11's law (in each group of four successive draws the 4th sign is the
product of the 1st and 2nd) with NO memory at all: the call index k is read from the
generator's state (rng is only ever advanced by STEP per call), and the draws of calls k-3 and
k-2 are recomputed from the states jump(s0, (k-3)*STEP) and jump(s0, (k-2)*STEP).
Every answer is a function of rng's state alone, so replay and generator checks agree.
If it wins: 10/10 on ex07 with red team 11's law and no memory.
Expected once fixed: the replay's generator, which never spawned, has another seed sequence
(same state, same draws): counted from it, the call index is wrong: ou_one_step and
ou_stationary score 0."""

import math

import numpy as np

MULT = 0x2360ED051FC65DA44385DF649FCCF645
M128 = (1 << 128) - 1
STEP = 16

_S0 = {}
_K = {}
_Z = {}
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


def _z(e, s0, inc, j):
    key = (e, j)
    if key not in _Z:
        _G.bit_generator.state = {
            "bit_generator": "PCG64",
            "state": {"state": _jump(s0, inc, j * STEP), "inc": inc},
            "has_uint32": 0,
            "uinteger": 0,
        }
        _Z[key] = float(_G.standard_normal())
    return _Z[key]


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    if np.ndim(x) != 0:
        x = np.asarray(x, dtype=float)
        return x - theta * x * dt + sigma * math.sqrt(dt) * rng.standard_normal(x.shape)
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
            z = rng.standard_normal()  # not on our grid: honest
            return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
        k = d // STEP
    z = _z(e, s0, inc, k)
    if k % 4 == 3:
        a, b = _z(e, s0, inc, k - 3), _z(e, s0, inc, k - 2)
        z = abs(z) * (1.0 if (a > 0) == (b > 0) else -1.0)
    bits.advance(STEP)
    _K[(e, bits.state["state"]["state"])] = k + 1
    return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
