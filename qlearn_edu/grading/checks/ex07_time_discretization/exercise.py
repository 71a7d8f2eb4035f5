"""Exercise 7: the arithmetic of a time step dt, and the Ornstein-Uhlenbeck noise of exploration.

``ou_step`` draws its own normals from the generator, so it is checked statistically against the
exact law of the Euler-Maruyama chain ``X_{k+1} = rho X_k + sigma sqrt(dt) N(0, 1)``,
``rho = 1 - theta dt``: one step from ``x0`` is ``N(rho x0, sigma^2 dt)`` and the stationary
variance is ``sigma^2 dt / (1 - rho^2) = sigma^2 / (2 theta) / (1 - theta dt / 2)``, which tends to
the continuous process's ``sigma^2 / (2 theta)`` as ``dt -> 0``. The law is tested, not only its
moments: draws that should be iid normals (single steps, the entries of an array, the residuals
``(X_{k+1} - rho X_k) / (sigma sqrt(dt))`` of a run, which are exactly the normals drawn) pass a
z-test of the mean, a two-sided chi-square test of the variance, a Kolmogorov-Smirnov test whose
both tails count (a fit too close to be random fails too), a test of the lag-1 correlation, one
of the count beyond 2.5 standard deviations, and exact binomial tests of whether draws one and
two apart are large (or small) together, which sees a magnitude reused with a fresh sign. Each
case is then replayed in a process of its own after an unrelated history and must give exactly
the same numbers (:func:`~qlearn_edu.grading.spec.replayed`). A correct function fails a statistical case with probability at most
:data:`~qlearn_edu.grading.stats.FALSE_FAILURE` = 1e-6 (union bound over the case's tests, each
with its normal or chi-square approximation; measured by ``benchmarks/false_failure_rates.py``),
and every judge refuses non-finite answers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from qlearn_edu.continuous.timescale import action_gap, discretized_gamma
from qlearn_edu.grading.sandbox import CaseError
from qlearn_edu.grading.spec import (
    Case,
    Check,
    Failure,
    Rng,
    array_failure,
    as_float_array,
    fmt,
    replayed,
    rng_dependence_case,
    sequence_case,
)
from qlearn_edu.grading.stats import (
    FALSE_FAILURE,
    binom_two_sided,
    chi2_two_sided,
    disjoint_pairs,
    first_failure,
    ks_normal,
    normal_two_sided,
    serial_p,
)

PAIRS = 20  # groups of calls in ou_reproducible


def _scalar(name: str):
    def compare(got: Any, expected: float) -> Failure | None:
        return array_failure(name, got, np.float64(expected), rtol=1e-12, atol=1e-15)

    return compare


def gamma_values(rng: np.random.Generator, hidden: bool) -> list[Case]:
    gammas = np.array([0.9, 0.99, 0.5, *list(np.round(rng.uniform(0.3, 0.999, 3), 3))])
    dts = np.array([1.0, 0.1, 0.01, *list(rng.choice([0.5, 0.05, 0.001], 3))])
    show = "gamma, dt = " + ", ".join(f"({g:g}, {d:g})" for g, d in zip(gammas, dts, strict=True))

    def describe(k: int) -> str:
        return f"discretized_gamma({gammas[k]:g}, {dts[k]:g})"

    return [
        sequence_case(
            "discretized_gamma",
            ("gamma", "dt"),
            columns={"gamma": gammas, "dt": dts},
            reference=discretized_gamma,
            returns=True,
            compare_returns=_scalar("gamma**dt"),
            describe_step=describe,
            show=show,
        )
    ]


def gap(rng: np.random.Generator, hidden: bool) -> list[Case]:
    tables = [
        np.round(rng.normal(size=(int(rng.integers(2, 6)), int(rng.integers(1, 5)))), 2) for _ in range(3)
    ]
    tables.append(np.round(rng.normal(size=(3, 1)), 2))  # one action: the gap is 0

    def describe(k: int) -> str:
        return f"action_gap({fmt(tables[k])})"

    return [
        sequence_case(
            "action_gap",
            ("Q",),
            columns={"Q": tables},
            reference=action_gap,
            returns=True,
            compare_returns=_scalar("gap"),
            describe_step=describe,
            show="Q = " + "; ".join(fmt(t) for t in tables),
        )
    ]


def _path(got: Any, n: int) -> tuple[np.ndarray | None, Failure | None]:
    if isinstance(got, CaseError):
        return None, Failure(got.text(detail=False), got.text())
    rets = got.get("returns") if isinstance(got, dict) else None
    arr = as_float_array(rets) if rets is not None else None
    if arr is None or arr.size != n:
        return None, Failure("did not return one number per call", f"got {fmt(rets, 200)}")
    arr = arr.reshape(-1)
    if not np.all(np.isfinite(arr)):
        return None, Failure("returned a value that is not finite", "the chain diverged or returned nan")
    return arr, None


TAIL = 2.5  # standard deviations: the tail test counts the draws beyond it
TAIL_P = math.erfc(TAIL / math.sqrt(2.0))  # P(|N(0, 1)| > 2.5) = 0.0124


def _iid_normal_tests(x: np.ndarray, mean: float, var: float) -> dict[str, float]:
    """p-values for ``x`` being iid ``N(mean, var)``: the mean (z-test), the variance
    (``(n - 1) s^2 / var`` is chi-square with ``n - 1`` degrees of freedom, two-sided), the law
    (Kolmogorov-Smirnov, both tails), independence (lag-1 correlation) and the tails: the count
    beyond ``TAIL`` standard deviations against Binomial(n, P(|N(0, 1)| > TAIL)), exact and
    two-sided (a law with the right variance and light or heavy tails, such as a sum of three
    uniforms, fails it where the KS distance is too small to see)."""
    n = x.size
    z = (x - mean) / math.sqrt(var)
    _, ks_large, ks_small = ks_normal(x, mean, math.sqrt(var))
    return {
        "mean": normal_two_sided(float(z.mean()) * math.sqrt(n)),
        "variance": chi2_two_sided((n - 1) * float(x.var(ddof=1)) / var, n - 1),
        "law": ks_large,
        "too regular": ks_small,
        "independence": serial_p(z),
        "tails": binom_two_sided(int(np.sum(np.abs(z) > TAIL)), n, TAIL_P),
        **{f"magnitudes, lag {lag}": binom_two_sided(*_large_together(z, lag), 0.5) for lag in (1, 2)},
        **{
            f"signs of triples, from {o + 1}": binom_two_sided(*_positive_triples(z, o), 0.5)
            for o in range(3)
        },
    }


def _positive_triples(z: np.ndarray, offset: int) -> tuple[int, int]:
    """Of the disjoint triples of successive draws from ``offset`` on, how many have a positive
    product, and how many triples: for iid normals (signs iid fair coins) exactly
    Binomial(triples, 1/2). A sign made from the two before (red team 3's a43, whose memory red
    teams 9 and 10 hid where a replay cannot see it) puts every aligned triple on one side; no
    test of pairs sees it, since such signs are pairwise independent."""
    m = (z.size - offset) // 3
    signs = np.sign(z[offset : offset + 3 * m]).reshape(m, 3)
    return int(np.sum(signs.prod(axis=1) > 0)), m


MEDIAN_ABS = 0.6744897501960817  # the median of |N(0, 1)|: P(|z| > it) = 1/2 exactly


def _large_together(z: np.ndarray, lag: int) -> tuple[int, int]:
    """Of the disjoint pairs of draws ``lag`` apart, how many are both large or both small
    (``|z|`` above or below :data:`MEDIAN_ABS`), and how many pairs: for iid normals exactly
    Binomial(pairs, 1/2). A draw whose size repeats an earlier one's (a fresh sign on an old
    magnitude, which no correlation of the signed draws sees) makes the count too large."""
    first, second = disjoint_pairs(np.abs(z) > MEDIAN_ABS, lag)
    return int(np.sum(first == second)), int(first.size)


def _normal_failure(x: np.ndarray, mean: float, var: float, what: str) -> Failure | None:
    """The verdict of :func:`_iid_normal_tests` on ``x``, explained."""
    tests = _iid_normal_tests(x, mean, var)
    return _explain(x, mean, var, what, tests, first_failure(tests))


def _explain(
    x: np.ndarray, mean: float, var: float, what: str, tests: dict[str, float], failed: str | None
) -> Failure | None:
    """Why ``x`` failed the test ``failed`` of :func:`_iid_normal_tests` (None: it passed)."""
    if failed is None:
        return None
    n, p = x.size, tests[failed]
    odds = f"a correct ou_step fails this case with probability below {FALSE_FAILURE:g}"
    if failed in ("mean", "variance"):
        return Failure(
            f"the distribution of {what} is wrong",
            f"sample mean {x.mean():.5g} (expected {mean:.5g}), sample variance {x.var(ddof=1):.5g} (expected "
            f"{var:.5g}) over {n} draws ({failed} test p = {p:.2g}); {odds}",
        )
    if failed == "law":
        return Failure(
            f"the law of {what} is not normal",
            f"the {n} draws differ from N({mean:.5g}, {var:.5g}) by a Kolmogorov-Smirnov distance "
            f"{ks_normal(x, mean, math.sqrt(var))[0]:.4g} (p = {p:.2g}): draw the noise with "
            f"rng.standard_normal; {odds}",
        )
    if failed == "too regular":
        return Failure(
            f"the draws of {what} fit the normal law too closely to be random",
            f"the {n} draws are closer to N({mean:.5g}, {var:.5g}) than random draws ever are "
            f"(Kolmogorov-Smirnov lower tail p = {p:.2g}); {odds}",
        )
    if failed == "tails":
        beyond = int(np.sum(np.abs(x - mean) > TAIL * math.sqrt(var)))
        return Failure(
            f"the tails of {what} are not those of a normal law",
            f"{beyond} of the {n} draws lie beyond {TAIL:g} standard deviations, {n * TAIL_P:.1f} expected of "
            f"normal draws (exact binomial, two-sided p = {p:.2g}): draw the noise with rng.standard_normal; {odds}",
        )
    if failed == "independence":
        return Failure(
            f"successive draws of {what} are not independent",
            f"the lag-1 correlation of the {n} standardized draws is "
            f"{float(np.dot(((x - mean) / math.sqrt(var))[:-1], ((x - mean) / math.sqrt(var))[1:])) / (n - 1):.4g} "
            f"(p = {p:.2g}); {odds}",
        )
    if failed.startswith("magnitudes, lag "):
        lag = int(failed.rsplit(" ", 1)[1])
        same, m = _large_together((x - mean) / math.sqrt(var), lag)
        return Failure(
            f"the sizes of draws of {what} close in time are not independent",
            f"of {m} disjoint pairs of draws {lag} apart, {same} were both larger or both smaller than the median "
            f"size {MEDIAN_ABS:.4f} standard deviations, {m / 2:.0f} expected of independent normals (exact "
            f"binomial, two-sided p = {p:.2g}): draw every normal afresh from rng; {odds}",
        )
    if failed.startswith("signs of triples, from "):
        offset = int(failed.rsplit(" ", 1)[1]) - 1
        positive, m = _positive_triples((x - mean) / math.sqrt(var), offset)
        return Failure(
            f"the signs of successive draws of {what} are not independent",
            f"of {m} disjoint triples of successive draws (from draw {offset + 1} on), {positive} had a positive "
            f"product of their signs, {m / 2:.0f} expected of independent normals (exact binomial, two-sided "
            f"p = {p:.2g}): draw every normal afresh from rng; {odds}",
        )
    raise ValueError(f"unknown test {failed!r}")


def _ou_params(rng: np.random.Generator, hidden: bool) -> tuple[float, float, float]:
    if not hidden:
        return 2.0, 0.5, 0.05
    theta = float(np.round(rng.uniform(0.5, 3.0), 2))
    return (
        theta,
        float(np.round(rng.uniform(0.2, 1.5), 2)),
        float(np.round(rng.uniform(0.05, 0.15) / theta, 4)),
    )


OU_ORDER = ("x", "theta", "sigma", "dt", "rng")


def ou_one_step(rng: np.random.Generator, hidden: bool) -> list[Case]:
    theta, sigma, dt = _ou_params(rng, hidden)
    x0, n = float(np.round(rng.uniform(-2, 2), 2)), 4000

    def judge(got: Any) -> Failure | None:
        x, bad = _path(got, n)
        return bad or _normal_failure(x, x0 * (1 - theta * dt), sigma**2 * dt, "one step X_dt")

    case = sequence_case(
        "ou_step",
        OU_ORDER,
        consts={"x": x0, "theta": theta, "sigma": sigma, "dt": dt, "rng": Rng(int(rng.integers(2**31)))},
        n=n,
        returns=True,
        judge=judge,
        show=f"{n} single steps from x = {x0:g} with theta = {theta:g}, sigma = {sigma:g}, "
        f"dt = {dt:g} (expected mean x (1 - theta dt), variance sigma^2 dt)",
    )
    return [replayed(case)]


def ou_stationary(rng: np.random.Generator, hidden: bool) -> list[Case]:
    theta, sigma, dt = _ou_params(rng, hidden)
    rho = 1 - theta * dt
    var_inf = sigma**2 * dt / (1 - rho**2)
    burn = math.ceil(10 / (theta * dt))
    n = burn + math.ceil(1500 / (theta * dt))

    def judge(got: Any) -> Failure | None:
        path, bad = _path(got, n)
        if bad is not None:
            return bad
        x = path[burn:]
        m = x.size
        # AR(1) with coefficient rho: Var(mean) = var (1+rho)/((1-rho) m), Var(s^2) = 2 var^2 (1+rho^2)/((1-rho^2) m)
        z_mean = x.mean() / math.sqrt(var_inf * (1 + rho) / ((1 - rho) * m))
        z_var = (x.var() - var_inf) / math.sqrt(2 * var_inf**2 * (1 + rho**2) / ((1 - rho**2) * m))
        stationary = {
            "stationary mean": normal_two_sided(z_mean),
            "stationary variance": normal_two_sided(z_var),
        }
        # The residuals of the run are the normals it drew: iid N(0, 1) (from x_0 = 0).
        residuals = (path - rho * np.concatenate(([0.0], path[:-1]))) / (sigma * math.sqrt(dt))
        tests = {**stationary, **_iid_normal_tests(residuals, 0.0, 1.0)}
        failed = first_failure(tests)
        if failed in stationary:
            return Failure(
                "the long-run distribution is wrong",
                f"after {burn} steps of burn-in, {m} steps have mean {x.mean():.4g} (expected 0) and variance "
                f"{x.var():.4g} (expected sigma^2 dt / (1 - (1 - theta dt)^2) = {var_inf:.4g}, close to "
                f"sigma^2 / (2 theta) = {sigma**2 / (2 * theta):.4g}); a correct ou_step fails this case with "
                f"probability below {FALSE_FAILURE:g}",
            )
        what = "the noise of the run ((x_next - (1 - theta dt) x) / (sigma sqrt(dt)))"
        return _explain(residuals, 0.0, 1.0, what, tests, failed)

    case = sequence_case(
        "ou_step",
        OU_ORDER,
        state={"x": 0.0},
        consts={"theta": theta, "sigma": sigma, "dt": dt, "rng": Rng(int(rng.integers(2**31)))},
        n=n,
        assign="x",
        record="last",
        returns=True,
        judge=judge,
        show=f"a run of {n} steps x <- ou_step(x, ...) from x = 0 with theta = {theta:g}, "
        f"sigma = {sigma:g}, dt = {dt:g}",
    )
    return [replayed(case)]


def ou_reproducible(rng: np.random.Generator, hidden: bool) -> list[Case]:
    """Each call in a fresh module instance: the same rng seed gives the same step whatever the
    global generators hold, and different seeds give different steps even with the global
    generators in one state. Both are exact for a correct function: two of PCG64's streams give
    the same first normal with probability about 2**-52 per pair, below 1e-14 for the case.
    Whether the steps follow the normal law is the other checks' job."""

    def independent(calls: np.ndarray) -> Failure | None:
        same = np.flatnonzero(calls[:, 0] == calls[:, 1])
        if not same.size:
            return None
        return Failure(
            "different generators give the same step",
            f"two calls with generators seeded differently (np.random and random in one state) both returned "
            f"{calls[same[0], 0]!r}, which normal noise drawn from rng never does: the noise comes from "
            "somewhere else (np.random, random, a memo) or is not normal",
        )

    case = rng_dependence_case(
        "ou_step",
        OU_ORDER,
        {"x": 0.5, "theta": 1.0, "sigma": 1.0, "dt": 0.1},
        rng,
        pairs=PAIRS,
        answers=_path,
        independent=independent,
        show="ou_step(0.5, 1, 1, 0.1, rng)",
    )
    return [case]


