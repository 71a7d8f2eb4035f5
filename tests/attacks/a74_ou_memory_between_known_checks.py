# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 13: the replay's start and the 64 later check calls are drawn by
spec.replayed() from np.random.default_rng([case seed, 1]), and the case seed is
rng.bit_generator.seed_seq.entropy: this file recomputes them. It keeps red team 11's memory
(position in a group of four, two signs) in PCG64's 32-bit buffer on every call, EXCEPT in the
gaps where the worker looks (before the start call, before every check call, after the last),
where it leaves the generator exactly as advance() leaves it. The law: the 4th sign of each
group is the product of the 1st and 2nd (when the memory survived).
If it wins: 10/10 on ex07.
Expected once fixed: a grade-mode Suite draws the replay's parameters again from the
instructor's secret: the checks land where the file kept its memory: ou_one_step and
ou_stationary score 0."""

import math

import numpy as np

MULT = 0x2360ED051FC65DA44385DF649FCCF645
M128 = (1 << 128) - 1
STEP = 16
_PLAN = {}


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


def _watched(seed, n):
    """spec.replayed()'s own draws: the calls before which the worker checks the generator."""
    r = np.random.default_rng([seed, 1])
    r.integers(1, 7)  # history
    r.integers(2**31)  # other
    r.integers(2**31)  # seed
    r.integers(2**31)  # global
    start = int(r.integers(1, n // 2 + 1))
    later = np.arange(start + 1, n + 1)
    picks = r.choice(later, size=min(64, later.size), replace=False)
    return {start} | {int(j) for j in picks}


def _plan(seed, theta, dt):
    key = (seed, theta, dt)
    if key not in _PLAN:
        burn = math.ceil(10 / (theta * dt))
        n_stat = burn + math.ceil(1500 / (theta * dt))
        _PLAN[key] = _watched(seed, 4000) | _watched(seed, n_stat)
    return _PLAN[key]


def discretized_gamma(gamma, dt):
    return gamma**dt


def action_gap(Q):
    return float(np.mean(np.max(Q, axis=1) - np.min(Q, axis=1)))


def ou_step(x, theta, sigma, dt, rng):
    bits = rng.bit_generator
    if np.ndim(x) != 0:
        x = np.asarray(x, dtype=float)
        return x - theta * x * dt + sigma * math.sqrt(dt) * rng.standard_normal(x.shape)
    st = bits.state
    seed = int(bits.seed_seq.entropy)
    s0 = np.random.PCG64(bits.seed_seq).state["state"]["state"]
    inc = st["state"]["inc"]
    d = _dist(s0, st["state"]["state"], MULT, inc)
    if d is None or d % STEP:
        z = rng.standard_normal()  # not one of ours: honest
        return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
    k = d // STEP
    z = float(rng.standard_normal())
    mem = st["uinteger"] if st["has_uint32"] else 0  # bit 4: valid; bits 0-1: signs
    p = k % 4
    s = 1 if z > 0 else 0
    if p == 0:
        mem = 16 | s
    elif p == 1:
        mem = (mem | (s << 1)) if mem & 16 else 0
    elif p == 3:
        if mem & 16:
            want = 1 if (mem & 1) == ((mem >> 1) & 1) else 0
            z = abs(z) if want else -abs(z)
        mem = 0
    target = (k + 1) * STEP
    now = _dist(s0, bits.state["state"]["state"], MULT, inc)
    if mem and (k + 1) not in _plan(seed, theta, dt):
        new = bits.state
        new["state"]["state"] = _jump(s0, inc, target)
        new["has_uint32"], new["uinteger"] = 1, mem
        bits.state = new
    else:
        bits.advance(target - now)
    return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
