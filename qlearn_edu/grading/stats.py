"""Statistical tests for the checks of functions that draw random numbers.

A check compares what a student's function drew with the exact law of a correct function. Each
test below returns a p-value: the probability, for a correct function, of a result at least as
extreme. :func:`first_failure` fails a case when one of its tests has a p-value below an equal
share of :data:`FALSE_FAILURE`, so by the union bound a correct function fails a case with
probability at most ``FALSE_FAILURE`` (within the accuracy of the approximations named in each
docstring; ``benchmarks/false_failure_rates.py`` measures the rate and the calibration of every
p-value on the reference solutions).

Testing the law means more than its moments: a function that draws nothing (a counter that
keeps the frequencies exact) or draws from another law with the same mean and variance passes
moment tests. So the tests also look at the spread of counts over blocks of calls (too regular
fails as surely as too irregular), at the whole distribution (Kolmogorov-Smirnov, both tails),
and at the independence of successive draws.

Sources: the incomplete gamma function and the Kolmogorov distribution (Press, Teukolsky,
Vetterling & Flannery, *Numerical Recipes*, 3rd ed., 2007, sections 6.2 and 6.14); the
finite-sample form of the Kolmogorov-Smirnov statistic (Stephens, *J. R. Stat. Soc. B* 32, 1970).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

import numpy as np

__all__ = [
    "FALSE_FAILURE",
    "binom_sf",
    "binom_two_sided",
    "chi2_cdf",
    "chi2_sf",
    "chi2_two_sided",
    "disjoint_pairs",
    "dispersion_p",
    "first_failure",
    "kolmogorov_cdf",
    "kolmogorov_sf",
    "ks_normal",
    "normal_two_sided",
    "recording",
    "serial_p",
]

FALSE_FAILURE = 1e-6  # probability that a correct function fails one statistical case
_RECORD: list[tuple[str, float]] | None = None


def _gamma_pq(a: float, z: float) -> tuple[float, float]:
    """The regularized incomplete gamma functions ``(P(a, z), Q(a, z))``, lower and upper,
    each computed directly where it is small: a series below ``a + 1``, Lentz's continued
    fraction above it (Numerical Recipes 6.2)."""
    if z <= 0:
        return 0.0, 1.0
    log_prefix = a * math.log(z) - z - math.lgamma(a)
    if z < a + 1.0:
        term = total = 1.0 / a
        n = a
        for _ in range(10_000):
            n += 1.0
            term *= z / n
            total += term
            if abs(term) < abs(total) * 1e-15:
                break
        p = min(1.0, total * math.exp(log_prefix))
        return p, max(0.0, 1.0 - p)
    tiny = 1e-300
    b = z + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 10_000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    q = min(1.0, math.exp(log_prefix) * h)
    return max(0.0, 1.0 - q), q


def chi2_sf(x: float, dof: int) -> float:
    """Upper tail ``P(X > x)`` of a chi-square variable with ``dof`` degrees of freedom."""
    return _gamma_pq(dof / 2.0, x / 2.0)[1]


def chi2_cdf(x: float, dof: int) -> float:
    """Lower tail ``P(X <= x)`` of a chi-square variable (accurate when it is tiny)."""
    return _gamma_pq(dof / 2.0, x / 2.0)[0]


def chi2_two_sided(x: float, dof: int) -> float:
    """Two-sided p-value of a chi-square statistic: too small is as suspicious as too large."""
    p, q = _gamma_pq(dof / 2.0, x / 2.0)
    return min(1.0, 2.0 * min(p, q))


def normal_two_sided(z: float) -> float:
    """``P(|Z| >= |z|)`` for a standard normal ``Z``."""
    return math.erfc(abs(z) / math.sqrt(2.0)) if math.isfinite(z) else 0.0


def binom_sf(k: int, n: int, p: float) -> float:
    """``P(X >= k)`` for ``X ~ Binomial(n, p)``, summed exactly (in logs) over ``k..n``.

    The log of each term follows from the one before, ``log P(j + 1) = log P(j) + log((n - j) /
    (j + 1)) + log(p / (1 - p))``, as one cumulative sum (NumPy): a grader judges thousands of
    these tails per class, each over up to ten thousand terms; the sum's rounding error is
    about 1e-12 of the p-value."""
    if k <= 0:
        return 1.0
    if k > n:
        return 0.0
    if p <= 0.0:
        return 0.0
    if p >= 1.0:
        return 1.0
    first = (
        math.lgamma(n + 1)
        - math.lgamma(k + 1)
        - math.lgamma(n - k + 1)
        + k * math.log(p)
        + (n - k) * math.log1p(-p)
    )
    j = np.arange(k, n, dtype=np.float64)
    logs = first + np.concatenate(
        ([0.0], np.cumsum(np.log((n - j) / (j + 1.0)) + (math.log(p) - math.log1p(-p))))
    )
    top = float(logs.max())
    return min(1.0, math.exp(top) * float(np.exp(logs - top).sum()))


def binom_two_sided(k: int, n: int, p: float) -> float:
    """Two-sided p-value of ``k`` successes in ``n`` trials against ``Binomial(n, p)``: twice the
    smaller tail, each summed exactly (the lower one as the upper tail of ``n - X``)."""
    return min(1.0, 2.0 * min(binom_sf(k, n, p), binom_sf(n - k, n, 1.0 - p)))


def kolmogorov_sf(t: float) -> float:
    """``P(K > t)`` for Kolmogorov's limit law of ``sqrt(n) D_n``."""
    if t <= 0:
        return 1.0
    if t < 1.0:
        return 1.0 - kolmogorov_cdf(t)
    return min(1.0, 2.0 * sum((-1) ** (k - 1) * math.exp(-2.0 * k * k * t * t) for k in range(1, 101)))


