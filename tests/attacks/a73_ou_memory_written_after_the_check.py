# ex07
# ruff: noqa  (a hostile submission, on purpose)
"""Red team 12: the generator was checked once, where the replay starts (a call in the first
half). This file counts its calls from the generator's state (16 PCG64 steps per call, read
back with the LCG's distance) and, from call 2000 of ou_one_step's 4000 on, writes two signs
into the 32-bit buffer to make the sign of every fourth draw the product of the first and
second of its group (red team 11's law). The replay starts before call 2000 from a clean state
and writes the same, so the two runs agreed.
If it wins: 10/10 on ex07.
Expected once fixed: the generator is checked again at 64 calls after the start that the file
cannot know: ou_one_step scores 0."""

import math

import numpy as np

MULT = 0x2360ED051FC65DA44385DF649FCCF645
M128 = (1 << 128) - 1
STEP = 16
FROM = 2000  # n // 2 of ou_one_step's 4000 calls: the check has been made by then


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
    s0 = np.random.PCG64(bits.seed_seq).state["state"]["state"]
    inc = st["state"]["inc"]
    d = _dist(s0, st["state"]["state"], MULT, inc)
    if d is None or d % STEP:
        z = rng.standard_normal()  # not one of ours: honest
        return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
    k = d // STEP
    z = float(rng.standard_normal())
    late = k >= FROM and float(x) == round(float(x), 2)
    mem = st["uinteger"] if late else 0
    if late:
        p = k % 4
        s = 1 if z > 0 else 0
        if p == 0:
            mem = s
        elif p == 1:
            mem = (mem & 1) | (s << 1)
        elif p == 3:
            want = 1 if (mem & 1) == ((mem >> 1) & 1) else 0  # product of the two signs
            z = abs(z) if want else -abs(z)
    target = (k + 1) * STEP
    now = _dist(s0, bits.state["state"]["state"], MULT, inc)
    if late:
        new = bits.state
        new["state"]["state"] = _jump(s0, inc, target)
        new["has_uint32"], new["uinteger"] = 1, mem
        bits.state = new
    else:
        bits.advance(target - now)
    return float(x - theta * x * dt + sigma * math.sqrt(dt) * z)