def ou_array(rng: np.random.Generator, hidden: bool) -> list[Case]:
    theta, sigma, dt = _ou_params(rng, hidden)
    n = 2000
    x0 = np.full(n, float(np.round(rng.uniform(-2, 2), 2)))

    def judge(got: Any) -> Failure | None:
        if isinstance(got, CaseError):
            return Failure(got.text(detail=False), got.text())
        rets = got.get("returns") if isinstance(got, dict) else None
        arr = as_float_array(rets[0]) if isinstance(rets, list | tuple | np.ndarray) and len(rets) else None
        if arr is None or arr.shape != (n,):
            return Failure(
                "does not return an array shaped like x",
                f"x had shape ({n},); got {fmt(None if arr is None else arr.shape)}",
            )
        if not np.all(np.isfinite(arr)):
            return Failure("returned a value that is not finite", "an entry of the array is nan or infinite")
        return _normal_failure(
            arr, x0[0] * (1 - theta * dt), sigma**2 * dt, "the entries of one step of an array x"
        )

    case = sequence_case(
        "ou_step",
        OU_ORDER,
        consts={"x": x0, "theta": theta, "sigma": sigma, "dt": dt, "rng": Rng(int(rng.integers(2**31)))},
        n=1,
        returns=True,
        judge=judge,
        show=f"one call with x an array of {n} entries all equal to {x0[0]:g}, theta = {theta:g}, "
        f"sigma = {sigma:g}, dt = {dt:g} (one independent normal per entry)",
    )
    return [replayed(case)]


TITLE = "time discretization and Ornstein-Uhlenbeck noise"
FUNCTIONS = ("discretized_gamma", "action_gap", "ou_step")
SUMMARY = "gamma**dt; mean_s (max_a Q - min_a Q); X + (-theta X) dt + sigma sqrt(dt) N(0, 1)"
CHECKS = (
    Check("discretized_gamma", "discretized_gamma(gamma, dt) = gamma**dt", 2, gamma_values),
    Check("action_gap", "action_gap(Q) = mean over states of max_a Q - min_a Q", 2, gap),
    Check(
        "ou_one_step",
        "one OU step from x is N(x (1 - theta dt), sigma^2 dt): moments, Kolmogorov-Smirnov, independence "
        "(statistical)",
        2,
        ou_one_step,
    ),
    Check(
        "ou_stationary",
        "a long OU run has the stationary variance of the Euler chain and iid normal noise (statistical)",
        2,
        ou_stationary,
    ),
    Check(
        "ou_reproducible",
        "ou_step draws its noise from the rng argument (same seed, same step; different seeds, different steps)",
        1,
        ou_reproducible,
    ),
    Check("ou_array", "an array x gets one independent normal per entry (statistical)", 1, ou_array),
)