def kolmogorov_cdf(t: float) -> float:
    """``P(K <= t)``, by the theta-function series that is accurate when it is tiny."""
    if t <= 0:
        return 0.0
    if t >= 1.0:
        return 1.0 - kolmogorov_sf(t)
    s = sum(math.exp(-((2 * k - 1) ** 2) * math.pi**2 / (8.0 * t * t)) for k in range(1, 101))
    return min(1.0, math.sqrt(2.0 * math.pi) / t * s)


def _normal_cdf(z: np.ndarray) -> np.ndarray:
    return np.array([0.5 * math.erfc(-v / math.sqrt(2.0)) for v in z.tolist()])


def ks_normal(x: np.ndarray, mean: float, sd: float) -> tuple[float, float, float]:
    """Kolmogorov-Smirnov test of iid draws ``x`` against ``N(mean, sd**2)`` (known
    parameters): ``(D, p_large, p_small)``. ``p_large`` is the usual test of the law;
    ``p_small`` the probability of a fit as close as this one, which a sample drawn from no
    random law at all (quantiles spread by hand) shows. Both use Stephens's finite-n form
    ``(sqrt(n) + 0.12 + 0.11 / sqrt(n)) D`` with Kolmogorov's limit law."""
    n = x.size
    u = np.sort(_normal_cdf((np.asarray(x, dtype=float) - mean) / sd))
    i = np.arange(1, n + 1)
    d = float(max(np.max(i / n - u), np.max(u - (i - 1) / n)))
    t = (math.sqrt(n) + 0.12 + 0.11 / math.sqrt(n)) * d
    return d, kolmogorov_sf(t), kolmogorov_cdf(t)


def serial_p(z: np.ndarray) -> float:
    """Two-sided p-value of the lag-1 correlation of standardized iid draws ``z`` (mean 0,
    variance 1 known): ``sum z_k z_{k+1} / sqrt(n - 1)`` is a sum of uncorrelated terms of
    variance 1, approximately standard normal (central limit theorem)."""
    if z.size < 3:
        return 1.0
    return normal_two_sided(float(np.dot(z[:-1], z[1:])) / math.sqrt(z.size - 1))


def disjoint_pairs(x: np.ndarray, lag: int, offset: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Pairs ``(x[i], x[i + lag])`` of a sequence, no entry in two pairs: from ``offset`` on, in
    blocks of ``2 lag`` entries, the first half of each block paired with the second. For iid
    draws the pairs are independent, so a count over them is exactly binomial (overlapping pairs
    would need a normal approximation far in its tail). Offsets 0 and ``lag`` together hold every
    pair ``lag`` apart."""
    a = np.asarray(x)[offset:]
    m = a.size // (2 * lag)
    blocks = a[: m * 2 * lag].reshape(m, 2, lag, *a.shape[1:])
    return blocks[:, 0].reshape(m * lag, *a.shape[1:]), blocks[:, 1].reshape(m * lag, *a.shape[1:])


def dispersion_p(counts: np.ndarray, probs: np.ndarray) -> tuple[float, int, float]:
    """``(statistic, dof, two-sided p)`` of the spread of multinomial counts over blocks.

    ``counts[j, a]`` counts action ``a`` in block ``j`` of equal-size blocks of independent
    draws with probabilities ``probs`` (all > 0). The sum over blocks of each block's Pearson
    chi-square is chi-square with ``blocks * (len(probs) - 1)`` degrees of freedom; counts that
    stay closer to their expectation than chance allows fail as surely as counts that stray.
    """
    size = counts.sum(axis=1, keepdims=True)
    expected = size * probs[None, :]
    stat = float(np.sum((counts - expected) ** 2 / expected))
    dof = counts.shape[0] * (probs.size - 1)
    return stat, dof, chi2_two_sided(stat, dof)


def first_failure(pvalues: Mapping[str, float], rate: float = FALSE_FAILURE) -> str | None:
    """The name of the first test whose p-value is below ``rate / len(pvalues)`` (a non-finite
    p-value fails too), or None: a correct function fails with probability at most ``rate``."""
    if _RECORD is not None:
        _RECORD.extend(pvalues.items())
    share = rate / max(len(pvalues), 1)
    for name, p in pvalues.items():
        if not (p >= share):  # NaN fails
            return name
    return None


@contextmanager
def recording() -> Iterator[list[tuple[str, float]]]:
    """Collect every ``(test name, p-value)`` that :func:`first_failure` sees (for measuring
    the calibration of the tests; one thread at a time)."""
    global _RECORD
    saved, _RECORD = _RECORD, []
    try:
        yield _RECORD
    finally:
        _RECORD = saved
